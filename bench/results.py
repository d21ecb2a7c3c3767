"""What every benchmark script shares: latency figures and writing the results."""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any


def latency(samples_ms: list[float]) -> dict[str, float]:
    """Median, p99 and mean of a list of timings (ms), and how many there were."""
    ordered = sorted(samples_ms)
    return {
        "median_ms": statistics.median(ordered),
        "p99_ms": ordered[min(len(ordered) - 1, round(0.99 * (len(ordered) - 1)))],
        "mean_ms": statistics.fmean(ordered),
        "samples": len(ordered),
    }


def write_results(out: str | Path, results: Any) -> Path:
    """Write the results as JSON (creating the folder) and say where."""
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {path}")
    return path

"""Benchmark: one SemaFORR decision cycle without the simulator round trip.

All the profile's Advisors on realistic scans: poses along a real run on hunter-10 (so the
Explorer's memory grows as in a run). Goal: median <= 2 ms. Prints median and p99 and
writes JSON. Run: `.venv/bin/python bench/controller.py`.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

from common.actions import parse_action
from services.controller.cycle import DecisionCycle
from services.controller.perception import Scan
from services.controller.profile import PROFILES, load_controller_profile
from services.sim.simulator import Simulator
from services.sim.world import load_world

HUNTER = Path(__file__).resolve().parents[1].parent / "shared" / "worlds" / "hunter-10.json"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=str(HUNTER))
    parser.add_argument("--decisions", type=int, default=3000)
    parser.add_argument("--profile", default="paper", choices=PROFILES)
    parser.add_argument("--out", default="bench/results/controller.json")
    args = parser.parse_args()
    world = load_world(args.world)
    profile = load_controller_profile(args.profile)
    sim = Simulator(world)
    cycle = DecisionCycle(profile, seed=1)
    target = world.targets("paper230")[0] if "paper230" in world.target_sets else (0.0, 0.0)
    samples: dict[str, list[float]] = {"cycle": [], "victory": [], "tier3_move": [],
                                       "tier3_turn": []}  # fmt: skip
    state = sim.state
    for _ in range(args.decisions):
        scan = Scan.from_state(state)
        start = time.perf_counter_ns()
        decision = cycle.decide(scan, target)
        elapsed = (time.perf_counter_ns() - start) / 1e6
        samples["cycle"].append(elapsed)
        kind = "victory" if decision.tier == "victory" else f"tier3_{decision.mode}"
        samples[kind].append(elapsed)
        state = sim.act(parse_action(decision.action)).state
    results: dict[str, object] = {
        "benchmark": "controller", "world": world.name, "profile": profile.name,
        "advisors": list(profile.commonsense), "python": platform.python_version(),
        "cpus": os.cpu_count(), "explorer_memory_at_end": len(cycle.visited),
    }  # fmt: skip
    for name, values in samples.items():
        if not values:
            continue
        ordered = sorted(values)
        figures = {
            "median_ms": statistics.median(values),
            "p99_ms": ordered[min(len(ordered) - 1, round(0.99 * (len(ordered) - 1)))],
            "samples": len(values),
        }
        results[name] = figures
        print(f"{name:11s} median {figures['median_ms']:.3f} ms  p99 {figures['p99_ms']:.3f} ms  "
              f"({len(values)} decisions)")  # fmt: skip
    print("goal: one decision cycle median <= 2 ms")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Conveyors: a grid whose cells count the trails that entered them (docs/semaforr.md §5.7)."""

from __future__ import annotations

import itertools
import math

from common.records import Trail


def cell_key(x: float, y: float, cell: float) -> str:
    return f"{math.floor(x / cell)},{math.floor(y / cell)}"


def add_trail(counts: dict[str, int], trail: Trail, cell: float) -> dict[str, int]:
    """Walk each marker-to-marker segment in 11 samples; count a cell each time it is entered."""
    out = dict(counts)
    previous: str | None = None
    markers = trail.markers
    for a, b in itertools.pairwise(markers):
        for step in range(11):
            t = step / 10
            key = cell_key(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), cell)
            if key != previous:
                out[key] = out.get(key, 0) + 1
                previous = key
    return out


def count_at(counts: dict[str, int], x: float, y: float, cell: float) -> int:
    return counts.get(cell_key(x, y, cell), 0)

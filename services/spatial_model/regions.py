"""Regions: circles of free space learned from one task's states (docs/semaforr.md §5.3)."""

from __future__ import annotations

import math

import numpy as np

from common.records import Region
from services.spatial_model.experience import States


def learn_regions(regions: list[Region], states: States) -> list[Region]:
    """The region list after one task: each state proposes a circle as wide as its nearest
    obstacle, shrunk so that no inner state's nearest obstacle lies inside it; a bigger
    intersecting region wins, else the new circle replaces what it intersects."""
    out = [Region(x=r.x, y=r.y, r=r.r, exits=list(r.exits), doors=list(r.doors)) for r in regions]
    positions = states.positions
    nearest = states.nearest
    radii = states.min_range
    for k in range(len(states)):
        cx, cy = positions[k]
        r = float(radii[k])
        inside = np.hypot(positions[:, 0] - cx, positions[:, 1] - cy) < r
        inside[k] = False
        if inside.any():
            gaps = np.hypot(nearest[inside, 0] - cx, nearest[inside, 1] - cy)
            r = min(r, float(gaps.min()))
        for region in out:
            if math.hypot(cx - region.x, cy - region.y) < region.r:
                gap = math.hypot(region.x - nearest[k, 0], region.y - nearest[k, 1])
                region.r = float(min(region.r, gap))
        if r <= 0:
            continue
        hits = [g for g in out if r + g.r - math.hypot(cx - g.x, cy - g.y) > 0]
        if any(g.r > r for g in hits):
            continue
        gone = {id(g) for g in hits}
        out = [g for g in out if id(g) not in gone]
        out.append(Region(x=float(cx), y=float(cy), r=r))
    return out


def region_of(regions: list[Region], x: float, y: float) -> int:
    """The first region whose circle strictly contains (x, y), or -1."""
    for i, region in enumerate(regions):
        if math.hypot(x - region.x, y - region.y) < region.r:
            return i
    return -1

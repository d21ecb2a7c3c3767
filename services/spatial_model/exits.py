"""Exits: where a path crossed from one region's circle into another's (docs/semaforr.md §5.4)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from common.records import Region, RegionExit

Point = tuple[float, float]


def crossing(a: Point, b: Point, region: Region) -> Point:
    """Where segment a-b meets the region's circle: of two crossings the one nearer the
    end inside the circle; with none, the outside end projected onto the circle."""
    cx, cy, r = region.x, region.y, region.r
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = a[0] - cx, a[1] - cy
    qa = dx * dx + dy * dy
    qb = 2 * (fx * dx + fy * dy)
    qc = fx * fx + fy * fy - r * r
    disc = qb * qb - 4 * qa * qc
    a_in = math.hypot(a[0] - cx, a[1] - cy) < r
    if qa > 0 and disc >= 0:
        root = math.sqrt(disc)
        ts = [t for t in ((-qb - root) / (2 * qa), (-qb + root) / (2 * qa)) if 0 <= t <= 1]
        if ts:
            inner = 0.0 if a_in else 1.0
            t = min(ts, key=lambda t: abs(t - inner))
            return (a[0] + t * dx, a[1] + t * dy)
    outside = b if a_in else a
    ox, oy = outside[0] - cx, outside[1] - cy
    norm = math.hypot(ox, oy) or 1.0
    return (cx + r * ox / norm, cy + r * oy / norm)


#: The side of the grid cells `members` files regions under (m): it sets how many regions a
#: point is compared with, never which one it is found in.
MEMBER_CELL = 1.0


class RegionGrid:
    """Regions filed by grid cell, so that the region of a point is found among the few whose
    bounding box, widened by a cell, covers its cell, not among every region of a model that
    grows with every target. Built once for all the traces of a learning step."""

    def __init__(self, regions: list[Region]) -> None:
        self.centres = np.array([(g.x, g.y) for g in regions], dtype=np.float64).reshape(-1, 2)
        self.radii = np.array([g.r for g in regions], dtype=np.float64)
        lo = np.floor((self.centres - self.radii[:, None]) / MEMBER_CELL).astype(np.int64) - 1
        hi = np.floor((self.centres + self.radii[:, None]) / MEMBER_CELL).astype(np.int64) + 1
        self._origin = lo.min(axis=0) if len(lo) else np.zeros(2, dtype=np.int64)
        self._size = (hi.max(axis=0) - self._origin + 1) if len(hi) else np.zeros(2, np.int64)
        keys: list[npt.NDArray[np.int64]] = []
        owners: list[npt.NDArray[np.int64]] = []
        for i in range(len(regions)):
            xs = np.arange(lo[i, 0], hi[i, 0] + 1) - self._origin[0]
            ys = np.arange(lo[i, 1], hi[i, 1] + 1) - self._origin[1]
            keys.append((xs[:, None] * self._size[1] + ys[None, :]).ravel())
            owners.append(np.full(len(xs) * len(ys), i, dtype=np.int64))
        key = np.concatenate(keys) if keys else np.zeros(0, dtype=np.int64)
        owner = np.concatenate(owners) if owners else np.zeros(0, dtype=np.int64)
        order = np.lexsort((owner, key))  # by cell, then region: a cell's candidates in order
        self._keys, self._owners = key[order], owner[order]

    def members(self, trace: npt.NDArray[np.float64]) -> npt.NDArray[np.int64]:
        """For each trace point, the first region strictly containing it (|p - C| < r), or -1."""
        out = np.full(len(trace), -1, dtype=np.int64)
        if not len(self.radii) or len(trace) == 0:
            return out
        cells = np.floor(trace / MEMBER_CELL).astype(np.int64) - self._origin
        on = ((cells >= 0) & (cells < self._size)).all(axis=1)  # off the grid: in no region
        point_key = np.where(on, cells[:, 0] * self._size[1] + cells[:, 1], -1)
        left = np.searchsorted(self._keys, point_key, side="left")
        counts = np.searchsorted(self._keys, point_key, side="right") - left
        point = np.repeat(np.arange(len(trace)), counts)
        offsets = np.arange(len(point)) - np.repeat(np.cumsum(counts) - counts, counts)
        region = self._owners[np.repeat(left, counts) + offsets]
        centres = self.centres
        d = np.hypot(trace[point, 0] - centres[region, 0], trace[point, 1] - centres[region, 1])
        inside = d < self.radii[region]
        found, first = np.unique(point[inside], return_index=True)
        out[found] = region[inside][first]
        return out


#: Crossings remembered at most by a `Crossings` (then it starts afresh).
CROSSINGS_KEPT = 200_000


class Crossings:
    """`crossing`'s answers by their arguments: the traces never change and most regions
    outlive a target, so relearning the exits after each target asks mostly the same ones."""

    def __init__(self, kept: int = CROSSINGS_KEPT) -> None:
        self.kept = kept
        self._known: dict[tuple[float, ...], Point] = {}

    def __call__(self, a: Point, b: Point, region: Region) -> Point:
        key = (a[0], a[1], b[0], b[1], region.x, region.y, region.r)
        found = self._known.get(key)
        if found is None:
            if len(self._known) >= self.kept:
                self._known.clear()
            found = self._known[key] = crossing(a, b, region)
        return found


def learn_exits(
    regions: list[Region],
    traces: Sequence[npt.NDArray[np.float64]],
    merge: float,
    crossings: Crossings | None = None,
) -> None:
    """Clear every region's exits and relearn them from all traces (positions of each
    task and markers of each trail), merging exits closer than `merge` m. A trace is walked
    from one entry into a region to the next: where it stays inside one nothing happens
    but the last place it stayed moving on."""
    cross = crossings if crossings is not None else crossing
    for region in regions:
        region.exits = []
    #: (region, to) -> its exits so far to that region: the only ones a new one may merge with
    ways: dict[tuple[int, int], list[Point]] = {}

    def add(region: int, point: Point, to: int) -> None:
        kept = ways.setdefault((region, to), [])
        px, py = point
        for x, y in kept:  # a plain loop: this runs for every crossing of every trace
            if math.hypot(x - px, y - py) < merge:
                return  # the same way out, seen again (and exact duplicates)
        kept.append((float(px), float(py)))
        regions[region].exits.append(RegionExit(float(px), float(py), int(to)))

    lengths = [len(t) for t in traces]
    if not regions or not sum(lengths):
        return
    # every trace at once (one pass over the grid), each walked on its own below
    every = np.concatenate([np.asarray(t, dtype=np.float64).reshape(-1, 2) for t in traces])
    inside = RegionGrid(regions).members(every)
    owner = np.repeat(np.arange(len(traces)), lengths)
    stay = np.zeros(len(inside), dtype=bool)
    stay[1:] = (inside[1:] != -1) & (inside[1:] == inside[:-1]) & (owner[1:] == owner[:-1])
    entries = np.flatnonzero((inside != -1) & ~stay)
    # the last index up to each one at which a trace stayed in its region
    stayed = np.maximum.accumulate(np.where(stay, np.arange(len(inside)), -1))
    # only the entries are walked: the arrays are read there, not turned into lists whole
    # (the traces grow with every target and are walked again after each)
    walk = zip(
        entries.tolist(),
        inside[entries].tolist(),
        owner[entries].tolist(),
        stayed[np.maximum(entries - 1, 0)].tolist(),
        strict=True,
    )

    def point(i: int) -> Point:
        return (every.item(i, 0), every.item(i, 1))

    trace = -1
    start = b = -1  # the region the trace is in, and the last place it was so
    for j, cur, of, stayed_before in walk:
        if of != trace:  # a new trace: nothing found yet
            trace, start = of, -1
        if start == -1:
            start, b = cur, j
            continue
        if cur != start:  # re-entering `start` after a gap changes nothing
            b = max(b, stayed_before)
            add(start, cross(point(b), point(b + 1), regions[start]), cur)
            add(cur, cross(point(j - 1), point(j), regions[cur]), start)
            start, b = cur, j  # the region just entered is the new start

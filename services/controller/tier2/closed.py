"""Memory, per target, of the ways found closed: where a seen wall blocked a planned route.

The grid plans with the freespace assumption: what the laser has not seen counts as open.
When the way to a target lies behind a long wall, every unseen door along it looks open in
turn, and the planner proposes them one after another, each a little farther than the last.
A wall found across one such way says something about the unseen floor near it (walls run
on): so the unseen cells around every place found closed cost more for the rest of this
target, over a radius that grows with the number of ways found closed, until a way that
keeps clear of them all (or through seen floor) is the cheaper guess.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from services.controller.tier2.grid import GridMap
from services.controller.tier2.maps import add_discs
from services.controller.tier2.params import ClosedParams

Point = tuple[float, float]
FloatArray = npt.NDArray[np.float64]
CostArray = npt.NDArray[np.float32]


class ClosedWays:
    """The places this target's routes were found closed at, and the penalty they earn."""

    def __init__(self, params: ClosedParams) -> None:
        self.params = params
        self.points: list[Point] = []

    def new_target(self) -> None:
        """A new target: what was closed on the way to the last one says nothing here."""
        self.points = []

    def close(self, point: Point) -> None:
        """A seen wall closed the route at `point` (kept at most `max_points`; a place
        within a cell of one already kept adds nothing)."""
        p = self.params
        if p.max_points == 0 or any(math.dist(point, q) < 0.1 for q in self.points):
            return
        self.points.append(point)
        del self.points[: -p.max_points]

    def judge(self, point: Point, route: FloatArray) -> None:
        """A route was blocked at `point` and `route` (its points) planned instead: when the
        new route keeps `away` from the point, the way through there is closed; when it
        still passes by, the wall only moved the route over, and nothing is remembered."""
        if passes_within(route, point) > self.params.away:
            self.close(point)

    @property
    def radius(self) -> float:
        """How far around each closed place the unseen floor is penalised (m; 0 until
        `after` places were found closed)."""
        p = self.params
        n = len(self.points) - p.after
        return 0.0 if n <= 0 else min(p.radius + p.growth * (n - 1), p.max_radius)

    def penalise(self, base: CostArray, grid: GridMap) -> None:
        """Add `cost` per metre to the unblocked, never seen cells near any closed place."""
        if self.radius == 0 or self.params.cost == 0:
            return
        pts = np.array(self.points, dtype=np.float64)
        add_discs(base, grid, pts, self.radius, self.params.cost, skip=grid.observed, once=True)


def passes_within(route: FloatArray, point: Point) -> float:
    """How near the polyline `route` (n x 2) comes to `point` (m; inf without a leg)."""
    if route.shape[0] == 0:
        return math.inf
    a, b = route[:-1], route[1:]
    if a.shape[0] == 0:
        return math.dist(point, (float(route[0, 0]), float(route[0, 1])))
    p = np.array(point, dtype=np.float64)
    d = b - a
    den = np.maximum((d * d).sum(axis=1), 1e-12)
    t = np.clip(((p - a) * d).sum(axis=1) / den, 0.0, 1.0)
    near = a + t[:, None] * d
    return float(np.sqrt(((near - p) ** 2).sum(axis=1)).min())


def blocking_point(grid: GridMap, a: Point, b: Point, radius: float) -> Point:
    """Where along a-b the seen walls come nearest (the first such place, sampled per cell):
    the place a blocked leg is closed at."""
    length = math.dist(a, b)
    n = max(1, math.ceil(length / grid.cell))
    best, at = math.inf, a
    for k in range(n + 1):
        t = k / n
        p = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
        d = float(grid.dist[grid.index(*p)])
        if d < best - 1e-6:
            best, at = d, p
        if d < radius * 0.5:
            break
    return at

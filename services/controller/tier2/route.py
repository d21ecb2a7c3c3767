"""From a searched path of grid cells to the route the robot follows: line-of-sight
shortening on the inflated grid, a waypoint at every doorway the route passes, and the
landmark of each waypoint ("doorway", "corner" or "").

Landmarks are read off the occupancy grid (occupied cells only, not the inflation):

- doorway: across the route (perpendicular to it) walls stand on both sides within
  `door_width` in all, and `door_flank` metres before and after along the route the
  passage is wider by `door_widening` (or open): a short constriction between walls,
  not a narrow corridor. Doorways are found at the local minima of the clearance along
  the route, so the waypoint stands in the passage, however the shortening placed the
  turn points around it.
- corner: the route turns there by at least `corner_turn`, and a wall lies within
  `corner_distance` on the inside of the turn (left of both the incoming and the outgoing
  leg for a left turn): it turns at an obstacle, not in open floor.

A waypoint that is both (a turn inside a doorway) is a "doorway", the more telling name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import numpy.typing as npt

from services.controller.tier2.grid import OccupancyGrid
from services.controller.tier2.params import RouteParams
from services.controller.tier2.search import shortcut

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

DOORWAY, CORNER = "doorway", "corner"
#: Points of a route closer than this are one point (m).
SAME_POINT = 0.3
#: How many points past the last straight success the shortening keeps trying.
PATIENCE = 40


@dataclass(frozen=True)
class Route:
    """start, the waypoints, goal (as rows of `points`), and each waypoint's landmark."""

    points: FloatArray
    landmarks: tuple[str, ...]

    @property
    def waypoints(self) -> FloatArray:
        return self.points[1:-1]

    @property
    def goal(self) -> tuple[float, float]:
        return (float(self.points[-1, 0]), float(self.points[-1, 1]))

    @property
    def length(self) -> float:
        return polyline_length(self.points)

    def key(self, cell: float) -> tuple[tuple[int, int], ...]:
        """The waypoints rounded to the grid: equal keys are the same route."""
        return tuple((round(x / cell), round(y / cell)) for x, y in self.points[1:-1])


def polyline_length(points: FloatArray) -> float:
    if len(points) < 2:
        return 0.0
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


@numba.njit(cache=True, nogil=True)
def ray_to_wall(occ: npt.NDArray[np.bool_], nx: int, ny: int, x0: float, y0: float,
                cell: float, x: float, y: float, dx: float, dy: float,
                limit: float) -> float:  # fmt: skip
    """Distance along (dx, dy) from (x, y) to the first occupied cell, or inf within limit."""
    steps = math.ceil(limit / (0.5 * cell))
    for k in range(1, steps + 1):
        t = k * 0.5 * cell
        ix = math.floor((x + t * dx - x0) / cell)
        iy = math.floor((y + t * dy - y0) / cell)
        if 0 <= ix < nx and 0 <= iy < ny and occ[iy * nx + ix]:
            return t
    return np.inf


def passage_width(grid: OccupancyGrid, x: float, y: float, heading: float,
                  limit: float) -> float:  # fmt: skip
    """Wall-to-wall width across `heading` at (x, y); inf if either side is open."""
    px, py = -math.sin(heading), math.cos(heading)
    args = (grid.occ, grid.nx, grid.ny, grid.x0, grid.y0, grid.cell, x, y)
    return float(ray_to_wall(*args, px, py, limit) + ray_to_wall(*args, -px, -py, limit))


def is_doorway(grid: OccupancyGrid, x: float, y: float, heading: float,
               params: RouteParams) -> bool:  # fmt: skip
    width = passage_width(grid, x, y, heading, params.door_width)
    if width > params.door_width:
        return False
    wider = width + params.door_widening
    for side in (1.0, -1.0):
        fx = x + side * params.door_flank * math.cos(heading)
        fy = y + side * params.door_flank * math.sin(heading)
        if passage_width(grid, fx, fy, heading, wider) < wider:
            return False
    return True


def is_corner(grid: OccupancyGrid, before: FloatArray, here: FloatArray, after: FloatArray,
              params: RouteParams) -> bool:  # fmt: skip
    u, v = here - before, after - here
    nu, nv = float(np.hypot(*u)), float(np.hypot(*v))
    if nu == 0 or nv == 0:
        return False
    cross = float(u[0] * v[1] - u[1] * v[0])
    turn = math.atan2(cross, float(u @ v))
    if abs(turn) < params.corner_turn:
        return False
    r = params.corner_distance
    c = grid.cell
    i0, i1 = max(int((here[0] - r - grid.x0) / c), 0), min(int((here[0] + r - grid.x0) / c) + 1,
                                                            grid.nx)  # fmt: skip
    j0, j1 = max(int((here[1] - r - grid.y0) / c), 0), min(int((here[1] + r - grid.y0) / c) + 1,
                                                            grid.ny)  # fmt: skip
    if i0 >= i1 or j0 >= j1:
        return False
    window = grid.occ.reshape(grid.shape)[j0:j1, i0:i1]
    jj, ii = np.nonzero(window)
    if not len(jj):
        return False
    px = grid.x0 + (ii + i0 + 0.5) * c - here[0]
    py = grid.y0 + (jj + j0 + 0.5) * c - here[1]
    side = math.copysign(1.0, cross)
    near = np.hypot(px, py) <= r
    inside_u = side * (u[0] * py - u[1] * px) > 0
    inside_v = side * (v[0] * py - v[1] * px) > 0
    return bool((near & inside_u & inside_v).any())


def _doorways_on(grid: OccupancyGrid, a: FloatArray, b: FloatArray,
                 params: RouteParams) -> list[FloatArray]:  # fmt: skip
    """Doorway points on segment a-b: local minima of clearance that pass `is_doorway`."""
    length = float(np.hypot(*(b - a)))
    if length < 2 * SAME_POINT:
        return []
    heading = math.atan2(b[1] - a[1], b[0] - a[0])
    t = np.arange(SAME_POINT, length - SAME_POINT, grid.cell)
    if len(t) < 3:
        return []
    xs, ys = a[0] + t * math.cos(heading), a[1] + t * math.sin(heading)
    ix = np.clip(((xs - grid.x0) / grid.cell).astype(np.int64), 0, grid.nx - 1)
    iy = np.clip(((ys - grid.y0) / grid.cell).astype(np.int64), 0, grid.ny - 1)
    clear = grid.dist[iy * grid.nx + ix]
    half = params.door_width / 2
    out: list[FloatArray] = []
    k = 1
    while k < len(t) - 1:
        if clear[k] <= half and clear[k] <= clear[k - 1] and clear[k] <= clear[k + 1]:
            # the middle of a flat-bottomed minimum
            end = k
            while end + 1 < len(t) and clear[end + 1] == clear[k]:
                end += 1
            mid = (k + end) // 2
            if is_doorway(grid, float(xs[mid]), float(ys[mid]), heading, params):
                out.append(np.array([xs[mid], ys[mid]]))
            k = end + 1
        else:
            k += 1
    return [p for i, p in enumerate(out)
            if i == 0 or float(np.hypot(*(p - out[i - 1]))) > 2 * SAME_POINT]  # fmt: skip


def build_route(grid: OccupancyGrid, cells: IntArray, start: tuple[float, float],
                goal: tuple[float, float], lethal: float,
                params: RouteParams) -> Route:  # fmt: skip
    """The route along a searched path: shortened, with doorways, and landmarks."""
    keep = shortcut(cells, grid.dist, grid.nx, grid.ny, grid.x0, grid.y0, grid.cell,
                    lethal + params.shortcut_margin, PATIENCE)  # fmt: skip
    xs, ys = grid.centre(cells[keep])
    points = np.column_stack([xs, ys])
    points[0] = start
    points[-1] = goal
    if len(points) == 1:
        points = np.array([start, goal], dtype=np.float64)
    return route_through(grid, points, params)


def route_through(grid: OccupancyGrid, points: FloatArray, params: RouteParams) -> Route:
    """A route along given points (start ... goal): doorway points added, landmarks set."""
    out: list[FloatArray] = [points[0]]
    last = len(points) - 1
    for i in range(last):
        a, b = points[i], points[i + 1]
        for door in _doorways_on(grid, a, b, params):
            if float(np.hypot(*(door - out[-1]))) > SAME_POINT:
                out.append(door)
        if i + 1 == last:
            if len(out) > 1 and float(np.hypot(*(b - out[-1]))) <= SAME_POINT:
                out.pop()  # a waypoint on top of the goal
            out.append(b)
        elif float(np.hypot(*(b - out[-1]))) > SAME_POINT:
            out.append(b)
    route = np.array(out, dtype=np.float64).reshape(-1, 2)
    marks = []
    for i in range(1, len(route) - 1):
        before, here, after = route[i - 1], route[i], route[i + 1]
        heading = math.atan2(after[1] - before[1], after[0] - before[0])
        if is_doorway(grid, float(here[0]), float(here[1]), heading, params):
            marks.append(DOORWAY)
        elif is_corner(grid, before, here, after, params):
            marks.append(CORNER)
        else:
            marks.append("")
    return Route(route, tuple(marks))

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

import itertools
import math
from dataclasses import dataclass, field

import numba
import numpy as np
import numpy.typing as npt

from services.controller.tier2.grid import OccupancyGrid
from services.controller.tier2.params import RouteParams
from services.controller.tier2.search import segment_min, shortcut

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

DOORWAY, CORNER = "doorway", "corner"
#: Points of a route closer than this are one point (m).
SAME_POINT = 0.3
#: How many points past the last straight success the shortening keeps trying.
PATIENCE = 40


LINEUP, DOOR, EXIT = "lineup", "door", "exit"


@dataclass(frozen=True)
class Route:
    """start, the waypoints, goal (as rows of `points`), each waypoint's landmark, and its
    role in threading a tight doorway: "lineup" (on the door's axis before it), "door"
    (its centre), "exit" (on the axis after it), or ""; `axes` holds, for those three,
    the door's axis (unit, along the route) and `centres` the door's centre."""

    points: FloatArray
    landmarks: tuple[str, ...]
    roles: tuple[str, ...] = ()
    axes: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    centres: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))

    def __post_init__(self) -> None:
        n = len(self.points) - 2
        if not self.roles:
            object.__setattr__(self, "roles", ("",) * max(n, 0))
        if len(self.axes) != max(n, 0):
            object.__setattr__(self, "axes", np.zeros((max(n, 0), 2)))
        if len(self.centres) != max(n, 0):
            object.__setattr__(self, "centres", np.full((max(n, 0), 2), np.nan))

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


def _kept(grid: OccupancyGrid, cells: IntArray, wanted: float) -> IntArray:
    return shortcut(cells, grid.dist, grid.nx, grid.ny, grid.x0, grid.y0, grid.cell, wanted,
                    PATIENCE)  # fmt: skip


def build_route(grid: OccupancyGrid, cells: IntArray, start: tuple[float, float],
                goal: tuple[float, float], lethal: float,
                params: RouteParams) -> Route:  # fmt: skip
    """The route along a searched path: shortened, with doorways, and landmarks.

    A path that begins (or ends) in the lethal margin, where the robot stands or the goal
    was moved to, keeps the point where it leaves (enters) it: shortening across the
    margin would run the route along the wall the robot must first get away from."""
    wanted = lethal + params.shortcut_margin
    clear = grid.dist[cells] >= lethal
    cuts = [0]
    if not clear[0] and clear.any():
        cuts.append(int(np.argmax(clear)))
    if not clear[-1] and clear.any():
        cuts.append(len(cells) - 1 - int(np.argmax(clear[::-1])))
    cuts.append(len(cells) - 1)
    cuts = sorted(set(cuts))
    keep: list[int] = [0]
    for a, b in itertools.pairwise(cuts):
        if b > a:
            keep += [a + int(k) for k in _kept(grid, cells[a : b + 1], wanted)[1:]]
    xs, ys = grid.centre(cells[np.array(keep, dtype=np.int64)])
    points = np.column_stack([xs, ys])
    if len(points) == 1:
        points = np.array([start, goal], dtype=np.float64)
    points[0] = start
    points[-1] = goal
    return route_through(grid, points, lethal, params)


def route_through(grid: OccupancyGrid, points: FloatArray, lethal: float,
                  params: RouteParams) -> Route:  # fmt: skip
    """A route along given points (start ... goal): doorway points added, landmarks set,
    and tight doorways given a line-up point before and an exit point after."""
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
    return _thread_doors(grid, route, marks, lethal, params)


@numba.njit(cache=True, nogil=True)
def _bilinear(dist: npt.NDArray[np.float32], nx: int, ny: int, x0: float, y0: float,
              cell: float, x: float, y: float) -> float:  # fmt: skip
    gx = (x - x0) / cell - 0.5
    gy = (y - y0) / cell - 0.5
    i = min(max(math.floor(gx), 0), nx - 2)
    j = min(max(math.floor(gy), 0), ny - 2)
    fx = min(max(gx - i, 0.0), 1.0)
    fy = min(max(gy - j, 0.0), 1.0)
    a = dist[j * nx + i] * (1 - fx) + dist[j * nx + i + 1] * fx
    b = dist[(j + 1) * nx + i] * (1 - fx) + dist[(j + 1) * nx + i + 1] * fx
    return float(a * (1 - fy) + b * fy)


@numba.njit(cache=True, nogil=True)
def _ridge(dist: npt.NDArray[np.float32], nx: int, ny: int, x0: float, y0: float, cell: float,
           cx: float, cy: float, heading: float) -> tuple[float, float, float, float]:  # fmt: skip
    """The straight line through the door that keeps farthest from the walls: over
    directions within 35 deg of the route and offsets across it, the line (through
    (cx, cy) shifted) whose least clearance over +-0.5 m is largest. (x, y, angle, that
    clearance); ties prefer the route's direction and the planned centre."""
    best = (-1.0, 0.0, 0.0, 0.0)
    for a in range(-35, 36):
        psi = heading + a * math.pi / 180.0
        ux, uy = math.cos(psi), math.sin(psi)
        for o in range(-20, 21):
            px = cx - uy * o * 0.01
            py = cy + ux * o * 0.01
            least = np.inf
            for k in range(-10, 11):
                v = _bilinear(dist, nx, ny, x0, y0, cell, px + ux * k * 0.05, py + uy * k * 0.05)
                if v < least:
                    least = v
            score = least - 1e-4 * (abs(a) + abs(o))
            if score > best[0]:
                best = (score, px, py, psi)
    return best[1], best[2], best[3], best[0]


def door_axis(grid: OccupancyGrid, centre: FloatArray, along: FloatArray,
              limit: float) -> tuple[FloatArray, FloatArray, float]:  # fmt: skip
    """(centre between the jambs, axis through the door oriented like `along`, width):
    the axis is the ridge of the distance field through the door, the line that keeps
    farthest from both jambs; the width is measured across it on the grid."""
    heading = math.atan2(float(along[1]), float(along[0]))
    x, y, psi, _ = _ridge(grid.dist, grid.nx, grid.ny, grid.x0, grid.y0, grid.cell,
                          float(centre[0]), float(centre[1]), heading)  # fmt: skip
    n = np.array([math.cos(psi), math.sin(psi)])
    mid = np.array([x, y])
    width = passage_width(grid, x, y, psi, limit)
    return mid, n, width


def _thread_doors(grid: OccupancyGrid, route: FloatArray, marks: list[str], lethal: float,
                  params: RouteParams) -> Route:  # fmt: skip
    """Before every doorway narrower than `thread_width`, a line-up point on its axis, and
    after it an exit point: AvoidWalls lets the robot through such a door only when it
    drives in almost along the axis, aimed at the centre (the Enforcer threads it)."""
    points: list[FloatArray] = [route[0]]
    landmarks: list[str] = []
    roles: list[str] = []
    axes: list[FloatArray] = []
    centres: list[FloatArray] = []
    none = np.array([np.nan, np.nan])

    def add(p: FloatArray, mark: str, role: str, axis: FloatArray, c: FloatArray) -> None:
        points.append(p)
        landmarks.append(mark)
        roles.append(role)
        axes.append(axis)
        centres.append(c)

    for i in range(1, len(route) - 1):
        here, mark = route[i], marks[i - 1]
        threaded = False
        if mark == DOORWAY:
            along = route[i + 1] - route[i - 1]
            along = along / max(float(np.hypot(*along)), 1e-9)
            c, n, width = door_axis(grid, here, along, params.door_width)
            if width < params.thread_width:
                floor = min(lethal, float(_clearance(grid, c, c))) - 0.03
                low = params.lineup_min
                entry = _on_axis(grid, points[-1], c, -n, floor, lethal, params.lineup, low)
                leave = _on_axis(grid, route[i + 1], c, n, floor, lethal, params.exit, low)
                if entry is not None and leave is not None:
                    add(entry, "", LINEUP, n, c)
                    add(c, DOORWAY, DOOR, n, c)
                    add(leave, "", EXIT, n, c)
                    threaded = True
        if not threaded:
            add(here, mark, "", np.zeros(2), none)
    points.append(route[-1])
    return Route(np.array(points).reshape(-1, 2), tuple(landmarks), tuple(roles),
                 np.array(axes).reshape(-1, 2), np.array(centres).reshape(-1, 2))  # fmt: skip


def _clearance(grid: OccupancyGrid, a: FloatArray, b: FloatArray, skip: float = 0.0) -> float:
    return float(segment_min(grid.dist, grid.nx, grid.ny, grid.x0, grid.y0, grid.cell,
                             float(a[0]), float(a[1]), float(b[0]), float(b[1]), skip))  # fmt: skip


def _on_axis(grid: OccupancyGrid, neighbour: FloatArray, c: FloatArray, n: FloatArray,
             floor: float, lethal: float, far: float,
             near: float) -> FloatArray | None:  # fmt: skip
    """The point on the door's axis, `far` (or less, down to `near`) from its centre along
    n, that joins both the door and the neighbouring route point in straight lines on the
    grid (None: the floor leaves no room to line up)."""
    d = max(far, near)
    while d >= near - 1e-9:
        p = c + d * n
        if (grid.dist[grid.index(float(p[0]), float(p[1]))] >= lethal
                and _clearance(grid, p, c) >= floor
                and _clearance(grid, neighbour, p) >= min(lethal, floor)):  # fmt: skip
            return p
        d -= 0.1
    return None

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

from services.controller.tier2.grid import GridMap
from services.controller.tier2.params import RouteParams
from services.controller.tier2.search import shortcut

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
    the door's axis (unit, along the route), `centres` its centre, `widths` its width."""

    points: FloatArray
    landmarks: tuple[str, ...]
    roles: tuple[str, ...] = ()
    axes: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    centres: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    #: Per waypoint, the door's width (inf where there is no door to thread).
    widths: FloatArray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        n = len(self.points) - 2
        if not self.roles:
            object.__setattr__(self, "roles", ("",) * max(n, 0))
        if len(self.axes) != max(n, 0):
            object.__setattr__(self, "axes", np.zeros((max(n, 0), 2)))
        if len(self.centres) != max(n, 0):
            object.__setattr__(self, "centres", np.full((max(n, 0), 2), np.nan))
        if len(self.widths) != max(n, 0):
            object.__setattr__(self, "widths", np.full(max(n, 0), np.inf))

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
def ray_to_wall(
    occ: npt.NDArray[np.bool_],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    x: float,
    y: float,
    dx: float,
    dy: float,
    limit: float,
) -> float:
    """Distance along (dx, dy) from (x, y) to the first occupied cell, or inf within limit."""
    steps = math.ceil(limit / (0.5 * cell))
    for k in range(1, steps + 1):
        t = k * 0.5 * cell
        ix = math.floor((x + t * dx - x0) / cell)
        iy = math.floor((y + t * dy - y0) / cell)
        if 0 <= ix < nx and 0 <= iy < ny and occ[iy * nx + ix]:
            return t
    return np.inf


@numba.njit(cache=True, nogil=True)
def _narrowest(
    occ: npt.NDArray[np.bool_],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    x: float,
    y: float,
    limit: float,
) -> tuple[float, float]:
    widths = np.empty(36)
    for k in range(36):
        phi = math.pi * k / 36
        ux, uy = math.cos(phi), math.sin(phi)
        # A line wider than `limit` is no answer (callers read only widths within it): the
        # second ray need only reach what the first one left of the limit.
        one = ray_to_wall(occ, nx, ny, x0, y0, cell, x, y, ux, uy, limit)
        other = np.inf
        if one <= limit:
            other = ray_to_wall(occ, nx, ny, x0, y0, cell, x, y, -ux, -uy, limit - one)
        widths[k] = one + other if one + other <= limit else np.inf
    least = widths.min()
    if not np.isfinite(least):
        return least, 0.0
    sx = 0.0
    sy = 0.0
    for k in range(36):
        if widths[k] <= least + 1e-9:
            sx += math.cos(2 * math.pi * k / 36)
            sy += math.sin(2 * math.pi * k / 36)
    return least, (0.5 * math.atan2(sy, sx)) % math.pi


def narrowest(grid: GridMap, x: float, y: float, limit: float) -> tuple[float, float]:
    """(width, direction) of the narrowest wall-to-wall line through (x, y) over 36
    directions; width inf when every such line is wider than `limit`. Widths
    are measured in half-cell steps, so several directions tie: their mean is taken (of
    the doubled angles: directions are equal modulo pi)."""
    width, phi = _narrowest(grid.occ, *grid.frame, x, y, limit)
    return float(width), float(phi)


def is_doorway(grid: GridMap, x: float, y: float, params: RouteParams) -> bool:
    """A short constriction between walls: the narrowest line through the point is at
    most `door_width` wall to wall, and `door_flank` before and after along the passage
    (perpendicular to that line) the same line is wider by `door_widening`, or open."""
    return bool(
        _is_doorway(
            grid.occ,
            *grid.frame,
            x,
            y,
            params.door_width,
            params.door_flank,
            params.door_widening,
        )
    )


def is_corner(
    grid: GridMap,
    before: FloatArray,
    here: FloatArray,
    after: FloatArray,
    params: RouteParams,
) -> bool:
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
    i0, i1 = (
        max(int((here[0] - r - grid.x0) / c), 0),
        min(int((here[0] + r - grid.x0) / c) + 1, grid.nx),
    )
    j0, j1 = (
        max(int((here[1] - r - grid.y0) / c), 0),
        min(int((here[1] + r - grid.y0) / c) + 1, grid.ny),
    )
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


@numba.njit(cache=True, nogil=True)
def _is_doorway(
    occ: npt.NDArray[np.bool_],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    x: float,
    y: float,
    door_width: float,
    door_flank: float,
    door_widening: float,
) -> bool:
    width, phi = _narrowest(occ, nx, ny, x0, y0, cell, x, y, door_width)
    if width > door_width:
        return False
    wider = width + door_widening
    across = phi + math.pi / 2  # the flanks' widths are measured across the passage
    px, py = -math.sin(across), math.cos(across)
    for side in (1.0, -1.0):
        fx = x + side * door_flank * math.cos(across)
        fy = y + side * door_flank * math.sin(across)
        there = ray_to_wall(occ, nx, ny, x0, y0, cell, fx, fy, px, py, wider) + ray_to_wall(
            occ, nx, ny, x0, y0, cell, fx, fy, -px, -py, wider
        )
        if there < wider:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def _widens_at(
    clear: npt.NDArray[np.float32], step: float, last: float, mid: int, flank: float, rise: float
) -> bool:
    for side in (-1.0, 1.0):
        at = mid * step + side * flank
        j = min(max(round(at / step), 0), clear.shape[0] - 1)
        if clear[j] >= rise or not 0.0 <= at <= last:
            return True
    return False


@numba.njit(cache=True, nogil=True)
def _doorway_points(
    occ: npt.NDArray[np.bool_],
    dist: npt.NDArray[np.float32],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    ax: float,
    ay: float,
    bx: float,
    by: float,
    door_width: float,
    door_flank: float,
    door_widening: float,
    same: float,
) -> FloatArray:
    """Rows (distance from a, x, y) of the doorways on segment a-b (see _doorways_on)."""
    length = math.hypot(bx - ax, by - ay)
    found = np.empty((0, 3))
    if length < 2 * cell:
        return found
    heading = math.atan2(by - ay, bx - ax)
    step = cell / 2
    n = math.ceil((length + 1e-9) / step)
    ux, uy = math.cos(heading), math.sin(heading)
    xs = np.empty(n)
    ys = np.empty(n)
    clear = np.empty(n, dtype=np.float32)
    for k in range(n):
        t = k * step
        xs[k] = ax + t * ux
        ys[k] = ay + t * uy
        i = min(max(int((xs[k] - x0) / cell), 0), nx - 1)
        j = min(max(int((ys[k] - y0) / cell), 0), ny - 1)
        clear[k] = dist[j * nx + i]
    last = (n - 1) * step
    half = door_width / 2
    out: list[tuple[float, float, float]] = []
    k = 0
    while k < n:
        lower = clear[k - 1] if k > 0 else np.inf
        if clear[k] <= half and clear[k] <= lower:
            end = k  # the middle of a flat-bottomed minimum
            while end + 1 < n and clear[end + 1] == clear[k]:
                end += 1
            upper = clear[end + 1] if end + 1 < n else np.inf
            mid = (k + end) // 2
            rise = clear[mid] + door_widening / 4
            if clear[k] <= upper and _widens_at(clear, step, last, mid, door_flank, rise):
                # Crossing obliquely, the route is nearest a jamb before the door's plane:
                # the doorway is the point near the minimum where the passage is narrowest.
                best_w = np.inf
                best_j = -1
                width, _ = _narrowest(occ, nx, ny, x0, y0, cell, xs[mid], ys[mid], door_width)
                lo, hi, by_ = mid, mid + 1, 1
                if width > door_width:
                    lo, hi, by_ = max(mid - 6, 0), min(mid + 7, n), 2
                for j in range(lo, hi, by_):
                    if j != mid:
                        width, _ = _narrowest(occ, nx, ny, x0, y0, cell, xs[j], ys[j], door_width)
                    if width <= door_width and (best_j < 0 or width < best_w):
                        best_w, best_j = width, j
                if best_j >= 0:
                    j = best_j
                    if _is_doorway(
                        occ,
                        nx,
                        ny,
                        x0,
                        y0,
                        cell,
                        xs[j],
                        ys[j],
                        door_width,
                        door_flank,
                        door_widening,
                    ) and (not out or j * step - out[-1][0] > 2 * same):
                        out.append((j * step, xs[j], ys[j]))
            k = end + 1
        else:
            k += 1
    if out:
        found = np.empty((len(out), 3))
        for r in range(len(out)):
            found[r, 0], found[r, 1], found[r, 2] = out[r]
    return found


def _doorways_on(
    grid: GridMap, a: FloatArray, b: FloatArray, params: RouteParams
) -> list[tuple[float, FloatArray]]:
    """Doorway points on segment a-b, as (distance from a, point): the local minima of
    clearance along it (sampled every half cell) that widen `door_flank` before or after
    (a corridor's flat minimum is no doorway) and pass `is_doorway`, one per doorway."""
    rows = _doorway_points(
        grid.occ,
        grid.dist,
        *grid.frame,
        float(a[0]),
        float(a[1]),
        float(b[0]),
        float(b[1]),
        params.door_width,
        params.door_flank,
        params.door_widening,
        SAME_POINT,
    )
    return [(float(r[0]), np.array([r[1], r[2]])) for r in rows]


def _kept(grid: GridMap, cells: IntArray, wanted: float) -> IntArray:
    return shortcut(cells, grid.dist, *grid.frame, wanted, PATIENCE)


def build_route(
    grid: GridMap,
    cells: IntArray,
    start: tuple[float, float],
    goal: tuple[float, float],
    lethal: float,
    params: RouteParams,
) -> Route:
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


def route_through(grid: GridMap, points: FloatArray, lethal: float, params: RouteParams) -> Route:
    """A route along given points (start ... goal): a waypoint in every doorway it passes
    (a turn point nearer a doorway than SAME_POINT gives way to it when the legs around
    stay clear), landmarks set, and tight doorways threaded."""
    out: list[FloatArray] = [points[0]]
    doors: list[bool] = [False]
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        for _, door in _doorways_on(grid, a, b, params):
            if float(np.hypot(*(door - out[-1]))) > 1e-6:
                out.append(door)
                doors.append(True)
        out.append(b)
        doors.append(False)
    keep = _thin(grid, out, doors, lethal)
    route = np.array([out[k] for k in keep], dtype=np.float64).reshape(-1, 2)
    is_door = [doors[k] for k in keep]
    marks = []
    for i in range(1, len(route) - 1):
        before, here, after = route[i - 1], route[i], route[i + 1]
        if is_door[i] or is_doorway(grid, float(here[0]), float(here[1]), params):
            marks.append(DOORWAY)
        elif is_corner(grid, before, here, after, params):
            marks.append(CORNER)
        else:
            marks.append("")
    return _thread_doors(grid, route, marks, lethal, params)


def _thin(grid: GridMap, points: list[FloatArray], doors: list[bool], lethal: float) -> list[int]:
    """Indices of the points to keep: the ends and doorways always; another point within
    SAME_POINT of its predecessor or successor is dropped when the leg that replaces it
    keeps the clearance of the two it replaces."""
    keep = list(range(len(points)))
    changed = True
    while changed:
        changed = False
        for pos in range(1, len(keep) - 1):
            i, before, after = keep[pos], keep[pos - 1], keep[pos + 1]
            if doors[i]:
                continue
            near = min(
                float(np.hypot(*(points[i] - points[before]))),
                float(np.hypot(*(points[i] - points[after]))),
            )
            if near > SAME_POINT:
                continue
            floor = min(
                _clearance(grid, points[before], points[i]),
                _clearance(grid, points[i], points[after]),
                lethal,
            )
            if _clearance(grid, points[before], points[after]) >= floor - 1e-6:
                del keep[pos]
                changed = True
                break
    return keep


@numba.njit(cache=True, nogil=True)
def _bilinear(
    dist: npt.NDArray[np.float32],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    x: float,
    y: float,
) -> float:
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
def _ridge(
    dist: npt.NDArray[np.float32],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    cx: float,
    cy: float,
    psi: float,
) -> tuple[float, float, float]:
    """The line along `psi` through the door that keeps farthest from the walls: over
    offsets across it (1 cm steps, up to 0.2 m), the one whose least clearance over
    +-0.5 m is largest. (x, y, that clearance); ties prefer the planned centre."""
    ux, uy = math.cos(psi), math.sin(psi)
    best = (-1.0, cx, cy)
    for o in range(-20, 21):
        px = cx - uy * o * 0.01
        py = cy + ux * o * 0.01
        least = np.inf
        for k in range(-10, 11):
            v = _bilinear(dist, nx, ny, x0, y0, cell, px + ux * k * 0.05, py + uy * k * 0.05)
            if v < least:
                least = v
        score = least - 1e-4 * abs(o)
        if score > best[0]:
            best = (score, px, py)
    return best[1], best[2], best[0]


def door_axis(
    grid: GridMap, centre: FloatArray, along: FloatArray, limit: float
) -> tuple[FloatArray, FloatArray, float]:
    """(centre between the jambs, axis through the door oriented like `along`, width):
    the axis is perpendicular to the narrowest wall-to-wall line through the door, and
    the centre the point across it that keeps farthest from both jambs."""
    width, phi = narrowest(grid, float(centre[0]), float(centre[1]), limit)
    psi = phi + math.pi / 2
    n = np.array([math.cos(psi), math.sin(psi)])
    if float(n @ along) < 0:
        n = -n
        psi += math.pi
    x, y, _ = _ridge(
        grid.dist,
        grid.nx,
        grid.ny,
        grid.x0,
        grid.y0,
        grid.cell,
        float(centre[0]),
        float(centre[1]),
        psi,
    )
    return np.array([x, y]), n, width


def _thread_doors(
    grid: GridMap, route: FloatArray, marks: list[str], lethal: float, params: RouteParams
) -> Route:
    """Before every doorway narrower than `thread_width`, a line-up point on its axis, and
    after it an exit point: AvoidWalls lets the robot through such a door only when it
    drives in almost along the axis, aimed at the centre (the Enforcer threads it)."""
    points: list[FloatArray] = [route[0]]
    landmarks: list[str] = []
    roles: list[str] = []
    axes: list[FloatArray] = []
    centres: list[FloatArray] = []
    widths: list[float] = []
    none = np.array([np.nan, np.nan])

    def add(
        p: FloatArray,
        mark: str,
        role: str,
        axis: FloatArray,
        c: FloatArray,
        width: float = math.inf,
    ) -> None:
        points.append(p)
        landmarks.append(mark)
        roles.append(role)
        axes.append(axis)
        centres.append(c)
        widths.append(width)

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
                    add(entry, "", LINEUP, n, c, width)
                    add(c, DOORWAY, DOOR, n, c, width)
                    add(leave, "", EXIT, n, c, width)
                    threaded = True
        if not threaded:
            add(here, mark, "", np.zeros(2), none)
    points.append(route[-1])
    return Route(
        np.array(points).reshape(-1, 2),
        tuple(landmarks),
        tuple(roles),
        np.array(axes).reshape(-1, 2),
        np.array(centres).reshape(-1, 2),
        np.array(widths, dtype=np.float64),
    )


def _clearance(grid: GridMap, a: FloatArray, b: FloatArray, skip: float = 0.0) -> float:
    return grid.clearance((float(a[0]), float(a[1])), (float(b[0]), float(b[1])), skip)


def _on_axis(
    grid: GridMap,
    neighbour: FloatArray,
    c: FloatArray,
    n: FloatArray,
    floor: float,
    lethal: float,
    far: float,
    near: float,
) -> FloatArray | None:
    """The point on the door's axis, `far` (or less, down to `near`) from its centre along
    n, that joins both the door and the neighbouring route point in straight lines on the
    grid (None: the floor leaves no room to line up)."""
    d = max(far, near)
    while d >= near - 1e-9:
        p = c + d * n
        if (
            grid.dist[grid.index(float(p[0]), float(p[1]))] >= lethal
            and _clearance(grid, p, c) >= floor
            and _clearance(grid, neighbour, p) >= min(lethal, floor)
        ):
            return p
        d -= 0.1
    return None

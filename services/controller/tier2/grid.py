"""An occupancy grid built from the robot's own scans at its known poses.

Cells are unknown, free or occupied. Every scan is cast into the grid (a beam clears the
cells it crosses and marks the cell it ends in); log-odds steps weigh a hit more than a
miss, so a wall survives beams that graze it. Beside occupancy the grid keeps, for every
cell, the distance from its centre to the nearest wall point seen (capped), updated
incrementally from the cells whose state changed: inflation and the cost of nearness to
walls are read off it. The first hit point of each occupied cell is kept, so distances
are measured to where the wall was seen, not to a cell centre (half a cell more precise).

The grid grows when the robot sees beyond it (no map and no bounds are given), up to a
bounded number of cells. `from_walls` builds the same grid from a world's true walls, for
comparison only.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
import numpy.typing as npt

from common import records
from services.controller.perception import Scan
from services.controller.tier2.params import GridParams
from services.controller.tier2.search import segment_min, segment_seen
from services.sim.dda import first_crossings

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
Point = tuple[float, float]

UNKNOWN, FREE, OCCUPIED = 0, 1, 2
FORMAT = "whynav-occupancy/1"


@numba.njit(cache=True, nogil=True)
def _integrate(
    ox: float,
    oy: float,
    angles: FloatArray,
    ranges: FloatArray,
    range_max: float,
    x0: float,
    y0: float,
    cell: float,
    nx: int,
    ny: int,
    logodds: npt.NDArray[np.int16],
    observed: npt.NDArray[np.bool_],
    occ: npt.NDArray[np.bool_],
    hit_x: npt.NDArray[np.float32],
    hit_y: npt.NDArray[np.float32],
    hit: int,
    miss: int,
    lo: int,
    hi: int,
    at: int,
    end_gap: float,
    flips_on: IntArray,
    flips_off: IntArray,
    counts: IntArray,
) -> None:
    """Cast every beam: clear the cells before its end, mark the cell it ends in."""
    gx = (ox - x0) / cell
    gy = (oy - y0) / cell
    for b in range(angles.shape[0]):
        length = ranges[b]
        if not (length >= 0.0):  # NaN or negative: no information
            continue
        is_hit = length < range_max - 1e-6
        length = min(length, range_max)
        dx = math.cos(angles[b])
        dy = math.sin(angles[b])
        cx, cy, step_x, step_y, next_x, next_y, delta_x, delta_y = first_crossings(
            gx, gy, dx, dy, cell
        )
        clear_to = length - end_gap if is_hit else length
        while True:
            leave = min(next_x, next_y)
            if leave > clear_to:
                break  # this cell holds (or lies near) the beam's end
            if 0 <= cx < nx and 0 <= cy < ny:
                c = cy * nx + cx
                observed[c] = True
                # Written out rather than called: a call per cell costs 10x the update.
                value = max(int(logodds[c]) - miss, lo)
                logodds[c] = value
                if occ[c] and value < at:
                    occ[c] = False
                    if counts[1] < flips_off.shape[0]:
                        flips_off[counts[1]] = c
                    counts[1] += 1
            if next_x < next_y:
                next_x += delta_x
                cx += step_x
            else:
                next_y += delta_y
                cy += step_y
        if not is_hit:
            continue
        px = ox + length * dx
        py = oy + length * dy
        hx = math.floor((px - x0) / cell)
        hy = math.floor((py - y0) / cell)
        if 0 <= hx < nx and 0 <= hy < ny:
            c = hy * nx + hx
            observed[c] = True
            if math.isnan(hit_x[c]):  # the cell's first hit
                hit_x[c] = px
                hit_y[c] = py
            value = min(int(logodds[c]) + hit, hi)
            logodds[c] = value
            if not occ[c] and value >= at:
                occ[c] = True
                if counts[0] < flips_on.shape[0]:
                    flips_on[counts[0]] = c
                counts[0] += 1


@numba.njit(cache=True, nogil=True)
def _stamp(
    cells: IntArray,
    hit_x: npt.NDArray[np.float32],
    hit_y: npt.NDArray[np.float32],
    dist: npt.NDArray[np.float32],
    x0: float,
    y0: float,
    cell: float,
    nx: int,
    ny: int,
    cap: float,
) -> None:
    """Lower the distance field around each occupied cell's wall point."""
    reach = math.ceil(cap / cell) + 1
    for k in range(cells.shape[0]):
        c = cells[k]
        px = hit_x[c]
        py = hit_y[c]
        if math.isnan(px):
            px = x0 + (c % nx + 0.5) * cell
            py = y0 + (c // nx + 0.5) * cell
        ix = c % nx
        iy = c // nx
        for j in range(max(iy - reach, 0), min(iy + reach + 1, ny)):
            cy = y0 + (j + 0.5) * cell - py
            for i in range(max(ix - reach, 0), min(ix + reach + 1, nx)):
                cx = x0 + (i + 0.5) * cell - px
                d = math.sqrt(cx * cx + cy * cy)
                t = j * nx + i
                if d < dist[t]:
                    dist[t] = d


@numba.njit(cache=True, nogil=True)
def _restore(
    cells: IntArray,
    occ: npt.NDArray[np.bool_],
    hit_x: npt.NDArray[np.float32],
    hit_y: npt.NDArray[np.float32],
    dist: npt.NDArray[np.float32],
    x0: float,
    y0: float,
    cell: float,
    nx: int,
    ny: int,
    cap: float,
) -> None:
    """Recompute the distance field around cells that stopped being occupied: reset it
    within the cap, then stamp again every occupied cell that can reach the window."""
    reach = math.ceil(cap / cell) + 1
    for k in range(cells.shape[0]):
        c = cells[k]
        ix = c % nx
        iy = c // nx
        for j in range(max(iy - reach, 0), min(iy + reach + 1, ny)):
            for i in range(max(ix - reach, 0), min(ix + reach + 1, nx)):
                dist[j * nx + i] = cap
    near = []
    for k in range(cells.shape[0]):
        c = cells[k]
        ix = c % nx
        iy = c // nx
        for j in range(max(iy - 2 * reach, 0), min(iy + 2 * reach + 1, ny)):
            for i in range(max(ix - 2 * reach, 0), min(ix + 2 * reach + 1, nx)):
                if occ[j * nx + i]:
                    near.append(j * nx + i)
    if near:  # each wall cell once, however many of the windows it is near
        cells_near = np.unique(np.array(near, dtype=np.int64))
        _stamp(cells_near, hit_x, hit_y, dist, x0, y0, cell, nx, ny, cap)


@numba.njit(cache=True, nogil=True)
def _free_run(
    occ: npt.NDArray[np.bool_],
    hit_x: npt.NDArray[np.float32],
    hit_y: npt.NDArray[np.float32],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    x: float,
    y: float,
    heading: float,
    distance: float,
    radius: float,
) -> float:
    ux, uy = math.cos(heading), math.sin(heading)
    ex, ey = x + distance * ux, y + distance * uy
    i0 = max(math.floor((min(x, ex) - radius - x0) / cell), 0)
    i1 = min(math.floor((max(x, ex) + radius - x0) / cell) + 1, nx)
    j0 = max(math.floor((min(y, ey) - radius - y0) / cell), 0)
    j1 = min(math.floor((max(y, ey) + radius - y0) / cell) + 1, ny)
    best = distance
    for j in range(j0, j1):
        for i in range(i0, i1):
            c = j * nx + i
            if not occ[c]:
                continue
            px, py = hit_x[c], hit_y[c]
            if math.isnan(px):
                px, py = x0 + (i + 0.5) * cell, y0 + (j + 0.5) * cell
            dx, dy = px - x, py - y
            ahead = dx * ux + dy * uy
            lateral = abs(-dx * uy + dy * ux)
            if lateral >= radius or ahead <= -radius:
                continue  # beside the path, or behind: driving on never nears it
            if dx * dx + dy * dy < radius * radius:
                if ahead > 0:
                    return 0.0  # that near already, and driving on comes nearer
                continue
            contact = ahead - math.sqrt(radius * radius - lateral * lateral)
            if contact < best:
                best = max(contact, 0.0)
    return best


@dataclass
class ScanUpdate:
    """What one scan changed: cells that became occupied, and cells that became free."""

    occupied: IntArray
    freed: IntArray


class GridMap:
    """Unknown / free / occupied cells over a growing rectangle, with a distance field."""

    def __init__(
        self, params: GridParams, dist_cap: float, bounds: tuple[float, float, float, float]
    ) -> None:
        self.params = params
        self.cell = params.cell
        self.dist_cap = float(dist_cap)
        #: Counts changes of occupancy, so that derived maps know when to rebuild.
        self.revision = 0
        #: Counts every scan or wall cast into the grid (free cells change without a
        #: revision): what a reader compares to know whether to draw again.
        self.updates = 0
        #: The grid reached `max_cells` and no longer grows: what lies beyond is not kept.
        self.clipped = False
        x0, y0, x1, y1 = bounds
        self.x0 = math.floor(x0 / self.cell) * self.cell
        self.y0 = math.floor(y0 / self.cell) * self.cell
        self.nx = max(1, math.ceil((x1 - self.x0) / self.cell))
        self.ny = max(1, math.ceil((y1 - self.y0) / self.cell))
        self._allocate()

    def _allocate(self) -> None:
        n = self.nx * self.ny
        self.logodds = np.zeros(n, dtype=np.int16)
        self.observed = np.zeros(n, dtype=np.bool_)
        self.occ = np.zeros(n, dtype=np.bool_)
        self.hit_x = np.full(n, np.nan, dtype=np.float32)
        self.hit_y = np.full(n, np.nan, dtype=np.float32)
        self.dist = np.full(n, self.dist_cap, dtype=np.float32)

    # ------------------------------------------------------------------ geometry

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nx)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return (self.x0, self.y0, self.x0 + self.nx * self.cell, self.y0 + self.ny * self.cell)

    def index(self, x: float, y: float) -> int:
        """The flat index of the cell holding (x, y), clamped to the grid."""
        ix = min(max(math.floor((x - self.x0) / self.cell), 0), self.nx - 1)
        iy = min(max(math.floor((y - self.y0) / self.cell), 0), self.ny - 1)
        return iy * self.nx + ix

    def contains(self, x: float, y: float) -> bool:
        x0, y0, x1, y1 = self.bounds
        return x0 <= x < x1 and y0 <= y < y1

    def centre(self, flat: int | IntArray) -> tuple[FloatArray, FloatArray]:
        flat = np.asarray(flat, dtype=np.int64)
        xs = self.x0 + (flat % self.nx + 0.5) * self.cell
        ys = self.y0 + (flat // self.nx + 0.5) * self.cell
        return np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64)

    def state(self) -> npt.NDArray[np.uint8]:
        """UNKNOWN, FREE or OCCUPIED per cell, shaped (ny, nx)."""
        out = np.where(self.occ, OCCUPIED, np.where(self.observed, FREE, UNKNOWN))
        return out.astype(np.uint8).reshape(self.shape)

    # ------------------------------------------------------------------ growth

    def ensure(self, xmin: float, ymin: float, xmax: float, ymax: float) -> bool:
        """Grow so that the box (with the margin) lies inside; True if the grid grew."""
        m = self.params.margin
        x0, y0, x1, y1 = self.bounds
        if xmin - m >= x0 and ymin - m >= y0 and xmax + m <= x1 and ymax + m <= y1:
            return False
        if self.clipped:
            return False
        g = self.params.grow_margin
        left = max(0, math.ceil((x0 - (xmin - g)) / self.cell)) if xmin - m < x0 else 0
        down = max(0, math.ceil((y0 - (ymin - g)) / self.cell)) if ymin - m < y0 else 0
        right = max(0, math.ceil(((xmax + g) - x1) / self.cell)) if xmax + m > x1 else 0
        up = max(0, math.ceil(((ymax + g) - y1) / self.cell)) if ymax + m > y1 else 0
        nx, ny = self.nx + left + right, self.ny + down + up
        if nx * ny > self.params.max_cells:
            self.clipped = True
            return False
        old = {
            k: getattr(self, k).reshape(self.shape)
            for k in ("logodds", "observed", "occ", "hit_x", "hit_y")
        }
        self.x0 -= left * self.cell
        self.y0 -= down * self.cell
        oldx, oldy = self.nx, self.ny
        self.nx, self.ny = nx, ny
        self._allocate()
        for name, values in old.items():
            getattr(self, name).reshape(self.shape)[down : down + oldy, left : left + oldx] = values
        self._restamp_all()
        self.revision += 1
        return True

    def _restamp_all(self) -> None:
        self.dist[:] = self.dist_cap
        cells = np.flatnonzero(self.occ)
        if len(cells):
            _stamp(
                cells,
                self.hit_x,
                self.hit_y,
                self.dist,
                self.x0,
                self.y0,
                self.cell,
                self.nx,
                self.ny,
                self.dist_cap,
            )

    # ------------------------------------------------------------------ updates

    def integrate(self, scan: Scan) -> ScanUpdate:
        """Cast one scan from its pose into the grid."""
        ex, ey = scan.endpoints
        finite = np.isfinite(ex) & np.isfinite(ey)
        if finite.any():
            self.ensure(
                min(float(ex[finite].min()), scan.x),
                min(float(ey[finite].min()), scan.y),
                max(float(ex[finite].max()), scan.x),
                max(float(ey[finite].max()), scan.y),
            )
        angles = np.asarray(
            scan.theta + scan.angle_min + np.arange(scan.n) * scan.angle_increment, dtype=np.float64
        )
        p = self.params
        self.updates += 1
        flips_on = np.empty(scan.n * 2, dtype=np.int64)
        flips_off = np.empty(scan.n * 8, dtype=np.int64)
        counts = np.zeros(2, dtype=np.int64)
        _integrate(
            scan.x,
            scan.y,
            angles,
            scan.ranges,
            scan.range_max,
            self.x0,
            self.y0,
            self.cell,
            self.nx,
            self.ny,
            self.logodds,
            self.observed,
            self.occ,
            self.hit_x,
            self.hit_y,
            p.hit,
            p.miss,
            p.clamp_low,
            p.clamp_high,
            p.occupied_at,
            p.end_gap,
            flips_on,
            flips_off,
            counts,
        )
        if counts[0] > len(flips_on) or counts[1] > len(flips_off):
            self._restamp_all()  # too many changes to list: rebuild the field
            self.revision += 1
            return ScanUpdate(np.flatnonzero(self.occ), np.zeros(0, dtype=np.int64))
        on = np.unique(flips_on[: counts[0]])
        off = np.unique(flips_off[: counts[1]])
        on, off = on[self.occ[on]], off[~self.occ[off]]
        if len(off):
            _restore(
                off,
                self.occ,
                self.hit_x,
                self.hit_y,
                self.dist,
                self.x0,
                self.y0,
                self.cell,
                self.nx,
                self.ny,
                self.dist_cap,
            )
        if len(on):
            _stamp(
                on,
                self.hit_x,
                self.hit_y,
                self.dist,
                self.x0,
                self.y0,
                self.cell,
                self.nx,
                self.ny,
                self.dist_cap,
            )
        if len(on) or len(off):
            self.revision += 1
        return ScanUpdate(on, off)

    def add_wall_points(self, xs: FloatArray, ys: FloatArray) -> None:
        """Mark cells as seen occupied at these wall points (for `from_walls`)."""
        self.ensure(float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))
        ix = np.floor((xs - self.x0) / self.cell).astype(np.int64)
        iy = np.floor((ys - self.y0) / self.cell).astype(np.int64)
        inside = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        flat = iy[inside] * self.nx + ix[inside]
        self.occ[flat] = True
        self.observed[flat] = True
        self.logodds[flat] = self.params.clamp_high
        # Every point is stamped (not only a cell's first): the field is then exact.
        order = np.arange(len(flat), dtype=np.int64)
        hx = xs[inside].astype(np.float32)
        hy = ys[inside].astype(np.float32)
        _stamp_points(
            hx, hy, order, self.dist, self.x0, self.y0, self.cell, self.nx, self.ny, self.dist_cap
        )
        self.hit_x[flat] = hx
        self.hit_y[flat] = hy
        self.revision += 1
        self.updates += 1

    # ------------------------------------------------------------------ queries

    @property
    def frame(self) -> tuple[int, int, float, float, float]:
        """(nx, ny, x0, y0, cell): how the compiled kernels see the grid's cells."""
        return (self.nx, self.ny, self.x0, self.y0, self.cell)

    @property
    def extent(self) -> tuple[float, float, int, int]:
        """(x0, y0, nx, ny): what a map made over the grid must be made again for."""
        return (self.x0, self.y0, self.nx, self.ny)

    def clearance(self, a: Point, b: Point, skip: float = 0.0) -> float:
        """The least distance to a wall seen along the segment a-b, the first `skip` m
        from a left out (m; the distance field's cap when nothing is near)."""
        return float(segment_min(self.dist, *self.frame, a[0], a[1], b[0], b[1], skip))

    def clear(self, a: Point, b: Point, radius: float, skip: float = 0.0) -> bool:
        """Every point of the segment a-b (past `skip`) keeps `radius` from the walls seen."""
        return self.clearance(a, b, skip) >= radius

    def clear_from(self, a: Point, b: Point, radius: float, margin: float) -> bool:
        """As `clear`, for a line the robot drives from where it stands at a: the part of it
        within the lethal `margin` it may stand in there is left out (it is there already),
        and a cell more."""
        near = float(self.dist[self.index(*a)])
        skip = max(0.0, margin - near) + self.cell if near < margin else 0.0
        return self.clear(a, b, radius, skip)

    def free_run(self, x: float, y: float, heading: float, distance: float, radius: float) -> float:
        """How far (at most `distance`) a disc of `radius` at (x, y) may drive along
        `heading` before it comes that near to a wall point the grid has seen (0 when it is
        that near already): the walls remembered, beside those the current scan shows."""
        return float(
            _free_run(
                self.occ, self.hit_x, self.hit_y, *self.frame, x, y, heading, distance, radius
            )
        )

    def seen(self, a: Point, b: Point) -> bool:
        """Every cell the segment a-b crosses has been seen."""
        return bool(segment_seen(self.observed, *self.frame, a[0], a[1], b[0], b[1]))

    def lethal(self, radius: float) -> npt.NDArray[np.bool_]:
        """Cells whose centre lies nearer than `radius` to a wall point (flat)."""
        return np.asarray(self.dist < radius)

    def to_record(self) -> records.OccupancyGrid:
        """The grid as the record others read (`controller/occupancy`, the run folder):
        cell states only, which is all a drawing or a client needs."""
        return records.OccupancyGrid(
            origin_x=self.x0,
            origin_y=self.y0,
            resolution=self.cell,
            width=self.nx,
            height=self.ny,
            cells=self.state().tobytes(),
            revision=self.updates,
        )

    # ------------------------------------------------------------------ persistence

    def to_npz(self) -> bytes:
        """The grid as npz bytes (the distance field is rebuilt on loading)."""
        out = io.BytesIO()
        np.savez_compressed(
            out,
            format=np.array(FORMAT),
            origin=np.array([self.x0, self.y0]),
            shape=np.array(self.shape),
            cell=np.array(self.cell),
            dist_cap=np.array(self.dist_cap),
            logodds=self.logodds.reshape(self.shape),
            observed=self.observed.reshape(self.shape),
            hit_x=self.hit_x.reshape(self.shape),
            hit_y=self.hit_y.reshape(self.shape),
        )
        return out.getvalue()

    @classmethod
    def from_npz(cls, data: bytes, params: GridParams) -> GridMap:
        """A grid saved by `to_npz`; its cell size wins over the parameters'."""
        with np.load(io.BytesIO(data), allow_pickle=False) as f:
            if "format" not in f or str(f["format"]) != FORMAT:
                raise ValueError(f"not a {FORMAT} file")
            cell = float(f["cell"])
            ny, nx = (int(v) for v in f["shape"])
            x0, y0 = (float(v) for v in f["origin"])
            grid = cls(
                _with_cell(params, cell),
                float(f["dist_cap"]),
                (x0, y0, x0 + nx * cell, y0 + ny * cell),
            )
            grid.x0, grid.y0, grid.nx, grid.ny = x0, y0, nx, ny
            grid._allocate()
            grid.logodds[:] = f["logodds"].ravel()
            grid.observed[:] = f["observed"].ravel()
            grid.hit_x[:] = f["hit_x"].ravel()
            grid.hit_y[:] = f["hit_y"].ravel()
        grid.occ[:] = grid.logodds >= grid.params.occupied_at
        grid._restamp_all()
        return grid


@numba.njit(cache=True, nogil=True)
def _stamp_points(
    px: npt.NDArray[np.float32],
    py: npt.NDArray[np.float32],
    order: IntArray,
    dist: npt.NDArray[np.float32],
    x0: float,
    y0: float,
    cell: float,
    nx: int,
    ny: int,
    cap: float,
) -> None:
    reach = math.ceil(cap / cell) + 1
    for k in order:
        ix = math.floor((px[k] - x0) / cell)
        iy = math.floor((py[k] - y0) / cell)
        for j in range(max(iy - reach, 0), min(iy + reach + 1, ny)):
            cy = y0 + (j + 0.5) * cell - py[k]
            for i in range(max(ix - reach, 0), min(ix + reach + 1, nx)):
                cx = x0 + (i + 0.5) * cell - px[k]
                d = math.sqrt(cx * cx + cy * cy)
                t = j * nx + i
                if d < dist[t]:
                    dist[t] = d


def _with_cell(params: GridParams, cell: float) -> GridParams:
    import msgspec

    return msgspec.structs.replace(params, cell=cell)


def grid_around(params: GridParams, dist_cap: float, x: float, y: float) -> GridMap:
    """An empty grid around a first pose (it grows with what the robot sees)."""
    m = params.margin
    return GridMap(params, dist_cap, (x - m, y - m, x + m, y + m))


def from_walls(params: GridParams, dist_cap: float, walls: FloatArray) -> GridMap:
    """The grid of the world's true walls, every cell known: an upper bound for comparing
    against the grid the robot builds from its scans. Never the default."""
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    if not len(walls):
        raise ValueError("walls: a world without walls has nothing to build a grid from")
    xs, ys = [], []
    step = params.cell / 4
    for ax, ay, bx, by in walls:
        n = max(2, math.ceil(math.hypot(bx - ax, by - ay) / step) + 1)
        t = np.linspace(0.0, 1.0, n)
        xs.append(ax + t * (bx - ax))
        ys.append(ay + t * (by - ay))
    px, py = np.concatenate(xs), np.concatenate(ys)
    grid = GridMap(
        params, dist_cap, (float(px.min()), float(py.min()), float(px.max()), float(py.max()))
    )
    grid.ensure(float(px.min()), float(py.min()), float(px.max()), float(py.max()))
    grid.add_wall_points(px, py)
    grid.observed[:] = True
    return grid


def save_grid(grid: GridMap, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(grid.to_npz())
    return path


def load_grid(path: str | Path, params: GridParams) -> GridMap:
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise ValueError(f"cannot read occupancy grid {path}: {e.strerror}") from None
    try:
        return GridMap.from_npz(data, params)
    except (ValueError, KeyError, OSError) as e:
        raise ValueError(f"{path}: not an occupancy grid ({e})") from None

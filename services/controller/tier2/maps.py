"""Per-cell maps the planners search and score by: the wall-aware base cost from the grid,
and the multipliers that say where the spatial model knows the floor (regions with their
exits, trails, conveyors, the skeleton), rasterised onto the grid once per model revision."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
import numpy.typing as npt

from common.records import RegionExit
from services.controller.tier2.grid import GridMap
from services.controller.tier2.params import CostParams, ModelPlannerParams
from services.spatial_model.queries import ModelIndex

FloatArray = npt.NDArray[np.float64]
CostArray = npt.NDArray[np.float32]
BLOCKED = -1.0


@numba.njit(cache=True, nogil=True)
def _base_cost(
    dist: CostArray,
    observed: npt.NDArray[np.bool_],
    lethal: float,
    radius: float,
    weight: float,
    unknown: float,
    out: CostArray,
) -> None:
    span = max(radius - lethal, 1e-9)
    for i in range(dist.shape[0]):
        d = dist[i]
        if d < lethal:
            out[i] = BLOCKED
            continue
        c = 1.0
        if d < radius:
            f = (radius - d) / span
            c += weight * f * f
        if not observed[i]:
            c += unknown
        out[i] = c


def base_cost(
    grid: GridMap, cost: CostParams, lethal: float, out: CostArray | None = None
) -> CostArray:
    """Cost per metre of every cell: 1, plus the nearness to walls (quadratic from
    `wall_weight` at the lethal distance to 0 at `cost_radius`), plus `unknown_cost` where
    never seen; BLOCKED (negative) nearer a wall than `lethal`. Written into `out` when it
    fits (a buffer kept from plan to plan: a fresh one costs its pages' first touch)."""
    out = _buffer(out, grid.nx * grid.ny)
    _base_cost(
        grid.dist, grid.observed, lethal, cost.cost_radius, cost.wall_weight, cost.unknown_cost, out
    )
    return out


def open_around(
    base: CostArray,
    grid: GridMap,
    x: float,
    y: float,
    within: float,
    physical: float,
    value: float,
) -> None:
    """Let a search leave (or reach) a place in the lethal margin: cells within `within`
    of (x, y) that the robot's disc physically fits (clear by `physical`) stay passable,
    at the dearest unblocked cost."""
    c = grid.cell
    i0 = max(int((x - within - grid.x0) / c), 0)
    i1 = min(int((x + within - grid.x0) / c) + 1, grid.nx)
    j0 = max(int((y - within - grid.y0) / c), 0)
    j1 = min(int((y + within - grid.y0) / c) + 1, grid.ny)
    if i0 >= i1 or j0 >= j1:
        return
    jj, ii = np.mgrid[j0:j1, i0:i1]
    flat = (jj * grid.nx + ii).ravel()
    cx = grid.x0 + (ii.ravel() + 0.5) * c
    cy = grid.y0 + (jj.ravel() + 0.5) * c
    near = np.hypot(cx - x, cy - y) <= within
    fits = grid.dist[flat] >= physical
    chosen = flat[near & fits & (base[flat] < 0)]
    base[chosen] = value


@numba.njit(cache=True, nogil=True)
def _add_discs(
    out: CostArray,
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    xs: FloatArray,
    ys: FloatArray,
    r: float,
    value: float,
    skip: npt.NDArray[np.bool_],
    once: bool,
) -> None:
    hit = np.zeros(nx * ny if once else 0, dtype=np.bool_)
    masked = skip.shape[0] > 0
    for k in range(xs.shape[0]):
        i0 = max(math.floor((xs[k] - r - x0) / cell), 0)
        i1 = min(math.floor((xs[k] + r - x0) / cell) + 1, nx)
        j0 = max(math.floor((ys[k] - r - y0) / cell), 0)
        j1 = min(math.floor((ys[k] + r - y0) / cell) + 1, ny)
        for j in range(j0, j1):
            cy = y0 + (j + 0.5) * cell - ys[k]
            for i in range(i0, i1):
                cx = x0 + (i + 0.5) * cell - xs[k]
                t = j * nx + i
                if not (cx * cx + cy * cy <= r * r and out[t] >= 0) or (masked and skip[t]):
                    continue
                if once:
                    if hit[t]:
                        continue
                    hit[t] = True
                out[t] += value


_NO_SKIP = np.zeros(0, dtype=np.bool_)


def add_discs(
    base: CostArray,
    grid: GridMap,
    points: FloatArray,
    radius: float,
    value: float,
    *,
    skip: npt.NDArray[np.bool_] | None = None,
    once: bool = False,
) -> None:
    """Add `value` per metre to the unblocked cells within `radius` of each point (a cell
    within several discs gets it from each; with `once`, once), but not to those `skip`
    holds (one flag per cell)."""
    _add_discs(
        base,
        *grid.frame,
        points[:, 0].copy(),
        points[:, 1].copy(),
        radius,
        value,
        _NO_SKIP if skip is None else skip,
        once,
    )


@numba.njit(cache=True, nogil=True)
def _paint_discs(
    out: CostArray,
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    xs: FloatArray,
    ys: FloatArray,
    rs: FloatArray,
    value: float,
) -> None:
    for k in range(xs.shape[0]):
        r = rs[k]
        i0 = max(math.floor((xs[k] - r - x0) / cell), 0)
        i1 = min(math.floor((xs[k] + r - x0) / cell) + 1, nx)
        j0 = max(math.floor((ys[k] - r - y0) / cell), 0)
        j1 = min(math.floor((ys[k] + r - y0) / cell) + 1, ny)
        for j in range(j0, j1):
            cy = y0 + (j + 0.5) * cell - ys[k]
            for i in range(i0, i1):
                cx = x0 + (i + 0.5) * cell - xs[k]
                if cx * cx + cy * cy <= r * r:
                    out[j * nx + i] = value


@numba.njit(cache=True, nogil=True)
def _paint_segments(
    out: CostArray,
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    seg: FloatArray,
    width: float,
    value: float,
) -> None:
    for k in range(seg.shape[0]):
        ax, ay, bx, by = seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]
        i0 = max(math.floor((min(ax, bx) - width - x0) / cell), 0)
        i1 = min(math.floor((max(ax, bx) + width - x0) / cell) + 1, nx)
        j0 = max(math.floor((min(ay, by) - width - y0) / cell), 0)
        j1 = min(math.floor((max(ay, by) + width - y0) / cell) + 1, ny)
        ex = bx - ax
        ey = by - ay
        ll = ex * ex + ey * ey
        for j in range(j0, j1):
            py = y0 + (j + 0.5) * cell
            for i in range(i0, i1):
                px = x0 + (i + 0.5) * cell
                t = 0.0
                if ll > 0:
                    t = min(max(((px - ax) * ex + (py - ay) * ey) / ll, 0.0), 1.0)
                dx = px - (ax + t * ex)
                dy = py - (ay + t * ey)
                if dx * dx + dy * dy <= width * width:
                    out[j * nx + i] = value


#: A skeleton edge: (a, b, exit of a toward b, exit of b toward a, length a -> b).
Edge = tuple[int, int, tuple[float, float], tuple[float, float], float]


def skeleton_edges(index: ModelIndex) -> list[Edge]:
    """Every skeleton edge as (a, b, exit of a toward b, exit of b toward a, length of
    centre a -> exit -> exit -> centre b), taking the pair of exits that is shortest."""
    regions = index.model.regions
    # each region's exits by the region they lead to, in their order: an edge then looks
    # only at its own exits, not at every exit of both regions
    toward: list[dict[int, list[RegionExit]]] = []
    for region in regions:
        by_to: dict[int, list[RegionExit]] = {}
        for e in region.exits:
            by_to.setdefault(e.to, []).append(e)
        toward.append(by_to)
    out = []
    for a, b in index.model.skeleton:
        if a >= len(regions) or b >= len(regions):
            continue
        ra, rb = regions[a], regions[b]
        best: tuple[float, tuple[float, float], tuple[float, float]] | None = None
        for ea in toward[a].get(b, ()):
            for eb in toward[b].get(a, ()):
                length = (
                    math.hypot(ea.x - ra.x, ea.y - ra.y)
                    + math.hypot(eb.x - ea.x, eb.y - ea.y)
                    + math.hypot(rb.x - eb.x, rb.y - eb.y)
                )
                if best is None or length < best[0]:
                    best = (length, (ea.x, ea.y), (eb.x, eb.y))
        if best is not None:
            out.append((a, b, best[1], best[2], best[0]))
    return out


@dataclass
class ModelMaps:
    """The multipliers of one model revision on one grid extent (None: nothing known)."""

    key: tuple[int, float, float, int, int]
    regions: CostArray | None
    trails: CostArray | None
    conveyors: CostArray | None
    skeleton: CostArray | None
    #: The revision's skeleton edges (the skeleton planner's graph), worked out once.
    edges: list[Edge] = field(default_factory=list)


def _buffer(old: CostArray | None, n: int) -> CostArray:
    return old if old is not None and old.shape == (n,) else np.empty(n, dtype=np.float32)


def _filled(old: CostArray | None, n: int, value: float) -> CostArray:
    out = _buffer(old, n)
    out.fill(value)
    return out


def model_maps(
    index: ModelIndex | None,
    grid: GridMap,
    params: ModelPlannerParams,
    reuse: ModelMaps | None = None,
) -> ModelMaps:
    """The model's multipliers over the grid; `reuse`: maps no longer wanted whose arrays
    are written over (a fresh array costs its pages' first touch)."""
    key = (index.revision if index else -1, *grid.extent)
    if index is None:
        return ModelMaps(key, None, None, None, None)
    model = index.model
    n, g = grid.nx * grid.ny, grid
    args = g.frame
    regions = trails = conveyors = skeleton = None
    if model.regions:
        regions = _filled(reuse.regions if reuse else None, n, params.outside_regions)
        _paint_discs(
            regions,
            *args,
            index.centres[:, 0].copy(),
            index.centres[:, 1].copy(),
            index.radii.copy(),
            1.0,
        )
        exits = np.array([(e.x, e.y) for r in model.regions for e in r.exits]).reshape(-1, 2)
        if len(exits):
            _paint_discs(
                regions,
                *args,
                exits[:, 0].copy(),
                exits[:, 1].copy(),
                np.full(len(exits), params.exit_radius),
                1.0,
            )
    segments = [
        (a.x, a.y, b.x, b.y)
        for t in model.trails
        for a, b in zip(t.markers[:-1], t.markers[1:], strict=True)
    ]
    if segments:
        trails = _filled(reuse.trails if reuse else None, n, params.off_trail)
        _paint_segments(
            trails, *args, np.array(segments, dtype=np.float64), params.trail_width, 1.0
        )
    if model.conveyors:
        old = reuse.conveyors if reuse else None
        conveyors = _conveyor_map(model.conveyors, model.conveyor_cell, grid, params, old)
    edges = skeleton_edges(index)
    if edges:
        skeleton = _filled(reuse.skeleton if reuse else None, n, params.off_skeleton)
        pieces = []
        for a, b, xa, xb, _ in edges:
            ca, cb = model.regions[a], model.regions[b]
            pieces += [(ca.x, ca.y, *xa), (*xa, *xb), (*xb, cb.x, cb.y)]
        _paint_segments(
            skeleton, *args, np.array(pieces, dtype=np.float64), params.skeleton_width, 1.0
        )
    return ModelMaps(key, regions, trails, conveyors, skeleton, edges)


def _conveyor_map(
    conveyors: dict[str, int],
    cell: float,
    grid: GridMap,
    params: ModelPlannerParams,
    old: CostArray | None = None,
) -> CostArray:
    """1 + 1 / count in conveyor cells some trail entered, `no_conveyor` elsewhere."""
    keys = np.array([[int(v) for v in k.split(",")] for k in conveyors], dtype=np.int64)
    values = np.array(list(conveyors.values()), dtype=np.float32)
    lo = keys.min(axis=0)
    table = np.zeros(tuple(keys.max(axis=0) - lo + 1), dtype=np.float32)
    table[keys[:, 0] - lo[0], keys[:, 1] - lo[1]] = values
    out = _buffer(old, grid.nx * grid.ny)
    _paint_conveyors(out, *grid.frame, table, int(lo[0]), int(lo[1]), cell, params.no_conveyor)
    return out


@numba.njit(cache=True, nogil=True)
def _paint_conveyors(
    out: CostArray,
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    table: CostArray,
    lo_x: int,
    lo_y: int,
    conveyor_cell: float,
    none: float,
) -> None:
    """Each grid cell's conveyor cell (its centre's), from the table of counts."""
    tx, ty = table.shape
    for j in range(ny):
        ky = math.floor((y0 + (j + 0.5) * cell) / conveyor_cell) - lo_y
        for i in range(nx):
            kx = math.floor((x0 + (i + 0.5) * cell) / conveyor_cell) - lo_x
            count = 0.0
            if 0 <= kx < tx and 0 <= ky < ty:
                count = table[kx, ky]
            out[j * nx + i] = 1.0 + 1.0 / max(count, 1.0) if count > 0 else none

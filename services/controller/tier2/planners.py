"""The planners, and the vote between their candidate routes (docs/controller.md, "Tier 2";
the original's planners and vote: docs/semaforr.md §6.3).

Every planner has an objective: the integral along a route of its own per-metre cost
field, so that it can score any candidate, not only its own.

- distance: 1 + nearness to walls (+ the unknown cost) per metre; A* on it.
- regions: distance x 1 inside a learned region or near an exit, x `outside_regions`
  elsewhere; A* on it.
- trails: distance x 1 within `trail_width` of a trail, x `off_trail` elsewhere; A*.
- conveyors: distance x (1 + 1 / count) where trails went, x `no_conveyor` elsewhere; A*.
- skeleton: distance x 1 along region-exit-exit-region edges, x `off_skeleton` elsewhere;
  its candidate is Dijkstra over the skeleton, the legs between centres and exits by A*.

A planner whose part of the model is empty abstains: it neither proposes nor scores.
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass, field

import numba
import numpy as np
import numpy.typing as npt

from services.controller.tier2.grid import GridMap
from services.controller.tier2.maps import Edge, ModelMaps, skeleton_edges
from services.controller.tier2.params import Tier2Params
from services.controller.tier2.route import Route, build_route
from services.controller.tier2.search import Searcher, path_integral
from services.spatial_model.queries import ModelIndex

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
CostArray = npt.NDArray[np.float32]

TIE_TOLERANCE = 1e-9


@dataclass
class Problem:
    """One planning problem: where from, where to, on which grid and fields."""

    grid: GridMap
    start: tuple[float, float]
    goal: tuple[float, float]
    #: The distance planner's cost per metre (BLOCKED where the robot may not go).
    base: CostArray
    #: Per voting planner, the multiplier of `base` that is its objective (None: base).
    fields: dict[str, CostArray | None]
    lethal: float
    params: Tier2Params
    searcher: Searcher
    index: ModelIndex | None = None
    #: The index's skeleton edges, when worked out already (with its maps).
    edges: list[Edge] | None = None
    #: A* work, for the benchmarks: planner -> nodes expanded.
    expanded: dict[str, int] = field(default_factory=dict)

    @property
    def start_cell(self) -> int:
        return self.grid.index(*self.start)

    @property
    def goal_cell(self) -> int:
        return self.grid.index(*self.goal)


def objective_fields(maps: ModelMaps, planners: tuple[str, ...]) -> dict[str, CostArray | None]:
    """Each voting planner's multiplier; planners whose maps are empty are left out (and the
    crowd planners, whose fields tier2/crowd_planners.py makes)."""
    out: dict[str, CostArray | None] = {"distance": None}
    for name in planners[1:]:
        multiplier = getattr(maps, name, None)
        if multiplier is not None:
            out[name] = multiplier
    return out


def search(request: Problem, name: str, start: int, goal: int) -> IntArray | None:
    g = request.grid
    weight = 1.0 if name == "distance" else request.params.model.heuristic_weight
    cells, _, expanded = request.searcher.search(
        request.base, g.nx, g.ny, start, goal, g.cell, request.fields[name], weight
    )
    request.expanded[name] = request.expanded.get(name, 0) + int(expanded)
    return cells if len(cells) else None


def propose(request: Problem, name: str) -> Route | None:
    """The planner's own route from start to goal, or None (abstains, or no way)."""
    cells = proposed_cells(request, name)
    return None if cells is None else route_of(request, cells)


def proposed_cells(request: Problem, name: str) -> IntArray | None:
    """The cells of the planner's own way from start to goal, or None (abstains, no way)."""
    if name not in request.fields:
        return None
    if name == "skeleton":
        return _skeleton_cells(request)
    return search(request, name, request.start_cell, request.goal_cell)


def route_of(request: Problem, cells: IntArray) -> Route:
    return build_route(
        request.grid, cells, request.start, request.goal, request.lethal, request.params.route
    )


def score(request: Problem, name: str, route: Route) -> float:
    g = request.grid
    pts = route.points
    mult = request.fields[name]
    scale = np.zeros(0, dtype=np.float32) if mult is None else mult
    return float(path_integral(request.base, scale, *g.frame, pts[:, 0].copy(), pts[:, 1].copy()))


def known_share(request: Problem, name: str, route: Route) -> float | None:
    """The share of the route's length on what the planner's part of the model holds (a
    region or exit, a trail, a conveyor cell a trail went through, a skeleton edge): where
    its multiplier is below the one it gives the floor it knows nothing of. None for a
    planner without a model part (distance). Why may say a way "follows a route I know" only
    when this says it does."""
    field_ = request.fields.get(name)
    if field_ is None:
        return None
    m = request.params.model
    off = {
        "regions": m.outside_regions,
        "trails": m.off_trail,
        "conveyors": m.no_conveyor,
        "skeleton": m.off_skeleton,
    }.get(name, float(field_.max()))
    g = request.grid
    pts = route.points
    return float(_share_below(field_, *g.frame, pts[:, 0].copy(), pts[:, 1].copy(), off - 1e-6))


@numba.njit(cache=True, nogil=True)
def _share_below(
    values: CostArray,
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    xs: FloatArray,
    ys: FloatArray,
    below: float,
) -> float:
    """The share of a polyline's length (sampled every half cell per leg) on cells whose
    value is below `below`."""
    total = 0.0
    on = 0.0
    for s in range(xs.shape[0] - 1):
        ax, ay, bx, by = xs[s], ys[s], xs[s + 1], ys[s + 1]
        length = math.hypot(bx - ax, by - ay)
        total += length
        n = max(1, math.ceil(length / (cell / 2)))
        count = 0
        for k in range(n):
            t = (k + 0.5) / n
            i = min(max(int((ax + t * (bx - ax) - x0) / cell), 0), nx - 1)
            j = min(max(int((ay + t * (by - ay) - y0) / cell), 0), ny - 1)
            if values[j * nx + i] < below:
                count += 1
        on += length * count / n
    return on / total if total > 0 else 0.0


def _clear(request: Problem, a: tuple[float, float], b: tuple[float, float]) -> bool:
    return request.grid.clear(a, b, request.lethal)


def _nearest_region(request: Problem, point: tuple[float, float], nodes: set[int]) -> int:
    """The region holding the point, else the nearest whose centre it sees in a straight
    line on the grid (-1 if none of the five nearest)."""
    index = request.index
    assert index is not None
    here = index.region_of(*point)
    if here in nodes:
        return here
    d = np.hypot(index.centres[:, 0] - point[0], index.centres[:, 1] - point[1])
    for r in np.argsort(d)[:5]:
        c = (float(index.centres[r, 0]), float(index.centres[r, 1]))
        if int(r) in nodes and _clear(request, point, c):
            return int(r)
    return -1


def _skeleton_cells(request: Problem) -> IntArray | None:
    """Dijkstra over the skeleton (regions joined by exits, weighed by the length through
    the exits) from the robot's region to the target's, then A* (distance) along the
    chain start -> centre -> exit -> exit -> centre ... -> goal."""
    index = request.index
    if index is None:
        return None
    edges = request.edges if request.edges is not None else skeleton_edges(index)
    graph: dict[int, list[tuple[int, float, list[tuple[float, float]]]]] = {}
    for a, b, xa, xb, length in edges:
        graph.setdefault(a, []).append((b, length, [xa, xb]))
        graph.setdefault(b, []).append((a, length, [xb, xa]))
    nodes = set(graph)
    first = _nearest_region(request, request.start, nodes)
    last = _nearest_region(request, request.goal, nodes)
    if first < 0 or last < 0 or first == last:
        return None
    best = {first: 0.0}
    back: dict[int, tuple[int, list[tuple[float, float]]]] = {}
    queue = [(0.0, first)]
    while queue:
        d, r = heapq.heappop(queue)
        if r == last:
            break
        if d > best.get(r, math.inf):
            continue
        for s, length, via in graph.get(r, []):
            if d + length < best.get(s, math.inf):
                best[s] = d + length
                back[s] = (r, via)
                heapq.heappush(queue, (d + length, s))
    if last not in back:
        return None

    def centre(r: int) -> tuple[float, float]:
        return (float(index.centres[r, 0]), float(index.centres[r, 1]))

    chain: list[tuple[float, float]] = [centre(last)]
    r = last
    while r != first:
        prev, via = back[r]
        chain = [centre(prev), *via, *chain]
        r = prev
    points = [request.start, *chain, request.goal]
    g = request.grid
    cells: list[IntArray] = []
    for p, q in itertools.pairwise(points):
        ca, cb = g.index(p[0], p[1]), g.index(q[0], q[1])
        if ca == cb:
            continue
        leg = search(request, "distance", ca, cb)
        if leg is None:
            return None
        cells.append(leg if not cells else leg[1:])
    return np.concatenate(cells) if cells else None


# ---------------------------------------------------------------------------- the vote


@dataclass
class Candidate:
    """One distinct route, who proposed it, and how every voting planner rates it."""

    planners: list[str]
    route: Route
    #: planner -> its objective of this route (raw, its own units).
    costs: dict[str, float] = field(default_factory=dict)
    #: planner -> the normalised score in [0, 10] (0 = best of the candidates).
    scores: dict[str, float] = field(default_factory=dict)
    #: model planner -> the share of the route on what its part of the model holds.
    known: dict[str, float] = field(default_factory=dict)
    #: Why the candidate was not put to the vote ("" = it was).
    excluded: str = ""

    @property
    def total(self) -> float:
        return float(sum(self.scores.values()))


def normalise_costs(values: FloatArray) -> FloatArray:
    """The original's normalisation (docs/semaforr.md §6.3): (c - min) / ((max - min) / 10);
    all equal (or one) gives 0."""
    low, high = float(values.min()), float(values.max())
    if len(values) < 2 or high == low or not math.isfinite(high - low):
        return np.zeros_like(values)
    return np.clip(10.0 * (values - low) / (high - low), 0.0, 10.0)


def gather(request: Problem, proposers: tuple[str, ...] | None = None) -> list[Candidate]:
    """Every proposer's route (default: every voting planner), identical routes merged,
    each scored by every voting planner; routes far longer than the distance planner's
    are kept but excluded from the vote."""
    candidates: list[Candidate] = []
    seen: dict[tuple[tuple[int, int], ...], Candidate] = {}
    #: The same cells make the same route: it is built once.
    built: dict[bytes, Candidate] = {}
    for name in proposers or request.params.vote.planners:
        cells = proposed_cells(request, name)
        if cells is None:
            continue
        same = built.get(cells.tobytes())
        if same is not None:
            same.planners.append(name)
            continue
        route = route_of(request, cells)
        key = route.key(request.grid.cell)
        if key in seen:
            seen[key].planners.append(name)
            built[cells.tobytes()] = seen[key]
            continue
        candidate = Candidate([name], route)
        seen[key] = candidate
        built[cells.tobytes()] = candidate
        candidates.append(candidate)
    voters = [n for n in request.params.vote.planners if n in request.fields]
    for c in candidates:
        c.costs = {n: score(request, n, c.route) for n in voters}
        shares = {n: known_share(request, n, c.route) for n in voters}
        c.known = {n: share for n, share in shares.items() if share is not None}
    shortest = next((c for c in candidates if "distance" in c.planners), None)
    if shortest is not None:
        limit = request.params.vote.max_detour * shortest.route.length
        for c in candidates:
            if c.route.length > limit + 1e-9:
                c.excluded = "detour"
    return candidates


def vote(candidates: list[Candidate], rng: np.random.Generator) -> int:
    """Normalise each planner's costs over the voted candidates, sum them, and return the
    index of the least sum (ties broken by the seeded generator); -1 if none is voted."""
    voted = [i for i, c in enumerate(candidates) if not c.excluded]
    if not voted:
        return -1
    voters = list(candidates[voted[0]].costs)
    totals = np.zeros(len(voted))
    for name in voters:
        norm = normalise_costs(np.array([candidates[i].costs[name] for i in voted]))
        for k, i in enumerate(voted):
            candidates[i].scores[name] = float(norm[k])
        totals += norm
    best = np.flatnonzero(totals <= totals.min() + TIE_TOLERANCE)
    pick = int(best[0]) if len(best) == 1 else int(rng.choice(best))
    return voted[pick]


def runner_up(candidates: list[Candidate], chosen: int) -> int:
    """The alternative Why contrasts with: the distance planner's route when the chosen one
    is not it, else the voted candidate with the next least sum (-1 if none)."""
    if "distance" not in candidates[chosen].planners:
        return next((i for i, c in enumerate(candidates) if "distance" in c.planners), -1)
    others = [i for i, c in enumerate(candidates) if i != chosen and not c.excluded]
    if not others:
        return -1
    return min(others, key=lambda i: (candidates[i].total, i))

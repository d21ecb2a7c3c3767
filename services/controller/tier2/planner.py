"""Making a plan: where to go (the target, or the nearest place within reach of it off the
walls), every planner's route (or only the distance planner's, for a repair), the vote
between them, and the plan as the `Plan` record a decision carries."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import msgspec
import numpy as np

from common.people import CrowdModel
from common.records import Plan, PlanCandidate, Waypoint
from services.controller.tier2 import crowd_planners
from services.controller.tier2.closed import ClosedWays
from services.controller.tier2.grid import GridMap
from services.controller.tier2.maps import ModelMaps, add_discs, base_cost, model_maps, open_around
from services.controller.tier2.params import Tier2Params
from services.controller.tier2.planners import (
    Candidate,
    Problem,
    gather,
    objective_fields,
    runner_up,
    vote,
)
from services.controller.tier2.route import Route
from services.controller.tier2.search import CostArray, Searcher
from services.spatial_model.queries import ModelIndex

Point = tuple[float, float]


@dataclass(frozen=True)
class Reach:
    """The robot's measures a plan depends on: how far from walls a route keeps (`lethal`),
    how near one the robot's body still fits (`body`), and how near its target it must get."""

    lethal: float
    body: float
    target_radius: float


@dataclass(frozen=True)
class Planned:
    """A plan made: the route to follow and the record that describes it."""

    route: Route
    plan: Plan


class Planner:
    """The planners and their vote over the grid; it counts the plans it makes."""

    def __init__(self, params: Tier2Params, reach: Reach, rng: np.random.Generator) -> None:
        self.params = params
        self.reach = reach
        self.rng = rng
        self.searcher = Searcher()
        self.plans = 0
        self._maps: ModelMaps | None = None
        self._base: CostArray | None = None
        #: The crowd model the crowd planners plan over (set by the cycle; None: they abstain).
        self.crowd: CrowdModel | None = None

    def plan(
        self,
        grid: GridMap,
        here: Point,
        target: Point,
        index: ModelIndex | None,
        reason: str,
        strikes: list[Point],
        closed: ClosedWays | None = None,
    ) -> Planned | None:
        """A plan from `here` to `target` (None: no way is known there, or no goal off the
        walls within reach of it); `strikes` are places earlier plans got stuck at, `closed`
        the places this target's routes were found closed at."""
        began = time.perf_counter()
        grid.ensure(
            min(here[0], target[0]),
            min(here[1], target[1]),
            max(here[0], target[0]),
            max(here[1], target[1]),
        )
        goal = self.goal_point(grid, target)
        if goal is None or not grid.contains(*goal) or not grid.contains(*here):
            return None
        cost = self.params.cost
        lethal = self.reach.lethal
        base = self._base = base_cost(grid, cost, lethal, self._base)
        self.searcher.new_costs()
        dearest = 1.0 + cost.wall_weight + cost.unknown_cost
        near = lethal + grid.cell
        physical = self.reach.body - 0.5 * grid.cell
        open_around(base, grid, here[0], here[1], near + 0.3, physical, dearest)
        open_around(base, grid, goal[0], goal[1], near, physical, dearest)
        if strikes:
            replan = self.params.replan
            points = np.array(strikes, dtype=np.float64)
            add_discs(base, grid, points, replan.strike_radius, replan.strike_cost)
        if closed is not None:
            closed.penalise(base, grid)
        maps = self._model_maps(grid, index)
        fields = objective_fields(maps, self.params.vote.planners)
        fields |= crowd_planners.fields(self.crowd, grid, self.params.vote.planners, here, goal)
        request = Problem(
            grid, here, goal, base, fields, lethal, self.params, self.searcher, index, maps.edges
        )
        full = reason in self.params.vote.full_vote_on
        candidates = gather(request, None if full else ("distance",))
        chosen = vote(candidates, self.rng)
        if chosen < 0:
            return None
        self.plans += 1
        plan = describe(self.plans, candidates, chosen, reason, self.crowd)
        plan = msgspec.structs.replace(plan, planning_ms=(time.perf_counter() - began) * 1e3)
        return Planned(candidates[chosen].route, plan)

    def goal_point(self, grid: GridMap, target: Point) -> Point | None:
        """The target, or the nearest place within reach of it that is off the walls."""
        lethal, body = self.reach.lethal, self.reach.body
        if grid.dist[grid.index(*target)] >= lethal:
            return target
        within = 0.9 * self.reach.target_radius
        c = grid.cell
        ix, iy = int((target[0] - grid.x0) / c), int((target[1] - grid.y0) / c)
        r = math.ceil(within / c)
        j0, j1 = max(iy - r, 0), min(iy + r + 1, grid.ny)
        i0, i1 = max(ix - r, 0), min(ix + r + 1, grid.nx)
        if j0 >= j1 or i0 >= i1:
            return None
        jj, ii = np.mgrid[j0:j1, i0:i1]
        flat = (jj * grid.nx + ii).ravel()
        cx, cy = grid.centre(flat)
        gap = np.hypot(cx - target[0], cy - target[1])
        for radius in (lethal, body):
            ok = (gap <= within) & (grid.dist[flat] >= radius)
            if ok.any():
                k = int(np.argmin(np.where(ok, gap, np.inf)))
                return (float(cx[k]), float(cy[k]))
        return None

    def _model_maps(self, grid: GridMap, index: ModelIndex | None) -> ModelMaps:
        """The model's maps over the grid, made again only for a new revision or extent."""
        key = (index.revision if index else -1, *grid.extent)
        if self._maps is None or self._maps.key != key:
            self._maps = model_maps(index, grid, self.params.model, self._maps)
            self.searcher.new_fields()
        return self._maps


def describe(
    ident: int,
    candidates: list[Candidate],
    chosen: int,
    reason: str,
    crowd: CrowdModel | None = None,
) -> Plan:
    """The plan record of a vote: the chosen route and how every planner scored it, the
    strongest alternative, every candidate put to (or kept from) the vote, and with a crowd
    model the stretches of both routes it holds crowded now."""
    best = candidates[chosen]
    other = runner_up(candidates, chosen)
    alt = candidates[other] if other >= 0 else None
    crowded = crowd_planners.crowded_stretches
    return Plan(
        id=ident,
        planner=best.planners[0],
        waypoints=waypoints_of(best.route),
        length=best.route.length,
        route_length=best.route.length,
        scores=dict(best.scores),
        costs=dict(best.costs),
        known=dict(best.known),
        alternative=alt.planners[0] if alt else None,
        alternative_scores=dict(alt.scores) if alt else {},
        alternative_costs=dict(alt.costs) if alt else {},
        alternative_known=dict(alt.known) if alt else {},
        alternative_length=alt.route.length if alt else None,
        alternative_waypoints=waypoints_of(alt.route) if alt else [],
        crowded=crowded(crowd, best.route.points),
        alternative_crowded=crowded(crowd, alt.route.points) if alt else [],
        replanned=True,
        reason=reason,
        candidates=[
            PlanCandidate(
                planners=list(c.planners),
                waypoints=waypoints_of(c.route),
                length=c.route.length,
                scores=dict(c.scores),
                costs=dict(c.costs),
                excluded=c.excluded,
            )
            for c in candidates
        ],
    )


def waypoints_of(route: Route) -> list[Waypoint]:
    return [
        Waypoint(float(x), float(y), mark)
        for (x, y), mark in zip(route.waypoints, route.landmarks, strict=True)
    ]

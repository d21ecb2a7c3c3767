"""Tier 2 at every decision: update the grid from the scan, decide whether to plan again,
plan (every planner proposes, every planner scores, the vote picks), follow the plan by
advancing its current waypoint, and describe it as a `Plan` record.

Replanning happens on a new target, when a newly seen wall blocks the rest of the route,
when the remaining route has not shrunk for a while, and after a budget of decisions
(the grid has changed since: a shorter way may have opened, a guessed one closed).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import msgspec
import numpy as np

from common.records import Plan, PlanCandidate, Waypoint
from services.controller.perception import Scan
from services.controller.profile import ControllerProfile
from services.controller.tier2.grid import OccupancyGrid, from_walls, grid_around
from services.controller.tier2.maps import ModelMaps, base_cost, model_maps, open_around
from services.controller.tier2.params import Tier2Params
from services.controller.tier2.planners import (
    Candidate,
    Request,
    gather,
    objective_fields,
    runner_up,
    vote,
)
from services.controller.tier2.route import Route
from services.controller.tier2.search import segment_min, segment_seen
from services.spatial_model.queries import ModelIndex

VISIBLE_EPSILON = 0.05
#: Near the robot and near the goal a route may pass the lethal margin (the robot
#: stands there; the goal was moved off a wall): the blocked test skips this much (m).
END_SKIP = 0.3


@dataclass(frozen=True)
class Guidance:
    """What tier 2 hands the decision: tier 3's goal, the Enforcer's waypoint, the plan."""

    goal: tuple[float, float]
    waypoint: tuple[float, float] | None
    plan: Plan | None
    timings: dict[str, float] = field(default_factory=dict)


class TierTwo:
    """The grid, the current plan and the bookkeeping of when to plan again."""

    def __init__(self, profile: ControllerProfile, rng: np.random.Generator,
                 walls: np.ndarray | None = None) -> None:  # fmt: skip
        if profile.tier2 is None:
            raise ValueError(f"profile {profile.name!r} has no [tier2] section")
        self.profile = profile
        self.params: Tier2Params = profile.tier2
        self.rng = rng
        cost = self.params.cost
        #: A* keeps this far from walls; the robot's disc fits anywhere beyond `body`.
        self.lethal = profile.robot_radius + cost.inflation_margin
        self.body = profile.robot_radius
        self.grid: OccupancyGrid | None = None
        if self.params.grid.source == "walls":
            if walls is None:
                raise ValueError("tier2.grid.source = 'walls' needs the world's walls")
            self.grid = from_walls(self.params.grid, cost.cost_radius, walls)
        self._maps: ModelMaps | None = None
        self.plans = 0
        self.new_target()

    # ------------------------------------------------------------------ state

    def new_target(self) -> None:
        self.route: Route | None = None
        self.current = 0
        self._target: tuple[float, float] | None = None
        self._template: Plan | None = None
        self._since = 0
        self._best = math.inf
        self._best_at = 0
        self._failed = False

    def _point(self, j: int) -> tuple[float, float]:
        assert self.route is not None
        if j < len(self.route.waypoints):
            return (float(self.route.waypoints[j, 0]), float(self.route.waypoints[j, 1]))
        return self.route.goal

    def remaining(self, x: float, y: float) -> float:
        """Metres from (x, y) along the route's remaining points to its goal."""
        if self.route is None:
            return math.inf
        pts = np.vstack([[x, y], self.route.points[1 + self.current :]])
        return float(np.hypot(*np.diff(pts, axis=0).T).sum())

    # ------------------------------------------------------------------ grid tests

    def clear(self, a: tuple[float, float], b: tuple[float, float], radius: float) -> bool:
        """The segment keeps `radius` from every wall seen, past the lethal margin the
        robot may stand in at a."""
        g = self.grid
        assert g is not None
        here = float(g.dist[g.index(*a)])
        skip = max(0.0, self.lethal - here) + g.cell if here < self.lethal else 0.0
        return bool(segment_min(g.dist, g.nx, g.ny, g.x0, g.y0, g.cell, a[0], a[1], b[0], b[1],
                                skip) >= radius)  # fmt: skip

    def seen(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        g = self.grid
        assert g is not None
        return bool(segment_seen(g.observed, g.nx, g.ny, g.x0, g.y0, g.cell, a[0], a[1], b[0],
                                 b[1]))  # fmt: skip

    def _blocked(self, here: tuple[float, float]) -> bool:
        """A wall seen since planning crosses the rest of the route."""
        assert self.route is not None
        points = [here, *(self._point(j) for j in range(self.current, len(self.route.points) - 1))]
        for k, (a, b) in enumerate(itertools.pairwise(points)):
            if k == len(points) - 2:  # the last leg: stop short of the goal
                length = math.dist(a, b)
                if length <= END_SKIP:
                    continue
                f = (length - END_SKIP) / length
                b = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
            clear = self.clear(a, b, self.body) if k == 0 else self._leg_clear(a, b)
            if not clear:
                return True
        return False

    def _leg_clear(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        g = self.grid
        assert g is not None
        return bool(segment_min(g.dist, g.nx, g.ny, g.x0, g.y0, g.cell, a[0], a[1], b[0], b[1],
                                0.0) >= self.body)  # fmt: skip

    # ------------------------------------------------------------------ each decision

    def observe(self, scan: Scan) -> None:
        """Only see: cast a scan into the grid (a resumed run's logged decisions)."""
        if self.grid is None:
            self.grid = grid_around(self.params.grid, self.params.cost.cost_radius, scan.x,
                                    scan.y)  # fmt: skip
        if self.params.grid.source == "scans":
            self.grid.integrate(scan)

    def guide(self, scan: Scan, target: tuple[float, float], model: object = None) -> Guidance:
        """Update the grid, plan if needed, advance along the plan; the decision's guidance."""
        began = time.perf_counter()
        timings: dict[str, float] = {}
        self.observe(scan)
        assert self.grid is not None
        timings["grid_ms"] = (time.perf_counter() - began) * 1e3
        here = (scan.x, scan.y)
        reason = self._reason(here, target)
        planning_ms = 0.0
        if reason:
            started = time.perf_counter()
            self._plan(scan, target, model if isinstance(model, ModelIndex) else None, reason)
            planning_ms = (time.perf_counter() - started) * 1e3
            timings["planning_ms"] = planning_ms
        else:
            self._since += 1
        if self.route is not None:
            self._advance(scan)
            left = self.remaining(*here)
            if left < self._best - self.params.replan.progress_min:
                self._best, self._best_at = left, self._since
        plan = self._record(here, reason, planning_ms)
        if self.route is None:
            goal, waypoint = target, None
        else:
            waypoint = self._point(self.current)
            goal = target if self.current >= len(self.route.waypoints) else waypoint
        timings["tier2_ms"] = (time.perf_counter() - began) * 1e3
        return Guidance(goal, waypoint, plan, timings)

    def _reason(self, here: tuple[float, float], target: tuple[float, float]) -> str:
        r = self.params.replan
        if self._target != target:
            return "new_target"
        if self.route is None:
            return "budget" if self._since >= r.every else ""
        if self._blocked(here):
            return "blocked"
        if self._since - self._best_at >= r.progress_window:
            return "no_progress"
        if self._since >= r.every:
            return "budget"
        return ""

    def _advance(self, scan: Scan) -> None:
        """Pass waypoints within reach, and jump to the farthest of the next few that the
        robot sees and can drive to in a straight line."""
        assert self.route is not None
        f = self.params.follow
        n = len(self.route.waypoints)
        here = (scan.x, scan.y)
        while self.current < n and math.dist(here, self._point(self.current)) < f.reach_radius:
            self.current += 1
        for j in range(min(n, self.current + f.lookahead), self.current, -1):
            p = self._point(j)
            if (math.dist(here, p) <= f.visible_range
                    and scan.can_see_point(p[0], p[1], VISIBLE_EPSILON)
                    and self.clear(here, p, self.lethal)):  # fmt: skip
                self.current = j
                break

    # ------------------------------------------------------------------ planning

    def _goal_point(self, target: tuple[float, float]) -> tuple[float, float] | None:
        """The target, or the nearest place within reach of it that is off the walls."""
        g = self.grid
        assert g is not None
        if g.dist[g.index(*target)] >= self.lethal:
            return target
        within = 0.9 * self.profile.target_radius
        c = g.cell
        ix, iy = int((target[0] - g.x0) / c), int((target[1] - g.y0) / c)
        r = math.ceil(within / c)
        j0, j1, i0, i1 = (
            max(iy - r, 0),
            min(iy + r + 1, g.ny),
            max(ix - r, 0),
            min(ix + r + 1, g.nx),
        )
        if j0 >= j1 or i0 >= i1:
            return None
        jj, ii = np.mgrid[j0:j1, i0:i1]
        flat = (jj * g.nx + ii).ravel()
        cx, cy = g.centre(flat)
        gap = np.hypot(cx - target[0], cy - target[1])
        for radius in (self.lethal, self.body):
            ok = (gap <= within) & (g.dist[flat] >= radius)
            if ok.any():
                k = int(np.argmin(np.where(ok, gap, np.inf)))
                return (float(cx[k]), float(cy[k]))
        return None

    def _plan(self, scan: Scan, target: tuple[float, float], index: ModelIndex | None,
              reason: str) -> None:  # fmt: skip
        began = time.perf_counter()
        self._target = target
        self._since = 0
        self._best, self._best_at = math.inf, 0
        self.route, self.current, self._template = None, 0, None
        g = self.grid
        assert g is not None
        g.ensure(min(scan.x, target[0]), min(scan.y, target[1]), max(scan.x, target[0]),
                 max(scan.y, target[1]))  # fmt: skip
        goal = self._goal_point(target)
        if goal is None or not g.contains(*goal) or not g.contains(scan.x, scan.y):
            self._failed = True
            return
        cost = self.params.cost
        base = base_cost(g, cost, self.lethal)
        dearest = 1.0 + cost.wall_weight + cost.unknown_cost
        near = self.lethal + g.cell
        physical = self.body - 0.5 * g.cell
        open_around(base, g, scan.x, scan.y, near + 0.3, physical, dearest)
        open_around(base, g, goal[0], goal[1], near, physical, dearest)
        maps = self._model_maps(index)
        fields = objective_fields(base, maps, self.params.vote.planners)
        request = Request(g, (scan.x, scan.y), goal, fields, self.lethal, self.params, index)
        candidates = gather(request)
        chosen = vote(candidates, self.rng)
        if chosen < 0:
            self._failed = True
            return
        self._failed = False
        self.plans += 1
        self.route = candidates[chosen].route
        self._template = self._describe(candidates, chosen, reason)
        self._template = msgspec.structs.replace(
            self._template, planning_ms=(time.perf_counter() - began) * 1e3
        )

    def _model_maps(self, index: ModelIndex | None) -> ModelMaps:
        g = self.grid
        assert g is not None
        key = (index.revision if index else -1, g.x0, g.y0, g.nx, g.ny)
        if self._maps is None or self._maps.key != key:
            self._maps = model_maps(index, g, self.params.model)
        return self._maps

    def _describe(self, candidates: list[Candidate], chosen: int, reason: str) -> Plan:
        best = candidates[chosen]
        other = runner_up(candidates, chosen)
        alt = candidates[other] if other >= 0 else None
        return Plan(
            id=self.plans, planner=best.planners[0], waypoints=_waypoints(best.route),
            length=best.route.length, scores=dict(best.scores), costs=dict(best.costs),
            alternative=alt.planners[0] if alt else None,
            alternative_scores=dict(alt.scores) if alt else {},
            alternative_costs=dict(alt.costs) if alt else {},
            alternative_length=alt.route.length if alt else None,
            alternative_waypoints=_waypoints(alt.route) if alt else [],
            replanned=True, reason=reason,
            candidates=[PlanCandidate(planners=list(c.planners), waypoints=_waypoints(c.route),
                                      length=c.route.length, scores=dict(c.scores),
                                      costs=dict(c.costs), excluded=c.excluded)
                        for c in candidates],
        )  # fmt: skip

    def _record(self, here: tuple[float, float], reason: str, planning_ms: float) -> Plan | None:
        if self._template is None:
            return None
        if reason:
            return msgspec.structs.replace(self._template, current=self.current,
                                           length=self.remaining(*here),
                                           planning_ms=planning_ms)  # fmt: skip
        return msgspec.structs.replace(self._template, current=self.current,
                                       length=self.remaining(*here), replanned=False, reason="",
                                       planning_ms=0.0, candidates=[])  # fmt: skip


def _waypoints(route: Route) -> list[Waypoint]:
    return [Waypoint(float(x), float(y), mark)
            for (x, y), mark in zip(route.waypoints, route.landmarks, strict=True)]  # fmt: skip

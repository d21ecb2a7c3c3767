"""Tier 2 at every decision, in one answer: update the grid from the scan; plan again when the
replanning policy says so; follow the plan (the follower advances its current waypoint);
and, when no higher rule has decided, let the Enforcer drive toward the waypoint (backing off
a tight door it came too near to thread). The decision cycle asks once and gets a Guidance:
the goal tier 3 pursues, the plan it follows, and the Enforcer's mandate if it has one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import msgspec
import numpy as np
import numpy.typing as npt

from common.records import Plan
from services.controller.enforcer import Enforcer
from services.controller.perception import Scan
from services.controller.tier1 import Geometry
from services.controller.tier2.closed import ClosedWays
from services.controller.tier2.follower import Follower
from services.controller.tier2.grid import GridMap, from_walls, grid_around
from services.controller.tier2.oscillation import Oscillation
from services.controller.tier2.params import Tier2Params
from services.controller.tier2.planner import Planner, Reach
from services.controller.tier2.replanning import Replanning
from services.spatial_model.queries import ModelIndex

Point = tuple[float, float]


@dataclass(frozen=True)
class Measures:
    """The robot's measures tier 2 needs: its radius, the half-width of the corridor
    AvoidWalls keeps a straight drive in, and how near its target it must get."""

    radius: float
    drive: float
    target_radius: float


@dataclass(frozen=True)
class Guidance:
    """What tier 2 hands the decision: the goal tier 3 pursues (the current waypoint, or the
    target), the plan followed, and the Enforcer's mandate with the point it heads for."""

    goal: Point
    plan: Plan | None
    timings: dict[str, float] = field(default_factory=dict)
    #: The Enforcer's action toward `point` (None: no plan, a higher rule decided, or it
    #: abstained).
    mandate: str | None = None
    #: The point pursued: the current waypoint (after any back-off of the Enforcer's), or
    #: None without a plan.
    point: Point | None = None


class TierTwo:
    """The grid, the follower, the replanning policy, the planner and the Enforcer."""

    def __init__(
        self,
        params: Tier2Params,
        body: Measures,
        geometry: Geometry,
        rng: np.random.Generator,
        walls: npt.NDArray[np.float64] | None = None,
    ) -> None:
        self.params = params
        cost = params.cost
        #: A* keeps this far from walls; a straight line AvoidWalls will drive keeps
        #: `body.drive` (its corridor's half-width); the robot's disc fits beyond its radius.
        self.lethal = body.radius + cost.inflation_margin
        self.body = body
        self.grid: GridMap | None = None
        if params.grid.source == "walls":
            if walls is None:
                raise ValueError("tier2.grid.source = 'walls' needs the world's walls")
            self.grid = from_walls(params.grid, cost.cost_radius, walls)
        self.follower = Follower(params.follow, self.lethal)
        self.replanning = Replanning(params.replan, body.drive, self.lethal)
        self.closed = ClosedWays(params.closed)
        self.oscillation = Oscillation(params.oscillation)
        self.planner = Planner(params, Reach(self.lethal, body.radius, body.target_radius), rng)
        self.enforcer = Enforcer(geometry, params.follow)
        self._template: Plan | None = None

    def new_target(self) -> None:
        """A task begins: no route, no plan, the Enforcer's memory gone."""
        self.follower.follow(None)
        self.replanning.new_target()
        self.closed.new_target()
        self.oscillation.new_target()
        self.enforcer.reset()
        self._template = None

    def safe_kmax(self, scan: Scan, kmax: int, moves: tuple[float, ...], margin: float) -> int:
        """`kmax` lowered until the move keeps the body `margin` off every wall point the
        grid has seen (a wall the laser cannot see now, end on or out of its view)."""
        if self.grid is None or kmax == 0:
            return kmax
        room = self.grid.free_run(
            scan.x, scan.y, scan.theta, moves[kmax], self.body.radius + margin
        )
        while kmax > 0 and moves[kmax] > room:
            kmax -= 1
        return kmax

    def observe(self, scan: Scan) -> None:
        """Only see: cast a scan into the grid (a resumed run's logged decisions)."""
        if self.grid is None:
            self.grid = grid_around(self.params.grid, self.params.cost.cost_radius, scan.x, scan.y)
        if self.params.grid.source == "scans":
            self.grid.integrate(scan)

    def guide(
        self,
        scan: Scan,
        target: Point,
        model: ModelIndex | None,
        kmax: int,
        history: list[str],
        mandated: bool = False,
        grid_scan: Scan | None = None,
    ) -> Guidance:
        """This decision's guidance. `kmax` and `history` are the cycle's (the Enforcer keeps
        to AvoidWalls' reach and NotOpposite); `mandated`: a higher rule (Victory) decides,
        so the Enforcer does not act; `grid_scan`: what the grid sees instead of `scan` (the
        scan without the beams that ended on people)."""
        began = time.perf_counter()
        timings: dict[str, float] = {}
        self.observe(grid_scan if grid_scan is not None else scan)
        grid = self.grid
        assert grid is not None
        timings["grid_ms"] = (time.perf_counter() - began) * 1e3
        here = (scan.x, scan.y)
        follower, replanning = self.follower, self.replanning
        if replanning.exploring():
            return self._alone(target, timings, began)
        reason = self._reason(here, target)
        planning_ms = 0.0
        stuck = reason == "no_progress" and follower.route is not None
        if stuck and replanning.no_progress(here, follower):
            self._template = None
            return self._alone(target, timings, began)
        if reason:
            started = time.perf_counter()
            self._plan(here, target, model, reason)
            planning_ms = (time.perf_counter() - started) * 1e3
            timings["planning_ms"] = planning_ms
            if replanning.closed_at is not None and follower.route is not None:
                self.closed.judge(replanning.closed_at, follower.route.points)
        else:
            replanning.followed()
        if follower.route is not None:
            follower.advance(scan, grid)
            replanning.progress(follower.remaining(*here))
        plan = self._record(here, reason, planning_ms)
        waypoint = follower.waypoint()
        goal = target if waypoint is None or follower.past_the_last else waypoint
        mandate, point = None, waypoint
        if waypoint is not None and not mandated:
            before = follower.current
            mandate = self._enforce(scan, waypoint, kmax, history)
            if mandate is not None:
                point = follower.waypoint() or waypoint
                if plan is not None and follower.current != before:  # it backed off
                    length = follower.remaining(*here)
                    plan = msgspec.structs.replace(plan, current=follower.current, length=length)
        timings["tier2_ms"] = (time.perf_counter() - began) * 1e3
        return Guidance(goal, plan, timings, mandate, point)

    def _reason(self, here: Point, target: Point) -> str:
        """The replanning reason, but while the plans alternated and tier 2 holds the one it
        committed to, only a seen wall across it (or a new target) replans."""
        assert self.grid is not None
        held = self.oscillation
        held.tick()
        reason = self.replanning.reason(here, target, self.follower, self.grid)
        if held.holding and reason in ("budget", "no_progress"):
            return ""
        if reason:
            held.release()
        return reason

    def _alone(self, target: Point, timings: dict[str, float], began: float) -> Guidance:
        """Tier 3 goes on its own toward the target: no plan at this decision."""
        timings["tier2_ms"] = (time.perf_counter() - began) * 1e3
        return Guidance(target, None, timings)

    def _plan(self, here: Point, target: Point, model: ModelIndex | None, reason: str) -> None:
        assert self.grid is not None
        self.replanning.planned(target)
        self.follower.follow(None)
        self._template = None
        strikes = self.replanning.strikes
        planned = self.planner.plan(self.grid, here, target, model, reason, strikes, self.closed)
        if planned is not None:
            self.follower.follow(planned.route)
            self._template = planned.plan
            if self.oscillation.planned(planned.route.points):
                self._template = msgspec.structs.replace(planned.plan, committed=True)

    def _record(self, here: Point, reason: str, planning_ms: float) -> Plan | None:
        """This decision's Plan: the plan made now, or the one followed, where it stands."""
        if self._template is None:
            return None
        current, length = self.follower.current, self.follower.remaining(*here)
        if reason:
            return msgspec.structs.replace(
                self._template, current=current, length=length, planning_ms=planning_ms
            )
        return msgspec.structs.replace(
            self._template,
            current=current,
            length=length,
            replanned=False,
            reason="",
            planning_ms=0.0,
            candidates=[],
        )

    def _enforce(self, scan: Scan, waypoint: Point, kmax: int, history: list[str]) -> str | None:
        """The Enforcer toward the current waypoint (None: it abstains); too near a tight
        door to thread it, the follower backs off to its line-up point and it tries again."""
        grid, follower, enforcer = self.grid, self.follower, self.enforcer
        assert grid is not None
        margin = self.body.drive + self.params.follow.drive_margin

        def clear(a: Point, b: Point) -> bool:
            return grid.clear_from(a, b, margin, self.lethal)

        action = enforcer.decide(
            scan, waypoint, kmax, history, clear=clear, seen=grid.seen, door=follower.door()
        )
        if action is None and enforcer.back_off:
            enforcer.back_off = False
            follower.back_off()
            point, door = follower.waypoint(), follower.door()
            if point is not None:
                action = enforcer.decide(
                    scan, point, kmax, history, clear=clear, seen=grid.seen, door=door
                )
        return action

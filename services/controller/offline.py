"""The controller against an in-process simulator (no Zenoh): for benchmarks and offline
measurement, on the same drive loop, decision cycle, mission and learner as the services."""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from common.records import ActResult, DecisionRecord, Pose, SensorState, TaskEvent
from common.validation import RecordError
from services.controller.cycle import DecisionCycle
from services.controller.drive import Hooks, drive
from services.controller.mission import Mission
from services.controller.profile import load_controller_profile, tuned
from services.controller.tier2.params import with_overrides
from services.sim.people.social_runs import LegSpan
from services.sim.people.spec import PeopleSpec
from services.sim.people.track_log import TrackSample, TrackSampler
from services.sim.shortest import ShortestPaths
from services.sim.simulator import SimConfig, Simulator
from services.sim.world import World
from services.spatial_model.keeper import ModelKeeper


@dataclass
class Outcome:
    reached: int
    total: int
    decisions: list[int]
    collisions: int
    wall_s: float
    #: Per finished target: "reached" or "abandoned", where the leg began, and the poses
    #: the robot decided at (for path lengths against the shortest).
    outcomes: list[str] = field(default_factory=list)
    starts: list[tuple[float, float]] = field(default_factory=list)
    paths: list[list[tuple[float, float]]] = field(default_factory=list)
    #: Tier 2: the planning time of every replanning decision, the decision time of every
    #: decision that did not plan, why plans were made, and the tiers that decided.
    planning_ms: list[float] = field(default_factory=list)
    planning_by_reason: dict[str, list[float]] = field(default_factory=dict)
    cycle_ms: list[float] = field(default_factory=list)
    replans: Counter[str] = field(default_factory=Counter)
    tiers: Counter[str] = field(default_factory=Counter)


def navigate(
    world: World,
    targets: list[tuple[float, float]],
    profile_name: str,
    seed: int,
    limit: int | None = None,
    progress: bool = False,
    spatial: bool = True,
    keeper: ModelKeeper | None = None,
    per_leg: bool = False,
    run: str = "",
    true_walls: bool = False,
    tier2: list[str] | None = None,
) -> Outcome:
    """One run; with `spatial`, a ModelKeeper learns after every reached target (pass one
    in to carry a learned model from an earlier pass). With `per_leg`, a robot that gave
    up on a target is put next to it before the next one, so that one trap does not cost
    every later target too (docs/semaforr.md §9). With `true_walls`, a tier 2 plans over the
    world's true walls instead of its own scans (an upper bound, for comparison).
    `tier2`: overrides of the profile's [tier2] parameters ("grid.cell=0.15", ...)."""
    profile = load_controller_profile(profile_name)
    if tier2:
        if profile.tier2 is None:
            raise ValueError(f"tier2: profile {profile_name!r} has no tier 2")
        profile = tuned(profile, tier2=with_overrides(profile.tier2, tier2))
    if true_walls:
        if profile.tier2 is None:
            raise ValueError(f"true_walls: profile {profile_name!r} has no tier 2")
        import msgspec

        grid = msgspec.structs.replace(profile.tier2.grid, source="walls")
        profile = tuned(profile, tier2=msgspec.structs.replace(profile.tier2, grid=grid))
    if limit is not None:
        profile = tuned(profile, decision_limit=limit)
    if not spatial:
        profile = tuned(profile, spatial=())
    keeper = keeper if keeper is not None else ModelKeeper()
    sim = Simulator(world, SimConfig(actions=profile.actions.name, seed=seed))
    cycle = DecisionCycle(profile, seed=seed, walls=world.walls if true_walls else None)
    mission = Mission(targets, cycle, run=run, model=lambda: (keeper.index, keeper.model.revision))
    began = time.perf_counter()
    out = Outcome(0, len(targets), [], 0, 0.0)
    leg: list[tuple[float, float]] = []
    start = (sim.state.pose.x, sim.state.pose.y)

    def events(happened: list[TaskEvent], state: SensorState) -> SensorState:
        nonlocal leg, start
        for event in happened:
            if spatial:
                keeper.observe_event(event)
            if event.kind not in ("reached", "abandoned"):
                continue
            out.outcomes.append(event.kind)
            out.starts.append(start)
            out.paths.append([*leg, (state.pose.x, state.pose.y)])
            leg = []
            if per_leg and event.kind == "abandoned" and event.target is not None:
                state = _place_near(sim, event.target)
            start = (state.pose.x, state.pose.y)
            out.decisions.append(event.decisions)
            if progress:
                print(
                    f"  [{len(out.decisions)}/{len(targets)}] {event.kind} after "
                    f"{event.decisions} decisions",
                    file=sys.stderr,
                    flush=True,
                )
        return state

    def decided(record: DecisionRecord) -> None:
        if spatial:
            keeper.observe_record(record)
        _note(out, record)
        if record.pose is not None:
            leg.append((record.pose[0], record.pose[1]))

    def acted(result: ActResult) -> None:
        out.collisions += result.collided

    drive(sim, mission, sim.state, Hooks(events=events, decided=decided, acted=acted))
    out.reached = mission.outcomes.count("reached")
    out.wall_s = time.perf_counter() - began
    return out


def _note(out: Outcome, record: DecisionRecord) -> None:
    tier = str(record.tier)
    out.tiers[tier] += 1
    plan = record.plan
    if plan is not None and plan.replanned:
        out.planning_ms.append(plan.planning_ms)
        out.planning_by_reason.setdefault(plan.reason, []).append(plan.planning_ms)
        out.replans[plan.reason] += 1
    elif "decide_ms" in record.timings:
        out.cycle_ms.append(record.timings["decide_ms"])


def path_ratios(
    world: World, out: Outcome, targets: list[tuple[float, float]], reach: float = 1.0
) -> list[float]:
    """Path length over the shortest drive from the leg's start to within `reach` (the target
    radius) of its target, for every reached target more than 0.5 m away: the experiment's
    measure (services/sim/shortest.py)."""
    if not out.outcomes:
        return []
    shortest = ShortestPaths.of_world(world)
    ratios = []
    for kind, start, path, end in zip(out.outcomes, out.starts, out.paths, targets, strict=False):
        if kind != "reached":
            continue
        best = shortest.length(start, end, reach)
        if not (best > 0.5) or not math.isfinite(best):
            continue
        points = np.array([start, *path])
        ratios.append(float(np.hypot(*np.diff(points, axis=0).T).sum()) / best)
    return ratios


def _place_near(sim: Simulator, target: tuple[float, float]) -> SensorState:
    """The robot at the target, or the nearest free pose around it."""
    for radius in (0.0, 0.3, 0.5, 0.7, 0.9):
        for k in range(12 if radius else 1):
            angle = k * math.tau / 12
            pose = Pose(
                target[0] + radius * math.cos(angle), target[1] + radius * math.sin(angle), 0.0
            )
            try:
                return sim.reset(pose)
            except RecordError:
                continue
    return sim.state


@dataclass
class SocialRun:
    """A run among people, in-process: the outcome, the track samples the metrics are
    measured from (services/sim/people/social_runs.py), the legs in simulated time and the
    path of each leg, and the decisions by tier."""

    reached: int
    total: int
    samples: list[TrackSample]
    legs: list[LegSpan]
    paths: list[list[tuple[float, float]]]
    tiers: Counter[str]
    wall_s: float
    decisions: int


def navigate_among_people(
    world: World,
    people: PeopleSpec | None,
    targets: list[tuple[float, float]],
    profile_name: str,
    seed: int,
    limit: int | None = None,
    observe: Callable[[DecisionRecord], None] | None = None,
) -> SocialRun:
    """One run over `targets` on a floor with `people` (same seed: the same crowd and the
    same run), sampling as the sim service's track log does; no leg is restarted (a target
    given up is left from where the robot stands). `observe`: every decision's record."""
    profile = load_controller_profile(profile_name)
    if limit is not None:
        profile = tuned(profile, decision_limit=limit)
    keeper = ModelKeeper()
    sim = Simulator(world, SimConfig(actions=profile.actions.name, seed=seed), people)
    cycle = DecisionCycle(profile, seed=seed)
    mission = Mission(
        targets, cycle, run="social", model=lambda: (keeper.index, keeper.model.revision)
    )
    sampler = TrackSampler()
    samples = [sampler.sample(sim.time, sim.state.pose, sim.truth(), reset=True)]
    legs: list[LegSpan] = []
    paths: list[list[tuple[float, float]]] = []
    began_at = {"time": 0.0}
    leg: list[tuple[float, float]] = [(sim.state.pose.x, sim.state.pose.y)]
    tiers: Counter[str] = Counter()
    count = 0

    def events(happened: list[TaskEvent], state: SensorState) -> SensorState:
        nonlocal leg
        for event in happened:
            keeper.observe_event(event)
            if event.kind == "started":
                began_at["time"] = event.time
                leg = [(state.pose.x, state.pose.y)]
            elif event.kind in ("reached", "abandoned") and event.target is not None:
                legs.append(
                    LegSpan(event.task, event.target, began_at["time"], event.time, event.kind)
                )
                paths.append([*leg, (state.pose.x, state.pose.y)])
        return state

    def decided(record: DecisionRecord) -> None:
        nonlocal count
        keeper.observe_record(record)
        tiers[str(record.tier)] += 1
        count += 1
        if record.pose is not None:
            leg.append((record.pose[0], record.pose[1]))
        if observe is not None:
            observe(record)

    def acted(result: ActResult) -> None:
        samples.append(
            sampler.sample(
                result.time, result.state.pose, sim.truth(), result.contacts, result.collided
            )
        )

    began = time.perf_counter()
    drive(sim, mission, sim.state, Hooks(events=events, decided=decided, acted=acted))
    return SocialRun(
        reached=mission.outcomes.count("reached"),
        total=len(targets),
        samples=samples,
        legs=legs,
        paths=paths,
        tiers=tiers,
        wall_s=time.perf_counter() - began,
        decisions=count,
    )

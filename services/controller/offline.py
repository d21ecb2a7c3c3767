"""The controller against an in-process simulator (no Zenoh): for benchmarks and offline
measurement, on the same decision cycle, mission and learner as the services."""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

from common.actions import parse_action
from common.records import Pose, SensorState
from common.validation import RecordError
from services.controller.cycle import DecisionCycle
from services.controller.mission import Mission
from services.controller.profile import load_controller_profile, tuned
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


def navigate(world: World, targets: list[tuple[float, float]], profile_name: str, seed: int,
             limit: int | None = None, progress: bool = False, spatial: bool = True,
             keeper: ModelKeeper | None = None, per_leg: bool = False,
             run: str = "") -> Outcome:  # fmt: skip
    """One run; with `spatial`, a ModelKeeper learns after every reached target (pass one
    in to carry a learned model from an earlier pass). With `per_leg`, a robot that gave
    up on a target is put next to it before the next one, so that one trap does not cost
    every later target too (docs/semaforr.md §9)."""
    profile = load_controller_profile(profile_name)
    if limit is not None:
        profile = tuned(profile, decision_limit=limit)
    if not spatial:
        profile = tuned(profile, spatial=())
    keeper = keeper if keeper is not None else ModelKeeper()
    sim = Simulator(world, SimConfig(profile="paper" if profile.actions.profile == "paper"
                                     else profile.actions.profile, seed=seed))  # fmt: skip
    mission = Mission(targets, DecisionCycle(profile, seed=seed), run=run,
                      model=lambda: (keeper.index, keeper.model.revision))  # fmt: skip
    state = sim.state
    collisions = 0
    began = time.perf_counter()
    per_task: list[int] = []
    while True:
        step = mission.step(state)
        for event in step.events:
            if spatial:
                keeper.observe_event(event)
            if per_leg and event.kind == "abandoned" and event.target is not None:
                state = _place_near(sim, event.target)
            if event.kind in ("reached", "abandoned"):
                per_task.append(event.decisions)
                if progress:
                    done = len(per_task)
                    print(f"  [{done}/{len(targets)}] {event.kind} after {event.decisions} "
                          f"decisions", file=sys.stderr, flush=True)  # fmt: skip
        if step.done:
            break
        assert step.action is not None and step.record is not None
        if spatial:
            keeper.observe_record(step.record)
        result = sim.act(parse_action(step.action))
        collisions += result.collided
        state = result.state
    reached = mission.outcomes.count("reached")
    return Outcome(reached, len(targets), per_task, collisions, time.perf_counter() - began)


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

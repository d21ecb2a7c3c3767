"""The one drive loop: a mission decided over a Robot, an action at a time, until the
mission is done or the drive is stopped. The controller service and the in-process runs
(services/controller/offline.py) differ only in the hooks they give it."""

from __future__ import annotations

import threading
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, field
from functools import partial

from common.actions import parse_action
from common.records import ActResult, DecisionRecord, SensorState, TaskEvent
from common.robot import Robot
from services.controller.mission import Mission


def _no_events(events: list[TaskEvent], state: SensorState) -> SensorState:
    return state


@dataclass
class Hooks:
    """What a caller does at each point of the loop (each defaults to nothing)."""

    #: Task events as they happen; may return another state (a run that puts the robot
    #: beside a target it gave up on).
    events: Callable[[list[TaskEvent], SensorState], SensorState] = _no_events
    #: A target was reached: wait for what it teaches before the next decision.
    reached: Callable[[], None] = lambda: None
    #: Every decision's record, before its action is carried out (kept: logged); what it
    #: returns (the service: the record as logged, encoded) is handed to `told`.
    decided: Callable[[DecisionRecord], bytes | None] = lambda record: None
    #: What `decided` returned, once the decision's action is under way (told: published),
    #: so that telling others does not delay the action it records.
    told: Callable[[bytes | None], None] = lambda kept: None
    #: Every action's outcome.
    acted: Callable[[ActResult], None] = lambda result: None
    #: Whether to stop before the next decision.
    stopped: Callable[[], bool] = lambda: False
    #: Held while the mission changes (others may read it meanwhile, e.g. what-if queries).
    lock: threading.Lock | None = field(default=None)


def drive(robot: Robot, mission: Mission, state: SensorState, hooks: Hooks) -> SensorState:
    """Decide and act until the mission is done (or `hooks.stopped()`); the last state."""
    guard = hooks.lock or nullcontext()
    while not hooks.stopped():
        with guard:
            events = mission.advance(state).events
        if events:
            state = hooks.events(events, state)
        if mission.target is None:
            break
        if any(e.kind == "reached" for e in events):
            hooks.reached()
        with guard:
            step = mission.decide(state)
        assert step.record is not None and step.action is not None
        kept = hooks.decided(step.record)
        result = robot.act(parse_action(step.action), meanwhile=partial(hooks.told, kept))
        with guard:
            mission.acted(result.collided)
        hooks.acted(result)
        state = result.state
    return state

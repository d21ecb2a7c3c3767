"""The controller's tasks: targets in order, reached within 1 m, abandoned past the
decision limit, and a DecisionRecord for every decision (docs/semaforr.md §2.4, §6.1)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import msgspec
import numpy as np

from common.records import DecisionRecord, SensorState, TaskEvent
from services.controller.cycle import Decision, DecisionCycle
from services.controller.decision_log import DecisionLog
from services.controller.perception import Scan
from services.spatial_model.queries import ModelIndex

#: The newest learned model and its revision (None, None before any learning).
ModelSource = Callable[[], tuple[ModelIndex | None, int | None]]


@dataclass
class Step:
    """What one sensed state leads to: events, and the next action with its record."""

    events: list[TaskEvent] = field(default_factory=list)
    action: str | None = None
    record: DecisionRecord | None = None

    @property
    def done(self) -> bool:
        return self.action is None


class Mission:
    """Walks the target list; pure apart from the cycle's seeded generator."""

    def __init__(
        self,
        targets: Sequence[tuple[float, float]],
        cycle: DecisionCycle,
        *,
        run: str = "",
        model: ModelSource | None = None,
        first_decision: int = 1,
    ) -> None:
        self.targets = [(float(x), float(y)) for x, y in targets]
        self.cycle = cycle
        self.run = run
        self.model = model or (lambda: (None, None))
        self.task = 0
        self.task_decisions = 0
        #: Moves of the current target that a wall stopped.
        self.task_contacts = 0
        self.next_decision = first_decision
        self.started = False
        self.outcomes: list[str] = []

    @property
    def target(self) -> tuple[float, float] | None:
        return self.targets[self.task] if self.task < len(self.targets) else None

    def _event(self, kind: str, state: SensorState) -> TaskEvent:
        final = kind == "reached"
        return TaskEvent(
            kind=kind,  # type: ignore[arg-type]
            task=self.task,
            target=self.target,
            decisions=self.task_decisions,
            decision=self.next_decision - 1,
            time=state.time,
            run=self.run,
            pose=(state.pose.x, state.pose.y, state.pose.theta),
            scan=state.ranges if final else None,
            laser=state.laser if final else None,
            contacts=self.task_contacts if kind in ("reached", "abandoned") else 0,
        )

    def _next_task(self, step: Step, state: SensorState, outcome: str) -> None:
        step.events.append(self._event(outcome, state))
        self.outcomes.append(outcome)
        self.task += 1
        self.task_decisions = 0
        self.task_contacts = 0
        self.cycle.new_target()
        if self.target is not None:
            step.events.append(self._event("started", state))

    def step(self, state: SensorState) -> Step:
        """Given the state after the last action, decide the next one (or finish)."""
        step = self.advance(state)
        if self.target is None:
            return step
        decided = self.decide(state)
        decided.events = step.events
        return decided

    def advance(self, state: SensorState) -> Step:
        """The task bookkeeping alone: targets reached or given up, the next begun, or the
        mission done. A caller that must wait between targets (for the spatial model a
        reached target teaches) calls this, waits, then `decide`."""
        step = Step()
        if not self.started and self.target is not None:
            self.started = True
            step.events.append(self._event("started", state))
        limit = self.cycle.profile.decision_limit
        radius = self.cycle.profile.target_radius
        while self.target is not None:
            tx, ty = self.target
            if math.hypot(state.pose.x - tx, state.pose.y - ty) < radius:
                self._next_task(step, state, "reached")
            elif self.task_decisions >= limit:
                self._next_task(step, state, "abandoned")
            else:
                break
        if self.target is None:
            step.events.append(self._event("mission_done", state))
        return step

    def acted(self, collided: bool) -> None:
        """The action just decided was carried out; `collided`: a wall stopped it."""
        self.task_contacts += collided

    def decide(self, state: SensorState) -> Step:
        """The next decision toward the current target (after `advance`)."""
        assert self.target is not None, "decide() after the mission is done"
        step = Step()
        scan = Scan.from_state(state)
        model, revision = self.model()
        decision = self.cycle.decide(scan, self.target, model, state.people)
        self.task_decisions += 1
        step.action = decision.action
        step.record = decision_record(
            decision,
            state,
            self.target,
            ident=self.next_decision,
            run=self.run,
            revision=revision,
            task=self.task,
        )
        self.next_decision += 1
        return step

    def resume(self, log: DecisionLog) -> None:
        """Carry on a run from its log: the target it was on and that target's memory."""
        finished = [e for e in log.tasks if e.kind in ("reached", "abandoned")]
        self.task = len(finished)
        self.outcomes = [e.kind for e in finished]
        self.started = bool(log.tasks)
        self.next_decision = log.last_decision + 1
        for ident in sorted(log.index):
            payload = log.read_payload(ident)
            assert payload is not None
            record = msgspec.msgpack.decode(payload, type=DecisionRecord)
            if record.pose is None:
                continue
            scan = _scan_of(record)
            if record.task == self.task:
                self.task_decisions += 1
                self.cycle.replay(record.pose, record.chosen, scan, record.people)
            elif scan is not None:
                # tier 2's grid and the crowd model keep what every earlier target showed
                self.cycle.see(scan, record.people)


def _scan_of(record: DecisionRecord) -> Scan | None:
    if record.pose is None or not record.scan or record.laser is None:
        return None
    x, y, theta = record.pose
    laser = record.laser
    return Scan(
        x,
        y,
        theta,
        np.asarray(record.scan, dtype=np.float64),
        laser.angle_min,
        laser.angle_increment,
        laser.range_max,
    )


def decision_record(
    decision: Decision,
    state: SensorState,
    target: tuple[float, float],
    *,
    ident: int,
    run: str,
    revision: int | None,
    task: int | None = None,
) -> DecisionRecord:
    """The one way a DecisionRecord is made, for a real decision or a hypothetical one."""
    return DecisionRecord(
        decision=ident,
        tier=decision.tier,
        chosen=decision.action,
        candidates=list(decision.candidates) or [decision.action],
        vetoes=decision.vetoes,
        comments=decision.comments,
        target=target,
        pose=(state.pose.x, state.pose.y, state.pose.theta),
        task=task,
        mode=decision.mode,
        max_forward=decision.kmax,
        run=run,
        time=state.time,
        scan=state.ranges,
        laser=state.laser,
        model_revision=revision,
        timings=decision.timings,
        plan=decision.plan,
        people=decision.people,
        yielded_to=list(decision.yielded_to),
        crowd_revision=decision.crowd_revision,
        # tier 3 pursues a waypoint, not the target itself
        plan_active=decision.plan is not None
        and decision.plan.current < len(decision.plan.waypoints),
    )

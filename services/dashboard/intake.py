"""Samples heard on the robot's keys, decoded and handed to the live view; a sample that does
not decode is counted and passed over (a forged or broken one never stops the view). A record
is shown only if it is of the controller's current run (`common.log_follow.CurrentRun`); one
of a run not known yet waits (bounded) until the controller has been asked."""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import msgspec

from common.log_follow import CurrentRun
from common.people import CrowdModel, PeopleTruth
from common.records import Explanation, SensorState, TaskEvent
from services.dashboard.live import LiveView
from services.dashboard.views import DecisionView, ModelView

log = logging.getLogger("whynav.dashboard")

#: The kinds of sample, as the service subscribes to them.
KINDS = ("state", "decision", "explanation", "task", "model", "people", "crowd")
#: Records of a run not known yet kept until the controller says which run is its own.
PENDING_KEPT = 512

#: A record that names its run.
OfARun = DecisionView | Explanation | TaskEvent


def _never_asked() -> None:
    return None


@dataclass
class Intake:
    live: LiveView
    #: Which run is the controller's: told by the service, which asks on the view's behalf
    #: (the view's loop never waits on a question).
    current: CurrentRun = field(default_factory=lambda: CurrentRun(_never_asked))
    #: Called with a run id heard in a record of a run not known to be the controller's (the
    #: service then asks the controller which run is its own).
    foreign: Callable[[str], None] = lambda run: None
    #: Called after a task event (the progress changed: the service asks for the run).
    tasks_changed: Callable[[], None] = lambda: None
    bad: int = 0
    ignored: int = 0
    _pending: deque[OfARun] = field(default_factory=lambda: deque(maxlen=PENDING_KEPT))
    _decoders: dict[str, msgspec.msgpack.Decoder[object]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        types: dict[str, type] = {
            "state": SensorState,
            "decision": DecisionView,
            "explanation": Explanation,
            "task": TaskEvent,
            "model": ModelView,
            "people": PeopleTruth,
            "crowd": CrowdModel,
        }
        self._decoders = {kind: msgspec.msgpack.Decoder(t) for kind, t in types.items()}

    def handle(self, kind: str, payload: bytes) -> None:
        decoder = self._decoders.get(kind)
        if decoder is None:
            return
        try:
            value = decoder.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            self.bad += 1
            if self.bad in (1, 10, 100) or self.bad % 1000 == 0:
                log.warning(
                    "passed over a %s sample that does not decode (%d so far): %s",
                    kind,
                    self.bad,
                    str(e)[:120],
                )
            return
        self._apply(kind, value)

    def _apply(self, kind: str, value: object) -> None:
        live = self.live
        if isinstance(value, SensorState):
            live.on_state(value)
        elif isinstance(value, ModelView):
            live.on_model(value)
        elif isinstance(value, PeopleTruth):
            live.on_people(value)
        elif isinstance(value, CrowdModel):
            live.on_crowd(value)
        elif isinstance(value, OfARun):
            current = self.current.known(value.run) if value.run else True
            if current is None:
                self._pending.append(value)
                self.foreign(value.run)
            elif current:
                self._show(value)
            else:
                self.ignored += 1

    def _show(self, value: OfARun) -> None:
        if isinstance(value, DecisionView):
            self.live.on_decision(value)
        elif isinstance(value, Explanation):
            self.live.on_explanation(value)
        else:
            self.live.on_task(value)
            self.tasks_changed()

    def replay(self) -> None:
        """The controller has just said which run is its own: what waited is shown, or passed
        over (and its run refused for a while) if it is of another run."""
        waiting, self._pending = list(self._pending), deque(maxlen=PENDING_KEPT)
        for value in waiting:
            if value.run == self.current.run:
                self._show(value)
            else:
                self.current.refuse(value.run)
                self.ignored += 1

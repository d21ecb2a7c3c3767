"""Learning and serving the model, without Zenoh: decisions and task events in (from the
controller's publications, or fetched from its log when some were missed), the model out
(persisted after every learning step, and served to whoever waits for a revision)."""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable
from pathlib import Path

import msgspec

from common.people import CrowdModel
from common.records import DecisionRecord, SpatialModel, TaskEvent
from common.requests import MSGPACK, Reply, Request, encode_like
from common.validation import RecordError
from services.spatial_model import store
from services.spatial_model.crowd_feed import CrowdFeed
from services.spatial_model.keeper import ModelKeeper
from services.spatial_model.ledger import StateLedger
from services.spatial_model.recorder import first_of

log = logging.getLogger("whynav.spatial_model")
#: The longest a model query may wait for its revision (s).
MAX_WAIT = 30.0
#: A revision further ahead of the model than this will not come soon: refused at once.
MAX_AHEAD = 10_000

#: (run, first, last) -> how many of the decisions first..last of `run` that were not kept
#: were fetched from the controller's log and kept.
Fill = Callable[[str, int, int], int]
#: (from index) -> the controller's task events of its current run from that index on.
FetchTasks = Callable[[int], list[TaskEvent]]


class SpatialModelCore:
    """One worker thread feeds it; any number of query threads read the model."""

    def __init__(self, keeper: ModelKeeper, folder: Path, crowd: CrowdFeed | None = None) -> None:
        self.keeper = keeper
        self.folder = folder
        self.changed = threading.Condition()
        #: The crowd model, learned from every kept record's people in decision order.
        self.crowd = crowd if crowd is not None else CrowdFeed()
        #: The states of the targets under way, as the log follower keeps them.
        self.ledger = StateLedger(keeper.recorder, self.crowd.add)
        self._records = msgspec.msgpack.Decoder(DecisionRecord)
        self._events = msgspec.msgpack.Decoder(TaskEvent)
        #: How many of the controller's task events of `_run` have been looked at.
        self._tasks_seen = 0
        self._run: str | None = None
        #: The model last encoded and its MessagePack (one kept): saved, published and
        #: served, a model of several MB is encoded once, not three times.
        self._encoded: tuple[SpatialModel, bytes] = (keeper.model, b"")
        self._encoding = threading.Lock()

    def encoded(self, model: SpatialModel) -> bytes:
        """`model`'s MessagePack, made once however often it is saved, published and served."""
        with self._encoding:
            kept, payload = self._encoded
            if kept is not model or not payload:
                payload = msgspec.msgpack.encode(model)
                self._encoded = (model, payload)
            return payload

    # ----------------------------------------------------------------- learning

    def heard_decision(self, payload: bytes) -> DecisionRecord | None:
        """A decision as published, decoded (None if it is not one)."""
        try:
            return self._records.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            log.warning("ignored a bad decision message: %s", str(e)[:200])
            return None

    def heard_event(self, payload: bytes) -> TaskEvent | None:
        """A task event as published, decoded (None if it is not one)."""
        try:
            return self._events.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            log.warning("ignored a bad task message: %s", str(e)[:200])
            return None

    def learn_event(self, event: TaskEvent, fill: Fill | None) -> bool:
        """Learn from a reached target, first fetching the decisions of it that were missed
        (or heard with other content than the log's)."""
        if event.kind == "reached" and fill is not None:
            fill(event.run, first_of(event), event.decision)
            if self.keeper.recorder.missing(event):
                log.warning(
                    "could not fetch every missed decision of target %d from the controller",
                    event.task + 1,
                )
        with self.changed:
            learned = self.keeper.observe_event(event)
            if learned:
                model = self.keeper.model
                store.save(self.folder, model, self.keeper.traces, self.encoded(model))
                self.changed.notify_all()
        if event.kind in ("reached", "abandoned"):
            self.ledger.done(event)
            self.crowd.save(self.folder)
        return learned

    def catch_up(self, run: str, tasks: FetchTasks, fill: Fill) -> list[SpatialModel]:
        """Learn every target of `run` (the controller's current run) the controller reached
        that the model has not learned (the learner was down, or a task event was lost); the
        models each step made."""
        self.ledger.begin(run)
        if run != self._run:
            self._run, self._tasks_seen = run, 0
        events = tasks(self._tasks_seen)
        self._tasks_seen += len(events)
        learned: list[SpatialModel] = []
        for event in events:
            key = f"{event.run}:{event.task}"
            missed = event.kind == "reached" and key not in self.keeper.model.learned
            if missed and self.learn_event(event, fill):
                log.info(
                    "learned target %d of run %s from the controller's log", event.task + 1, run
                )
                learned.append(self.keeper.model)
            elif event.kind in ("reached", "abandoned"):
                self.ledger.done(event)
        return learned

    def model(self, request: Request) -> Reply:
        """The current model; with `min_revision=N`, wait (at most `timeout` s, capped at
        MAX_WAIT) for it."""
        p = request.parameters
        wanted = _whole(p.get("min_revision", "0"), "min_revision")
        timeout = _seconds(p.get("timeout", "5"))
        with self.changed:
            now = self.keeper.model.revision
            if wanted > now + MAX_AHEAD:
                raise RecordError(
                    "revision_out_of_reach",
                    f"min_revision: {wanted} is far beyond the model's revision "
                    f"{now}; it would not come",
                    "min_revision",
                )
            ok = self.changed.wait_for(lambda: self.keeper.model.revision >= wanted, timeout)
            model = self.keeper.model
        if not ok:
            raise RecordError(
                "revision_not_reached",
                f"min_revision: {wanted} not reached in {timeout:g} s; the model "
                f"is at revision {model.revision}",
                "min_revision",
            )
        if p.get("format") == "json":
            return encode_like(Request(request.key, {"format": "json"}, None, ""), model)
        return Reply(self.encoded(model), MSGPACK)

    def crowd_model(self, request: Request) -> Reply:
        """The crowd model; with `min_revision=N`, wait (at most `timeout` s, capped at
        MAX_WAIT) for it. Error `no_crowd_model` while nothing has been learned (a robot that
        does not look at people, or none perceived yet)."""
        p = request.parameters
        wanted = _whole(p.get("min_revision", "0"), "min_revision")
        timeout = _seconds(p.get("timeout", "5"))
        feed = self.crowd
        with feed.changed:
            ok = feed.changed.wait_for(
                lambda: feed.keeper.model is not None and feed.revision >= wanted, timeout
            )
            model: CrowdModel | None = feed.keeper.model
        if model is None:
            raise RecordError(
                "no_crowd_model",
                "crowd model: none learned yet (the controller's profile does not look at "
                "people, or the robot has perceived nobody so far)",
                "min_revision" if "min_revision" in p else None,
            )
        if not ok:
            raise RecordError(
                "revision_not_reached",
                f"min_revision: {wanted} not reached in {timeout:g} s; the crowd model is at "
                f"revision {model.revision}",
                "min_revision",
            )
        if p.get("format") == "json":
            return encode_like(Request(request.key, {"format": "json"}, None, ""), model)
        return Reply(msgspec.msgpack.encode(model), MSGPACK)


def _whole(text: str, field: str) -> int:
    if not text.strip().isdigit() or len(text.strip()) > 12:
        raise RecordError(
            "bad_parameter",
            f"{field}: {text[:40]!r} is not a revision (a whole number, 0 or more)",
            field,
        )
    return int(text)


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value < 0:
        raise RecordError(
            "bad_parameter",
            f"timeout: {text[:40]!r} is not a number of seconds (0 to {MAX_WAIT:g})",
            "timeout",
        )
    return min(value, MAX_WAIT)

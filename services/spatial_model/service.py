"""The spatial-model learner as a Zenoh service: it listens to the controller's decisions
and task events, learns after each reached target, persists the model to the run folder,
publishes it on `spatial_model/update` and serves `spatial_model/model?min_revision=N`."""

from __future__ import annotations

import argparse
import logging
import queue
import threading
from pathlib import Path

import msgspec

from common.keys import Keys
from common.records import DecisionRecord, TaskEvent
from common.service import (
    MSGPACK,
    Reply,
    Request,
    close_session,
    encode_like,
    open_session,
    record_publisher,
    serve_queries,
    stop_event_on_signals,
)
from common.validation import RecordError
from common.zenoh_conf import add_zenoh_arguments, session_config
from services.controller.client import ControllerClient
from services.spatial_model import store
from services.spatial_model.keeper import ModelKeeper
from services.spatial_model.params import load_params

log = logging.getLogger("whynav.spatial_model")
MAX_WAIT = 30.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser)
    parser.add_argument("--run-dir", default="runs/spatial_model", help="where the model is kept")
    parser.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE",
        help="override a learning parameter (e.g. door_a=1.2, conveyor_cell=1.0)",
    )  # fmt: skip


class SpatialModelCore:
    """Learning and serving, without Zenoh; a worker thread feeds it messages."""

    def __init__(self, keeper: ModelKeeper, folder: Path) -> None:
        self.keeper = keeper
        self.folder = folder
        self.changed = threading.Condition()
        self._records = msgspec.msgpack.Decoder(DecisionRecord)
        self._events = msgspec.msgpack.Decoder(TaskEvent)

    def on_decision(self, payload: bytes) -> None:
        try:
            record = self._records.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            log.warning("ignored a bad decision message: %s", e)
            return
        self.keeper.observe_record(record)

    def on_event(self, payload: bytes, fetch: object = None) -> bool:
        """A task event; True if the model changed. `fetch(first, last)` returns missed
        decisions of the task from the controller's log."""
        try:
            event = self._events.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            log.warning("ignored a bad task message: %s", e)
            return False
        if event.kind == "reached" and callable(fetch):
            missing = self.keeper.recorder.missing(event)
            if missing:
                for record in fetch(missing[0], missing[-1]):
                    self.keeper.observe_record(record)
                if self.keeper.recorder.missing(event):
                    log.warning("could not fetch every missed decision of target %d from the "
                                "controller", event.task + 1)  # fmt: skip
        with self.changed:
            learned = self.keeper.observe_event(event)
            if learned:
                store.save(self.folder, self.keeper.model, self.keeper.traces)
                self.changed.notify_all()
        return learned

    def model(self, request: Request) -> Reply:
        """The current model; with `min_revision=N`, wait (at most `timeout` s) for it."""
        p = request.parameters
        try:
            wanted = int(p.get("min_revision", "0"))
            timeout = min(float(p.get("timeout", "5")), MAX_WAIT)
        except ValueError:
            raise RecordError("bad_parameter", "min_revision/timeout: not a number",
                              "min_revision") from None  # fmt: skip
        with self.changed:
            ok = self.changed.wait_for(lambda: self.keeper.model.revision >= wanted, timeout)
            model = self.keeper.model
        if not ok:
            raise RecordError("revision_not_reached",
                              f"min_revision: {wanted} not reached in {timeout} s; the model is "
                              f"at revision {model.revision}", "min_revision")  # fmt: skip
        if p.get("format") == "json":
            return encode_like(Request(request.key, {"format": "json"}, None, ""), model)
        return Reply(msgspec.msgpack.encode(model), MSGPACK)


def main(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO,
                        format="%(asctime)s spatial_model %(levelname)s %(message)s")  # fmt: skip
    try:
        params = load_params().with_overrides(args.param)
    except ValueError as e:
        log.error("%s", e)
        return 2
    folder = Path(args.run_dir)
    model, traces = store.load(folder)
    keeper = ModelKeeper(params=params, model=model, traces=traces)
    core = SpatialModelCore(keeper, folder)
    if model.revision:
        log.info("carrying on from revision %d (%d targets learned)", model.revision,
                 len(model.learned))  # fmt: skip
    keys = Keys(args.robot)
    stop = stop_event_on_signals()
    inbox: queue.Queue[tuple[str, bytes] | None] = queue.Queue()
    session = open_session(session_config(args))
    workers: list[threading.Thread] = []
    try:
        publisher = record_publisher(session, keys.spatial_update)
        fetch = ControllerClient(session, keys).fetch
        subscribers = [
            session.declare_subscriber(
                keys.controller_decision, lambda s: inbox.put(("decision", s.payload.to_bytes()))),
            session.declare_subscriber(
                keys.controller_task, lambda s: inbox.put(("task", s.payload.to_bytes()))),
        ]  # fmt: skip

        def work() -> None:
            while (item := inbox.get()) is not None:
                kind, payload = item
                if kind == "decision":
                    core.on_decision(payload)
                elif core.on_event(payload, fetch):
                    publisher.put(msgspec.msgpack.encode(core.keeper.model))

        learner = threading.Thread(target=work, name="spatial_model-learner", daemon=True)
        learner.start()
        workers.append(serve_queries(session.declare_queryable(keys.spatial_model), core.model,
                                     "spatial_model:model"))  # fmt: skip
        token = session.liveliness().declare_token(keys.alive("spatial_model"))
        log.info("serving %s (run folder %s)", keys.prefix, folder)
        stop.wait()
        token.undeclare()
        for subscriber in subscribers:
            subscriber.undeclare()
        inbox.put(None)
        learner.join(timeout=30)
    finally:
        close_session(session, workers)
    return 0

"""The spatial-model learner as a Zenoh service: it listens to the controller's decisions
and task events, learns after each reached target, persists the model to the run folder,
publishes it on `spatial_model/update` and serves `spatial_model/model?min_revision=N`."""

from __future__ import annotations

import argparse
import logging
import threading
from collections.abc import Callable
from pathlib import Path

import msgspec

from common.clients.controller import ControllerClient
from common.exit_codes import NO_ROUTER, OK, USAGE
from common.records import DecisionRecord, TaskEvent
from common.requests import MSGPACK, Reply, Request, encode_like
from common.shell import Inbox, NoRouter, Shell, Stopped, configure_logging, no_router_message
from common.validation import RecordError
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.spatial_model import store
from services.spatial_model.keeper import ModelKeeper
from services.spatial_model.params import load_params

log = logging.getLogger("whynav.spatial_model")
MAX_WAIT = 30.0
#: Messages waiting for the learner at most (a flood is dropped, and missed decisions of a
#: reached target are fetched from the controller again).
INBOX_CAPACITY = 20_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser, service=True)
    parser.add_argument("--run-dir", default="runs/spatial_model", help="where the model is kept")
    parser.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE",
        help="override a learning parameter (e.g. door_a=1.2, conveyor_cell=1.0)",
    )  # fmt: skip


#: (first, last) -> the stored decisions first..last (those the controller still has).
Fetch = Callable[[int, int], list[DecisionRecord]]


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

    def on_event(self, payload: bytes, fetch: Fetch | None = None) -> bool:
        """A task event; True if the model changed. `fetch(first, last)` returns missed
        decisions of the task from the controller's log."""
        try:
            event = self._events.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            log.warning("ignored a bad task message: %s", e)
            return False
        if event.kind == "reached" and fetch is not None:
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
    configure_logging("spatial_model")
    try:
        params = load_params().with_overrides(args.param)
    except ValueError as e:
        log.error("%s", e)
        return USAGE
    folder = Path(args.run_dir)
    model, traces = store.load(folder)
    core = SpatialModelCore(ModelKeeper(params=params, model=model, traces=traces), folder)
    if model.revision:
        log.info("carrying on from revision %d (%d targets learned)", model.revision,
                 len(model.learned))  # fmt: skip
    try:
        with Shell("spatial_model", ZenohOptions.from_args(args)) as shell:
            serve(shell, core)
    except NoRouter as e:
        log.error("%s", no_router_message(str(e)))
        return NO_ROUTER
    except Stopped:
        pass
    log.info("stopped")
    return OK


def serve(shell: Shell, core: SpatialModelCore) -> None:
    """Learn from the controller's messages and serve the model until stopped."""
    keys = shell.keys
    inbox: Inbox[tuple[str, bytes]] = Inbox("spatial_model", INBOX_CAPACITY)
    publisher = shell.publisher(keys.spatial_update)
    fetch = ControllerClient(shell).fetch
    shell.subscribe(keys.controller_decision, inbox, "decision")
    shell.subscribe(keys.controller_task, inbox, "task")

    def learn() -> None:
        while (item := inbox.take(shell.stop)) is not None:
            kind, payload = item
            if kind == "decision":
                core.on_decision(payload)
            elif core.on_event(payload, fetch):
                publisher.put(msgspec.msgpack.encode(core.keeper.model))

    shell.worker(learn, "spatial_model-learner")
    shell.serve(keys.spatial_model, core.model, workers=4)
    shell.announce()
    log.info("serving %s (run folder %s)", keys.prefix, core.folder)
    shell.run()

"""The spatial-model learner as a Zenoh service: it listens to the controller's decisions
and task events, learns after each reached target, persists the model to the run folder,
publishes it on `spatial_model/update` and serves `spatial_model/model?min_revision=N`."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import msgspec

from common.clients.controller import ControllerClient
from common.exit_codes import USAGE
from common.people import CrowdModel
from common.records import SpatialModel
from common.shell import Inbox, Shell, configure_logging, run_service
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.spatial_model import store
from services.spatial_model.core import SpatialModelCore
from services.spatial_model.crowd import LEARNERS
from services.spatial_model.crowd_feed import CrowdFeed
from services.spatial_model.keeper import ModelKeeper
from services.spatial_model.params import load_params
from services.spatial_model.worker import LearnerWorker

log = logging.getLogger("whynav.spatial_model")
#: Messages waiting for the learner at most (a flood is dropped, and missed decisions of a
#: reached target are fetched from the controller again).
INBOX_CAPACITY = 5_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser, service=True)
    parser.add_argument("--run-dir", default="runs/spatial_model", help="where the model is kept")
    parser.add_argument(
        "--crowd-learner",
        default="cusum",
        choices=LEARNERS,
        help="the crowd model's learner; the controller's profile names its own, which this "
        "should match (default: %(default)s)",
    )
    parser.add_argument(
        "--crowd-seed",
        type=int,
        default=0,
        metavar="N",
        help="the crowd learner's seed (thompson draws; the controller's --seed)",
    )
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a learning parameter (e.g. door_a=1.2, conveyor_cell=1.0)",
    )


def main(args: argparse.Namespace) -> int:
    configure_logging("spatial_model")
    try:
        params = load_params().with_overrides(args.param)
    except ValueError as e:
        log.error("%s", e)
        return USAGE
    folder = Path(args.run_dir)
    model, traces = store.load(folder)
    crowd = CrowdFeed.load(folder, args.crowd_learner, args.crowd_seed)
    core = SpatialModelCore(ModelKeeper(params=params, model=model, traces=traces), folder, crowd)
    if model.revision:
        log.info(
            "carrying on from revision %d (%d targets learned)", model.revision, len(model.learned)
        )
    return run_service(
        "spatial_model", ZenohOptions.from_args(args), lambda shell: serve(shell, core)
    )


def serve(shell: Shell, core: SpatialModelCore) -> None:
    """Learn from the controller's messages and its log (services/spatial_model/worker.py)
    and serve the model until stopped."""
    keys = shell.keys
    inbox: Inbox[tuple[str, bytes]] = Inbox("spatial_model", INBOX_CAPACITY)
    publisher = shell.publisher(keys.spatial_update)
    shell.subscribe(keys.controller_decision, inbox, "decision")
    shell.subscribe(keys.controller_task, inbox, "task")

    def publish(model: SpatialModel) -> None:
        publisher.put(core.encoded(model))

    crowd_out = shell.publisher(keys.crowd_update, lossless=False)

    def publish_crowd(model: CrowdModel) -> None:
        crowd_out.put(msgspec.msgpack.encode(model))

    worker = LearnerWorker(shell, core, ControllerClient(shell), publish, publish_crowd)
    shell.worker(lambda: worker.learn(inbox), "spatial_model-learner")
    shell.serve(keys.spatial_model, core.model, workers=4)
    shell.serve(keys.crowd_model, core.crowd_model, workers=2)
    shell.announce()
    log.info("serving %s (run folder %s)", keys.prefix, core.folder)
    try:
        shell.run()
    finally:
        core.crowd.save(core.folder)

"""The controller as a Zenoh service: it drives the simulator over `sim/act` (the one drive
loop, services/controller/drive.py), logs every decision before publishing it on
`controller/decision`, publishes TaskEvents on `controller/task`, and answers
`controller/decisions`, `controller/tasks`, `controller/run`, `controller/occupancy` and
`controller/evaluate`. A `plan` controller keeps its occupancy grid in the run folder too,
written at every target's end."""

from __future__ import annotations

import argparse
import logging
import os
import threading
import time
from pathlib import Path

import msgspec

from common.clients.sim import SimClient
from common.exit_codes import OK, USAGE
from common.occupancy import save_occupancy
from common.records import DecisionRecord, SensorState, TaskEvent
from common.shell import Shell, configure_logging, run_service
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.controller.cycle import DecisionCycle
from services.controller.decision_log import DecisionLog
from services.controller.drive import Hooks, drive
from services.controller.mission import Mission
from services.controller.model_feed import ModelFeed
from services.controller.profile import (
    PROFILES,
    ControllerProfile,
    load_controller_profile,
    tuned,
)
from services.controller.queries import ControllerQueries
from services.controller.targets import TargetsError, mission_targets

log = logging.getLogger("whynav.controller")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser, service=True)
    parser.add_argument(
        "--targets", default="default",
        help="a target set of the simulator's world (default: default) or a file of 'x y' lines",
    )  # fmt: skip
    parser.add_argument("--first", type=int, metavar="N", help="only the first N targets")
    parser.add_argument(
        "--profile",
        default="paper",
        choices=PROFILES,
        help="the controller profile: actions, parameters, Advisors",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed for tie-breaking")
    parser.add_argument("--decision-limit", type=int, metavar="N", help="per target")
    parser.add_argument("--run-dir", default="runs/controller", help="where the decision log goes")
    parser.add_argument(
        "--run", dest="run_id", default="", help="run id for every record (default: time, pid)"
    )
    parser.add_argument(
        "--sim-timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="seconds to wait for the simulator to answer an action",
    )
    parser.add_argument(
        "--model-wait", type=float, default=5.0, metavar="S",
        help="after a reached target, wait up to S s for the model it teaches (0: never)",
    )  # fmt: skip
    parser.add_argument(
        "--linger", action="store_true",
        help="keep serving decisions and evaluations after the mission is done",
    )  # fmt: skip


def main(args: argparse.Namespace) -> int:
    configure_logging("controller")
    profile = load_controller_profile(args.profile)
    if args.decision_limit is not None:
        profile = tuned(profile, decision_limit=args.decision_limit)
    return run_service("controller", ZenohOptions.from_args(args),
                       lambda shell: serve(shell, args, profile))  # fmt: skip


def serve(shell: Shell, args: argparse.Namespace, profile: ControllerProfile) -> int:
    """Drive the mission (carrying on a logged one) and answer queries until stopped."""
    keys = shell.keys
    sim = SimClient(shell, args.sim_timeout)
    sim.wait()
    try:
        targets = mission_targets(args.targets, args.first, sim.world)
    except TargetsError as e:
        log.error("%s", e)
        return USAGE
    decisions = DecisionLog(Path(args.run_dir) / "decisions.mcap")
    feed = ModelFeed(shell, args.model_wait)
    run = args.run_id or _logged_run(decisions) or time.strftime(f"%Y%m%d-%H%M%S-{os.getpid()}")
    mission = Mission(targets, DecisionCycle(profile, seed=args.seed), run=run,
                      model=feed.current)  # fmt: skip
    resumed = bool(decisions.index or decisions.tasks)
    if resumed:
        mission.resume(decisions)
        log.info("resuming after decision %d, target %d", decisions.last_decision, mission.task)
    lock = threading.Lock()
    queries = ControllerQueries(mission, decisions, lock, sim, feed.current, profile.name)
    decision_pub = shell.publisher(keys.controller_decision)
    task_pub = shell.publisher(keys.controller_task)
    shell.serve(keys.controller_evaluate, queries.evaluate)
    shell.serve(keys.controller_decisions, queries.decisions)
    shell.serve(keys.controller_tasks, queries.tasks)
    shell.serve(keys.controller_run, queries.run)
    shell.serve(keys.controller_occupancy, queries.occupancy)
    shell.announce()
    state = sim.sense() if resumed else sim.reset(None)
    log.info("%d targets, profile %s, log %s", len(targets), profile.name, decisions.path)

    def keep_grid() -> None:
        grid = queries.grid()
        if grid is not None:
            save_occupancy(args.run_dir, grid)

    def events(happened: list[TaskEvent], now: SensorState) -> SensorState:
        for event in happened:
            task_pub.put(decisions.append_task(event))
            _log_event(event, mission, len(targets))
        if any(e.kind != "started" for e in happened):
            keep_grid()
        return now

    def decided(record: DecisionRecord) -> None:
        decision_pub.put(decisions.append_decision(record))

    hooks = Hooks(events=events, reached=feed.await_next, decided=decided,
                  stopped=shell.stop.is_set, lock=lock)  # fmt: skip

    def mission_loop() -> None:
        try:
            drive(sim, mission, state, hooks)
        finally:
            if not args.linger:
                shell.request_stop()

    shell.worker(mission_loop, "controller-drive")
    shell.run()
    keep_grid()
    feed.close()
    decisions.close()
    return OK


def _logged_run(decisions: DecisionLog) -> str:
    """The run id of a log being carried on, so a resumed run keeps its id."""
    payload = decisions.read_payload(decisions.last_decision)
    return msgspec.msgpack.decode(payload, type=DecisionRecord).run if payload else ""


def _log_event(event: TaskEvent, mission: Mission, total: int) -> None:
    if event.kind == "mission_done":
        log.info("mission done: %d of %d targets reached", mission.outcomes.count("reached"), total)
    else:
        log.info("target %d %s after %d decisions", event.task + 1, event.kind, event.decisions)

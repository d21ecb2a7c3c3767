"""The controller as a Zenoh service: it drives the simulator over `sim/act` (the one drive
loop, services/controller/drive.py), logs every decision before publishing it on
`controller/decision`, publishes TaskEvents on `controller/task`, and answers
`controller/decisions`, `controller/tasks`, `controller/run`, `controller/occupancy` and
`controller/evaluate`. A `plan` controller keeps its occupancy grid in the run folder too,
written at every target's end."""

from __future__ import annotations

import argparse
import logging
import math
import os
import threading
import time
from pathlib import Path

import msgspec

from common.clients.sim import SimClient
from common.exit_codes import FAILED, OK
from common.occupancy import save_occupancy
from common.priority import add_priority_argument, apply_priority
from common.records import DecisionRecord, Pose, SensorState, TaskEvent
from common.shell import Shell, configure_logging, run_service
from common.validation import RecordError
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
    add_priority_argument(parser)
    parser.add_argument(
        "--targets",
        default="default",
        help="a target set of the simulator's world (default: default) or a file of 'x y' lines",
    )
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
        "--model-wait",
        type=float,
        default=5.0,
        metavar="S",
        help="after a reached target, wait up to S s for the model it teaches (0: never)",
    )
    parser.add_argument(
        "--linger",
        action="store_true",
        help="keep serving decisions and evaluations after the mission is done",
    )


def main(args: argparse.Namespace) -> int:
    configure_logging("controller")
    log.info("%s", apply_priority(args.priority))  # before Zenoh starts its threads
    profile = load_controller_profile(args.profile)
    if args.decision_limit is not None:
        profile = tuned(profile, decision_limit=args.decision_limit)
    return run_service(
        "controller", ZenohOptions.from_args(args), lambda shell: serve(shell, args, profile)
    )


def serve(shell: Shell, args: argparse.Namespace, profile: ControllerProfile) -> int:
    """Drive the mission (carrying on a logged one) and answer queries until stopped."""
    keys = shell.keys
    sim = SimClient(shell, args.sim_timeout)
    sim.wait()
    try:
        targets = mission_targets(args.targets, args.first, sim.world)
    except TargetsError as e:
        log.error("%s", e)
        return e.code
    decisions = DecisionLog(Path(args.run_dir) / "decisions.mcap")
    if decisions.torn is not None:
        log.warning("%s", decisions.torn)
    feed = ModelFeed(shell, args.model_wait)
    mission, resumed = _mission(decisions, targets, profile, args, feed)
    lock = threading.Lock()
    queries = ControllerQueries(mission, decisions, lock, sim, feed.current, profile.name)
    for key, handler in (
        (keys.controller_evaluate, queries.evaluate),
        (keys.controller_decisions, queries.decisions),
        (keys.controller_tasks, queries.tasks),
        (keys.controller_run, queries.run),
        (keys.controller_occupancy, queries.occupancy),
    ):
        shell.serve(key, handler)
    out = Publishing(shell, decisions, queries, Path(args.run_dir), len(targets))
    shell.announce()
    if resumed:
        try:
            state = resume_state(sim, decisions, max(profile.actions.forward))
        except RecordError as e:
            log.error(
                "cannot carry the run on: the simulator would not put the robot where "
                "the log has it (%s); start a new run instead",
                e.message,
            )
            return FAILED
    else:
        state = sim.reset(None)
    log.info("%d targets, profile %s, log %s", len(targets), profile.name, decisions.path)
    hooks = Hooks(
        events=out.events,
        reached=feed.await_next,
        decided=out.decided,
        told=out.told,
        stopped=shell.stop.is_set,
        lock=lock,
    )

    def mission_loop() -> None:
        try:
            drive(sim, mission, state, hooks)
        finally:
            if not args.linger:
                shell.request_stop()

    shell.worker(mission_loop, "controller-drive")
    shell.run()
    out.keep_grid()
    feed.close()
    decisions.close()
    return OK


def _mission(
    decisions: DecisionLog,
    targets: list[tuple[float, float]],
    profile: ControllerProfile,
    args: argparse.Namespace,
    feed: ModelFeed,
) -> tuple[Mission, bool]:
    """A new mission, or the logged one carried on (then True)."""
    run = args.run_id or _logged_run(decisions) or time.strftime(f"%Y%m%d-%H%M%S-{os.getpid()}")
    mission = Mission(targets, DecisionCycle(profile, seed=args.seed), run=run, model=feed.current)
    resumed = bool(decisions.index or decisions.tasks)
    if resumed:
        mission.resume(decisions)
        log.info("resuming after decision %d, target %d", decisions.last_decision, mission.task)
    return mission, resumed


class Publishing:
    """What the drive loop's hooks do here: log each record before publishing it, and keep
    the occupancy grid in the run folder at every target's end."""

    def __init__(
        self,
        shell: Shell,
        log_: DecisionLog,
        queries: ControllerQueries,
        run_dir: Path,
        targets: int,
    ) -> None:
        self.log = log_
        self.queries = queries
        self.run_dir = run_dir
        self.targets = targets
        self._decisions = shell.publisher(shell.keys.controller_decision)
        self._tasks = shell.publisher(shell.keys.controller_task)

    def events(self, happened: list[TaskEvent], now: SensorState) -> SensorState:
        for event in happened:
            self._tasks.put(self.log.append_task(event))
            _log_event(event, self.queries.mission, self.targets)
        if any(e.kind != "started" for e in happened):
            self.keep_grid()
        return now

    def decided(self, record: DecisionRecord) -> bytes:
        """The record logged; its MessagePack as logged, for `told`."""
        return self.log.append_decision(record)

    def told(self, payload: bytes | None) -> None:
        """The record just logged, published while its action is under way."""
        if payload:
            self._decisions.put(payload)

    def keep_grid(self) -> None:
        grid = self.queries.grid()
        if grid is not None:
            save_occupancy(self.run_dir, grid)


def last_logged_pose(decisions: DecisionLog) -> tuple[float, float, float] | None:
    """Where the log last has the robot: at its last task event, when that came after the
    last decision's action (a target reached, the mission done), else at its last decision."""
    event = next((e for e in reversed(decisions.tasks) if e.pose is not None), None)
    payload = decisions.read_payload(decisions.last_decision)
    record = msgspec.msgpack.decode(payload, type=DecisionRecord) if payload else None
    if event is not None and (record is None or event.decision >= record.decision):
        return event.pose
    return record.pose if record is not None else None


def resume_state(sim: SimClient, decisions: DecisionLog, step: float) -> SensorState:
    """The state a carried-on run goes on from. A simulator that kept running while the
    controller was away has the robot at most one action from the log's last pose, and is
    believed; a fresh one (a whole deployment carried on) starts at the world's start, so the
    robot is put back where the log has it rather than jumping across the floor."""
    state = sim.sense()
    pose = last_logged_pose(decisions)
    if pose is None:
        return state
    away = math.hypot(state.pose.x - pose[0], state.pose.y - pose[1])
    if state.seq != 0 and away <= step + 0.5:
        return state
    log.info(
        "putting the robot back where the log last has it, (%.2f, %.2f) facing %.2f rad "
        "(the simulator had it %.1f m away)",
        *pose,
        away,
    )
    return sim.reset(Pose(*pose))


def _logged_run(decisions: DecisionLog) -> str:
    """The run id of a log being carried on, so a resumed run keeps its id."""
    payload = decisions.read_payload(decisions.last_decision)
    return msgspec.msgpack.decode(payload, type=DecisionRecord).run if payload else ""


def _log_event(event: TaskEvent, mission: Mission, total: int) -> None:
    if event.kind == "mission_done":
        log.info("mission done: %d of %d targets reached", mission.outcomes.count("reached"), total)
    else:
        log.info("target %d %s after %d decisions", event.task + 1, event.kind, event.decisions)

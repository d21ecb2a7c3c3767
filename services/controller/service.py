"""The controller as a Zenoh service: it drives the simulator over `sim/act`, logs every
decision before publishing it on `controller/decision`, publishes TaskEvents on
`controller/task`, and serves `controller/decisions` and `controller/evaluate`."""

from __future__ import annotations

import argparse
import copy
import logging
import math
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import msgspec
import zenoh

from common.actions import Action, parse_action
from common.keys import Keys
from common.records import ActResult, DecisionRecord, Pose, ResetRequest, SensorState
from common.service import (
    JSON,
    MSGPACK,
    Reply,
    Request,
    close_session,
    decode_payload,
    open_session,
    record_publisher,
    serve_queries,
    stop_event_on_signals,
    wait_for_liveliness,
)
from common.validation import RecordError
from common.zenoh_conf import add_zenoh_arguments, session_config
from services.controller.cycle import DecisionCycle
from services.controller.decision_log import DecisionLog
from services.controller.mission import Mission
from services.controller.model_feed import ModelFeed
from services.controller.perception import Scan
from services.controller.profile import PROFILES, load_controller_profile, tuned
from services.controller.targets import TargetsError, parse_targets_file
from services.sim.laser import LaserSpec

log = logging.getLogger("whynav.controller")
#: The most decisions one `controller/decisions` query may ask for.
MAX_RANGE = 5000


class SimGone(Exception):
    """The simulator did not answer."""


class EvaluateRequest(msgspec.Struct, kw_only=True, omit_defaults=True):
    """A hypothetical decision state: pose, optional target, optional scan."""

    pose: Pose
    target: tuple[float, float] | None = None
    ranges: list[float] | None = None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser)
    parser.add_argument(
        "--targets", default="default",
        help="a target set of the simulator's world (default: default) or a file of 'x y' lines",
    )  # fmt: skip
    parser.add_argument("--first", type=int, metavar="N", help="only the first N targets")
    parser.add_argument("--profile", default="paper", choices=PROFILES)
    parser.add_argument("--seed", type=int, default=0, help="seed for tie-breaking")
    parser.add_argument("--decision-limit", type=int, metavar="N", help="per target")
    parser.add_argument("--run-dir", default="runs/controller", help="where the decision log goes")
    parser.add_argument(
        "--run", dest="run_id", default="", help="run id for every record (default: time, pid)"
    )
    parser.add_argument("--sim-timeout", type=float, default=10.0, metavar="S")
    parser.add_argument(
        "--model-wait", type=float, default=5.0, metavar="S",
        help="after a reached target, wait up to S s for the model it teaches (0: never)",
    )  # fmt: skip
    parser.add_argument(
        "--linger", action="store_true",
        help="keep serving decisions and evaluations after the mission is done",
    )  # fmt: skip


@dataclass
class Sim:
    """The controller's side of the simulator's keys."""

    session: zenoh.Session
    keys: Keys
    timeout: float

    def _get(self, key: str, payload: bytes | None = None) -> bytes:
        replies = list(self.session.get(key, payload=payload, timeout=self.timeout))
        for reply in replies:
            if reply.ok is not None:
                return reply.ok.payload.to_bytes()
            if reply.err is not None:
                raise RecordError("sim_error", reply.err.payload.to_string())
        raise SimGone(key)

    def act(self, action: Action) -> ActResult:
        data = self._get(self.keys.sim_act, msgspec.msgpack.encode(action))
        return msgspec.msgpack.decode(data, type=ActResult)

    def state(self) -> SensorState:
        return msgspec.msgpack.decode(self._get(self.keys.sim_state), type=SensorState)

    def reset(self, pose: Pose | None) -> SensorState:
        data = self._get(self.keys.sim_reset, msgspec.msgpack.encode(ResetRequest(pose=pose)))
        return msgspec.msgpack.decode(data, type=SensorState)

    def scan(self, pose: Pose) -> SensorState:
        return msgspec.msgpack.decode(
            self._get(self.keys.sim_scan, msgspec.msgpack.encode(pose)), type=SensorState
        )

    def world(self) -> dict[str, object]:
        data = msgspec.json.decode(self._get(self.keys.sim_world))
        assert isinstance(data, dict)
        return data

    def wait(self) -> None:
        log.info("waiting for the simulator (%s) ...", self.keys.alive("sim"))
        while not wait_for_liveliness(self.session, self.keys.alive("sim"), 5.0):
            log.info("still waiting for the simulator (%s)", self.keys.alive("sim"))


class ControllerCore:
    """Mission, log and queries, without Zenoh: the shell feeds it states."""

    def __init__(self, mission: Mission, decisions: DecisionLog) -> None:
        self.mission = mission
        self.log = decisions
        self.lock = threading.Lock()
        self._encoder = msgspec.json.Encoder()

    def decisions(self, request: Request) -> Reply:
        """`?id=N` or `?id=latest`: that record; `?from=N;to=M` (inclusive): an array of
        the records in the range (one reply, so that no Zenoh consolidation can drop any)."""
        p = request.parameters
        as_json = p.get("format") == "json"
        if "id" in p:
            payload = self._payload(self._id(p["id"], "id"))
            if not as_json:
                return Reply(payload, MSGPACK)
            record = msgspec.msgpack.decode(payload, type=DecisionRecord)
            return Reply(self._encoder.encode(record), JSON)
        if "from" not in p and "to" not in p:
            raise RecordError("missing_id", "id: give ?id=N, ?id=latest or ?from=N;to=M", "id")
        first = self._id(p.get("from", "1"), "from")
        last = self._id(p.get("to", "latest"), "to")
        if last < first:
            raise RecordError("bad_range", f"to: {last} comes before from: {first}", "to")
        if last - first + 1 > MAX_RANGE:
            message = f"from/to: at most {MAX_RANGE} decisions a query"
            raise RecordError("range_too_large", message, "from")
        payloads = [self._payload(i) for i in range(first, last + 1) if i in self.log.index]
        if as_json:
            records = [msgspec.msgpack.decode(x, type=DecisionRecord) for x in payloads]
            return Reply(self._encoder.encode(records), JSON)
        return Reply(_msgpack_array(payloads), MSGPACK)

    def _payload(self, ident: int) -> bytes:
        payload = self.log.read_payload(ident)
        if payload is None:
            raise RecordError("unknown_decision", f"id: no decision {ident}", "id")
        return payload

    def _id(self, text: str, field: str) -> int:
        if text == "latest":
            if not self.log.index:
                raise RecordError("no_decisions", f"{field}: no decision has been made yet", field)
            return self.log.last_decision
        try:
            return int(text)
        except ValueError:
            raise RecordError("bad_id", f"{field}: {text!r} is not a decision id", field) from None

    def evaluate(self, request: Request, sim: Sim | None) -> Reply:
        """The decision the controller would make in a hypothetical state; changes nothing."""
        ask = self._evaluate_request(request)
        with self.lock:
            cycle = copy.deepcopy(self.mission.cycle)
            target = ask.target or self.mission.target or (ask.pose.x, ask.pose.y)
        if ask.ranges is not None:
            if len(ask.ranges) < 10 or not all(math.isfinite(r) and r >= 0 for r in ask.ranges):
                raise RecordError("bad_scan", "ranges: need finite, non-negative ranges", "ranges")
            spec = LaserSpec()
            state = SensorState(
                pose=ask.pose, ranges=ask.ranges, angle_min=spec.angle_min,
                angle_increment=spec.angle_increment, range_max=spec.range_max, time=0.0, seq=0,
            )  # fmt: skip
        elif sim is not None:
            try:
                state = sim.scan(ask.pose)
            except SimGone:
                raise RecordError("sim_unavailable", "the simulator is not answering") from None
        else:
            raise RecordError("missing_scan", "ranges: give a scan (no simulator)", "ranges")
        decision = cycle.decide(Scan.from_state(state), target)
        record = DecisionRecord(
            decision=0, tier=decision.tier, chosen=decision.action,
            candidates=list(decision.candidates) or [decision.action], vetoes=decision.vetoes,
            comments=decision.comments, target=target,
            pose=(ask.pose.x, ask.pose.y, ask.pose.theta), mode=decision.mode,
            max_forward=decision.kmax, run="hypothetical", scan=state.ranges,
            timings=decision.timings,
        )  # fmt: skip
        if request.parameters.get("format") == "json" or "json" in request.encoding:
            return Reply(self._encoder.encode(record), JSON)
        return Reply(msgspec.msgpack.encode(record), MSGPACK)

    @staticmethod
    def _evaluate_request(request: Request) -> EvaluateRequest:
        if request.payload:
            return decode_payload(request, EvaluateRequest)
        p = request.parameters
        try:
            x, y = float(p["x"]), float(p["y"])
            theta = float(p.get("theta", "0"))
            target = None
            if "tx" in p or "ty" in p:
                target = (float(p["tx"]), float(p["ty"]))
        except KeyError as e:
            raise RecordError("bad_pose", f"{e.args[0]}: missing", str(e.args[0])) from None
        except ValueError as e:
            raise RecordError("bad_pose", f"pose: {e}", "pose") from None
        if not all(math.isfinite(v) for v in (x, y, theta)):
            raise RecordError("bad_pose", "pose: x, y and theta must be finite", "pose")
        return EvaluateRequest(pose=Pose(x, y, theta), target=target)


def _msgpack_array(items: list[bytes]) -> bytes:
    """A MessagePack array of already-encoded items, without decoding them."""
    n = len(items)
    if n < 16:
        head = bytes([0x90 | n])
    elif n < 1 << 16:
        head = b"\xdc" + n.to_bytes(2, "big")
    else:
        head = b"\xdd" + n.to_bytes(4, "big")
    return head + b"".join(items)


def _targets(args: argparse.Namespace, sim: Sim) -> list[tuple[float, float]]:
    if Path(args.targets).is_file():
        targets = parse_targets_file(args.targets)
    else:
        sets = sim.world().get("target_sets", {})
        assert isinstance(sets, dict)
        if args.targets not in sets:
            raise TargetsError(f"the simulator's world has no target set {args.targets!r} "
                               f"(it has: {', '.join(sets)})")  # fmt: skip
        targets = [(float(x), float(y)) for x, y in sets[args.targets]]
    return targets[: args.first] if args.first else targets


def _logged_run(decisions: DecisionLog) -> str:
    """The run id of a log being carried on, so a resumed run keeps its id."""
    payload = decisions.read_payload(decisions.last_decision)
    return msgspec.msgpack.decode(payload, type=DecisionRecord).run if payload else ""


def _resume(mission: Mission, decisions: DecisionLog) -> None:
    """Carry on a run from its log: the target it was on and that target's memory."""
    finished = [e for e in decisions.tasks if e.kind in ("reached", "abandoned")]
    mission.task = len(finished)
    mission.outcomes = [e.kind for e in finished]
    mission.started = bool(decisions.tasks)
    mission.next_decision = decisions.last_decision + 1
    for ident in sorted(decisions.index):
        payload = decisions.read_payload(ident)
        assert payload is not None
        record = msgspec.msgpack.decode(payload, type=DecisionRecord)
        if record.task == mission.task and record.pose is not None:
            mission.task_decisions += 1
            mission.cycle.replay(record.pose, record.chosen)


def main(args: argparse.Namespace) -> int:
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s controller %(levelname)s %(message)s"
    )
    profile = load_controller_profile(args.profile)
    if args.decision_limit is not None:
        profile = tuned(profile, decision_limit=args.decision_limit)
    keys = Keys(args.robot)
    stop = stop_event_on_signals()
    session = open_session(session_config(args))
    workers: list[threading.Thread] = []
    try:
        sim = Sim(session, keys, args.sim_timeout)
        sim.wait()
        try:
            targets = _targets(args, sim)
        except TargetsError as e:
            log.error("%s", e)
            return 2
        decisions = DecisionLog(Path(args.run_dir) / "decisions.mcap")
        feed = ModelFeed(session, keys, args.model_wait)
        run_id = (
            args.run_id or _logged_run(decisions) or time.strftime(f"%Y%m%d-%H%M%S-{os.getpid()}")
        )
        mission = Mission(targets, DecisionCycle(profile, seed=args.seed), run=run_id,
                          model=feed.current)  # fmt: skip
        resumed = bool(decisions.index or decisions.tasks)
        if resumed:
            _resume(mission, decisions)
            log.info("resuming after decision %d, target %d", decisions.last_decision, mission.task)
        core = ControllerCore(mission, decisions)
        decision_pub = record_publisher(session, keys.controller_decision)
        task_pub = record_publisher(session, keys.controller_task)
        workers.append(
            serve_queries(
                session.declare_queryable(keys.controller_evaluate),
                lambda r: core.evaluate(r, sim),
                "controller:evaluate",
            )
        )
        workers.append(serve_queries(session.declare_queryable(keys.controller_decisions),
                                     core.decisions, "controller:decisions"))  # fmt: skip
        token = session.liveliness().declare_token(keys.alive("controller"))
        state = sim.state() if resumed else sim.reset(None)
        log.info("%d targets, profile %s, log %s", len(targets), profile.name, decisions.path)
        while not stop.is_set():
            with core.lock:
                events = mission.advance(state).events
            for event in events:
                task_pub.put(core.log.append_task(event))
                if event.kind == "mission_done":
                    log.info("mission done: %d of %d targets reached",
                             mission.outcomes.count("reached"), len(targets))  # fmt: skip
                else:
                    log.info("target %d %s after %d decisions", event.task + 1, event.kind,
                             event.decisions)  # fmt: skip
            if mission.target is None:
                break
            if any(e.kind == "reached" for e in events):
                feed.await_next()  # learning happens between targets: decide with its model
            with core.lock:
                step = mission.decide(state)
            assert step.record is not None and step.action is not None
            decision_pub.put(decisions.append_decision(step.record))
            state = _execute(sim, parse_action(step.action), state, stop)
        if args.linger:
            stop.wait()
        token.undeclare()
        feed.close()
        decisions.close()
    finally:
        close_session(session, workers)
    return 0


def _execute(sim: Sim, action: Action, state: SensorState, stop: threading.Event) -> SensorState:
    """Carry out an action; if the simulator is gone, pause until it is back, put the
    robot back where this decision was made if it came back fresh, and try again."""
    while not stop.is_set():
        try:
            return sim.act(action).state
        except SimGone:
            log.warning("the simulator stopped answering; pausing")
        sim.wait()
        try:
            now = sim.state()
            if (now.pose.x, now.pose.y, now.pose.theta) != (state.pose.x, state.pose.y,
                                                            state.pose.theta):  # fmt: skip
                if now.seq == 0:  # a fresh simulator: back to where the decision was made
                    sim.reset(state.pose)
                else:
                    return now  # the action was carried out before the simulator went away
        except SimGone:
            continue
        log.info("the simulator is back; resuming")
    return state

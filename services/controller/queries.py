"""What the controller answers while it drives: stored decisions and task events from its log
(a page at a time), the run it is on, and the decision it would make in a hypothetical state.
No Zenoh here: the service shell hands requests in."""

from __future__ import annotations

import copy
import threading

import msgspec

from common.records import (
    DecisionRecord,
    EvaluateRequest,
    LaserGeometry,
    OccupancyGrid,
    Pose,
    RunInfo,
    SensorState,
    TaskPage,
)
from common.requests import (
    JSON,
    MSGPACK,
    Reply,
    Request,
    decode_payload,
    encode_like,
    msgpack_array,
    msgpack_record,
)
from common.robot import Robot
from common.validation import RecordError, error_message
from services.controller.decision_log import DecisionLog
from services.controller.mission import Mission, ModelSource, decision_record
from services.controller.perception import Scan

#: Decision ids beyond this are no ids at all.
MAX_ID = 10**12
#: A page of decisions holds at most this many bytes of records (at least one record).
PAGE_BYTES = 2 * 1024 * 1024
#: ... and at most this many records.
PAGE_RECORDS = 1000
#: A page of task events holds at most this many.
PAGE_EVENTS = 1000

Model = ModelSource


class ControllerQueries:
    """Answers `controller/decisions`, `controller/tasks`, `controller/run`,
    `controller/occupancy` and `controller/evaluate`; thread-safe with the drive loop
    through `lock`."""

    def __init__(
        self,
        mission: Mission,
        log: DecisionLog,
        lock: threading.Lock,
        robot: Robot,
        model: Model,
        profile: str = "",
    ) -> None:
        self.mission = mission
        self.log = log
        self.lock = lock
        self.robot = robot
        self.model = model
        self.profile = profile
        self._json = msgspec.json.Encoder()
        self._grid: OccupancyGrid | None = None

    # ----------------------------------------------------------------- stored decisions

    def decisions(self, request: Request) -> Reply:
        """`?id=N` or `?id=latest`: that record; `?from=N;to=M` (inclusive): a DecisionPage
        of the stored records from N on, as many as a page holds, with where the next starts."""
        p = request.parameters
        as_json = p.get("format") == "json"
        if "id" in p:
            payload = self._payload(self._id(p["id"], "id"))
            if not as_json:
                return Reply(payload, MSGPACK)
            record = msgspec.msgpack.decode(payload, type=DecisionRecord)
            return Reply(self._json.encode(record), JSON)
        if "from" not in p and "to" not in p:
            raise RecordError("missing_id", "id: give ?id=N, ?id=latest or ?from=N;to=M", "id")
        first = self._id(p.get("from", "1"), "from")
        last = self._id(p.get("to", "latest"), "to")
        if last < first:
            raise RecordError("bad_range", f"to: {last} comes before from: {first}", "to")
        payloads, following = self._page(first, last)
        if as_json:
            records = [msgspec.msgpack.decode(x, type=DecisionRecord) for x in payloads]
            return Reply(
                self._json.encode({"type": "decision_page", "records": records, "next": following}),
                JSON,
            )
        page = msgpack_record(
            "decision_page", {"next": following}, {"records": msgpack_array(payloads)}
        )
        return Reply(page, MSGPACK)

    def _page(self, first: int, last: int) -> tuple[list[bytes], int | None]:
        stored = self.log.last_decision
        payloads: list[bytes] = []
        size = 0
        ident = first
        while ident <= min(last, stored):
            payload = self.log.read_payload(ident)
            if payload is not None:
                if payloads and (size + len(payload) > PAGE_BYTES or len(payloads) >= PAGE_RECORDS):
                    return payloads, ident
                payloads.append(payload)
                size += len(payload)
            ident += 1
        return payloads, None

    def _payload(self, ident: int) -> bytes:
        payload = self.log.read_payload(ident)
        if payload is None:
            latest = self.log.last_decision
            held = f"decisions 1 to {latest}" if latest else "no decision yet"
            raise RecordError(
                "unknown_decision", f"id: no decision {ident}; the log has {held}", "id"
            )
        return payload

    def _id(self, text: str, field: str) -> int:
        if text == "latest":
            if not self.log.index:
                raise RecordError("no_decisions", f"{field}: no decision has been made yet", field)
            return self.log.last_decision
        shown = text[:40]
        if len(text) > 13 or not text.isdigit() or not 1 <= int(text) <= MAX_ID:
            raise RecordError(
                "bad_id", f"{field}: {shown!r} is not a decision id (1 or more, or latest)", field
            )
        return int(text)

    # ----------------------------------------------------------------- task events and the run

    def tasks(self, request: Request) -> Reply:
        """`?from=K`: the run's task events from the K-th (0-based) on, a page at a time."""
        text = request.parameters.get("from", "0")
        if len(text) > 13 or not text.isdigit() or int(text) > MAX_ID:
            raise RecordError(
                "bad_parameter", f"from: {text[:40]!r} is not an index (0 or more)", "from"
            )
        start = int(text)
        with self.lock:
            events = self.log.tasks[start : start + PAGE_EVENTS]
            total = len(self.log.tasks)
        following = start + len(events) if start + len(events) < total else None
        return encode_like(request, TaskPage(events=events, next=following))

    def run(self, request: Request) -> Reply:
        with self.lock:
            mission = self.mission
            info = RunInfo(
                run=mission.run,
                decisions=mission.next_decision - 1,
                tasks=len(self.log.tasks),
                target=mission.task if mission.target is not None else None,
                targets=len(mission.targets),
                profile=self.profile,
            )
        return encode_like(request, info)

    def occupancy(self, request: Request) -> Reply:
        """The occupancy grid tier 2 has built so far (the `plan` profile)."""
        grid = self.grid()
        if grid is None:
            tier2 = self.mission.cycle.tier_two is not None
            raise RecordError(
                "no_grid",
                "occupancy: no grid yet; the robot has not scanned anything"
                if tier2
                else f"occupancy: the {self.profile or 'running'} profile has no tier 2, so no "
                "occupancy grid is kept (start the controller with --profile plan)",
                "occupancy",
            )
        return encode_like(request, grid)

    def grid(self) -> OccupancyGrid | None:
        """The grid as a record, made again only when it has changed."""
        with self.lock:
            tier_two = self.mission.cycle.tier_two
            grid = tier_two.grid if tier_two is not None else None
            if grid is None:
                return None
            if self._grid is None or self._grid.revision != grid.updates:
                self._grid = grid.to_record()
            return self._grid

    # ----------------------------------------------------------------- hypotheticals

    def evaluate(self, request: Request) -> Reply:
        """The decision the controller would make in a hypothetical state; changes nothing.
        It decides with the same memory and the same learned model as the robot's next one."""
        ask = _evaluate_request(request)
        with self.lock:
            cycle = copy.deepcopy(self.mission.cycle)
            mission = self.mission
            target: tuple[float, float] | None
            if ask.target is not None:
                target, origin = ask.target, "asked"
            elif mission.target is not None:
                target, origin = mission.target, "current"
            else:  # the mission is over: where it ended is where we are headed still
                target, origin = (mission.targets[-1], "last") if mission.targets else (None, "")
        laser = self.robot.laser
        if ask.ranges is not None:
            state = _given_scan(ask.pose, ask.ranges, laser)
        else:
            state = self.robot.scan_at(ask.pose)
        if target is None:
            raise RecordError(
                "no_target",
                "target: the mission has no targets and none was given, so there is nowhere "
                "to head for; ask with a target (target=X,Y, or whynav ask what-if --target X Y)",
                "target",
            )
        model, revision = self.model()
        decision = cycle.decide(Scan.from_state(state), target, model, state.people)
        record = decision_record(
            decision, state, target, ident=0, run="hypothetical", revision=revision
        )
        record = msgspec.structs.replace(record, target_from=origin)
        if request.parameters.get("format") == "json" or "json" in request.encoding:
            return Reply(self._json.encode(record), JSON)
        return Reply(msgspec.msgpack.encode(record), MSGPACK)


def _given_scan(pose: Pose, ranges: list[float], laser: LaserGeometry) -> SensorState:
    if len(ranges) != laser.beams:
        raise RecordError(
            "bad_scan", f"ranges: {len(ranges)} ranges; the laser has {laser.beams} beams", "ranges"
        )
    return SensorState(
        pose=pose,
        ranges=ranges,
        angle_min=laser.angle_min,
        angle_increment=laser.angle_increment,
        range_max=laser.range_max,
        time=0.0,
        seq=0,
    )


def _evaluate_request(request: Request) -> EvaluateRequest:
    """From a payload, or from `?x=;y=;theta=[;tx=;ty=]`; every number finite and bounded."""
    if request.payload:
        return decode_payload(request, EvaluateRequest)
    p = request.parameters
    values: dict[str, float] = {}
    for name in ("x", "y", "theta", "tx", "ty"):
        if name in p:
            try:
                values[name] = float(p[name])
            except ValueError:
                raise RecordError(
                    "bad_pose", f"{name}: {p[name][:40]!r} is not a number", name
                ) from None
    for name in ("x", "y"):
        if name not in values:
            raise RecordError("bad_pose", f"{name}: missing (give ?x=;y=[;theta=])", name)
    if ("tx" in values) != ("ty" in values):
        raise RecordError("bad_target", "tx, ty: give both or neither", "tx")
    target = (values["tx"], values["ty"]) if "tx" in values else None
    data = {"pose": [values["x"], values["y"], values.get("theta", 0.0)], "target": target}
    try:
        return msgspec.convert(data, EvaluateRequest)
    except msgspec.ValidationError as e:
        message = error_message(e)[:200]
        field = message.split(":", 1)[0] if ":" in message else "pose"
        raise RecordError(
            "bad_target" if field == "target" else "bad_pose", message, field
        ) from None

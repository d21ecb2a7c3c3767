"""The live view's blocking asks, over its Zenoh session: the world, the run, its task events,
the model, the occupancy grid, the path so far, the latest state, and questions to Why. Each
returns None (or nothing) when the service that owns it does not answer, never raises for it."""

from __future__ import annotations

import logging
from typing import TypeVar

import msgspec

from common.clients.controller import ControllerClient
from common.people import CrowdModel
from common.records import ExplainRequest, OccupancyGrid, Pose, SensorState, TaskEvent
from common.shell import Shell, timed_out
from common.validation import RecordError, error_from_reply
from services.dashboard.keep_up import Sources
from services.dashboard.views import DecisionView, ModelView
from services.sim.world import World, WorldError, parse_world

log = logging.getLogger("whynav.dashboard")
#: How long a question to Why may take before the page is told Why is not answering (s); a
#: what-if, which Why takes on to the controller and the simulator, twice as long.
EXPLAIN_TIMEOUT = 5.0
WHAT_IF_TIMEOUT = 10.0
T = TypeVar("T")
_json = msgspec.json.Encoder()


class _PosePage(msgspec.Struct):
    """A page of stored decisions, read for their poses only."""

    records: list[DecisionView] = []
    next: int | None = None


class ZenohAsks:
    """One method per source of the page; `sources()` hands them to the web side."""

    def __init__(self, shell: Shell) -> None:
        self.shell = shell
        self.keys = shell.keys
        self.controller = ControllerClient(shell)

    def sources(self) -> Sources:
        return Sources(
            explain=self.explain,
            world=self.world,
            run=self.controller.run,
            tasks=self.tasks,
            model=self.model,
            occupancy=self.occupancy,
            history=self.history,
            latest_state=self.latest_state,
            crowd=self.crowd,
        )

    def _one(self, selector: str, kind: type[T], timeout: float) -> T | None:
        for reply in self.shell.get(selector, timeout=timeout):
            if reply.ok is not None:
                try:
                    return msgspec.msgpack.decode(reply.ok.payload.to_bytes(), type=kind)
                except (msgspec.DecodeError, msgspec.ValidationError):
                    return None
        return None

    def explain(self, request: ExplainRequest) -> bytes:
        payload = _json.encode(request)
        # a what-if goes on from Why to the controller and the simulator
        timeout = WHAT_IF_TIMEOUT if request.question == "what_if" else EXPLAIN_TIMEOUT
        for reply in self.shell.get(self.keys.why_explain, payload=payload, timeout=timeout):
            if reply.ok is not None:
                return bytes(reply.ok.payload.to_bytes())
            if reply.err is not None and not timed_out(reply):
                raise error_from_reply(reply.err.payload.to_bytes(), "why_error")
        if self.shell.alive("why"):
            raise RecordError(
                "why_not_answering",
                f"question: Why is not answering: its service runs but said nothing within "
                f"{timeout:g} s (busy, or frozen); try again in a moment",
                "question",
            )
        raise RecordError(
            "no_why",
            "question: the Why service is not running (start it with deploy/up.sh, or "
            "up --only why beside the others)",
            "question",
        )

    def world(self) -> World | None:
        for reply in self.shell.get(self.keys.sim_world, timeout=3.0):
            if reply.ok is not None:
                try:
                    return parse_world(reply.ok.payload.to_bytes())
                except WorldError as e:
                    log.warning("the simulator's world cannot be drawn: %s", e)
        return None

    def occupancy(self) -> OccupancyGrid | None:
        return self._one(self.keys.controller_occupancy, OccupancyGrid, 3.0)

    def model(self) -> ModelView | None:
        return self._one(self.keys.spatial_model, ModelView, 5.0)

    def crowd(self) -> CrowdModel | None:
        return self._one(self.keys.crowd_model, CrowdModel, 5.0)

    def tasks(self) -> list[TaskEvent]:
        return self.controller.tasks()

    def history(self, first: int, last: int) -> list[tuple[int, float, float]]:
        """(decision, x, y) of the stored decisions first..last, a page at a time."""
        poses: list[tuple[int, float, float]] = []
        start: int | None = first
        while start is not None and start <= last:
            selector = f"{self.keys.controller_decisions}?from={start};to={last}"
            page = self._one(selector, _PosePage, 20.0)
            if page is None:
                break
            poses += [(r.decision, r.pose[0], r.pose[1]) for r in page.records if r.pose]
            start = page.next
        return poses

    def latest_state(self) -> SensorState | None:
        record = self.controller.latest()
        if record is None or record.pose is None or record.scan is None or record.laser is None:
            return None
        laser = record.laser
        return SensorState(
            pose=Pose(*record.pose),
            ranges=record.scan,
            angle_min=laser.angle_min,
            angle_increment=laser.angle_increment,
            range_max=laser.range_max,
            time=record.time or 0.0,
            seq=0,
        )

"""How far the robot has come, as the benchmarks measure it from outside: decisions made (from
`controller/run`) and the simulated time of the latest (from the controller's log)."""

from __future__ import annotations

import time

import msgspec
import zenoh

from common.keys import Keys
from common.records import DecisionPage, RunInfo


def decisions(session: zenoh.Session, robot: str) -> int:
    """The id of the controller's latest decision (0 before any, or if it does not answer)."""
    for reply in session.get(Keys(robot).controller_run, timeout=5.0):
        if reply.ok is not None:
            return msgspec.msgpack.decode(reply.ok.payload.to_bytes(), type=RunInfo).decisions
    return 0


def sim_time(session: zenoh.Session, robot: str, decision: int) -> float:
    """The simulated time of a decision (s), from the controller's log."""
    key = f"{Keys(robot).controller_decisions}?from={decision};to={decision}"
    for reply in session.get(key, timeout=5.0):
        if reply.ok is not None:
            page = msgspec.msgpack.decode(reply.ok.payload.to_bytes(), type=DecisionPage)
            if page.records and page.records[0].time is not None:
                return float(page.records[0].time)
    raise RuntimeError(f"the controller's log has no time for decision {decision}")


class Progress:
    """Where the robot is in its mission now: decisions made, simulated time, wall time."""

    def __init__(self, session: zenoh.Session, robot: str) -> None:
        self.decisions = decisions(session, robot)
        self.sim = sim_time(session, robot, self.decisions) if self.decisions else 0.0
        self.wall = time.monotonic()

    def since(self, start: Progress) -> tuple[float, float]:
        """Decisions per wall second, and simulated seconds per wall second (the robot's pace:
        at --speed F it should stay F), from `start` to this."""
        span = self.wall - start.wall
        return (self.decisions - start.decisions) / span, (self.sim - start.sim) / span


def rate(session: zenoh.Session, robot: str, seconds: float) -> tuple[float, float]:
    """Decisions per second and the pace over the next `seconds`."""
    first = Progress(session, robot)
    time.sleep(seconds)  # the measurement interval itself
    return Progress(session, robot).since(first)

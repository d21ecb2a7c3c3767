"""A whole-system run of a target set, watched from outside: every explanation aggregated as
it arrives, every pose kept for the paths, every task event, with a progress bar."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import msgspec

from common.records import Explanation, TaskEvent
from services.experiment.aggregate import Aggregate
from services.ops.stack import StackOptions
from services.ops.watch import watched


class _Pose(msgspec.Struct):
    """The few fields of a DecisionRecord the paths need (the rest is skipped unread)."""

    decision: int
    task: int | None = None
    pose: tuple[float, float, float] | None = None


@dataclass
class Run:
    aggregate: Aggregate = field(default_factory=Aggregate)
    events: list[TaskEvent] = field(default_factory=list)
    #: task -> decision id -> position (the subscriptions are not ordered with each other,
    #: so positions are put in order by id when the run is done)
    positions: dict[int, dict[int, tuple[float, float]]] = field(default_factory=dict)
    explained: int = 0
    decided: int = 0
    wall_s: float = 0.0
    stack: Path | None = None

    @property
    def paths(self) -> dict[int, list[tuple[float, float]]]:
        """task -> the positions of its decisions in order, ending where it ended."""
        ends = {e.task: e.pose for e in self.events if e.kind in ("reached", "abandoned")}
        out: dict[int, list[tuple[float, float]]] = {}
        for task in sorted({*self.positions, *ends}):
            steps = self.positions.get(task, {})
            path = [steps[i] for i in sorted(steps)]
            end = ends.get(task)
            if end is not None:
                path.append((end[0], end[1]))
            out[task] = path
        return out


def _bar(run: Run, total: int, began: float) -> str:
    done = sum(e.kind in ("reached", "abandoned") for e in run.events)
    reached = sum(e.kind == "reached" for e in run.events)
    elapsed = time.monotonic() - began
    rate = run.decided / elapsed if elapsed > 0 else 0.0
    left = (elapsed / done * (total - done)) if done else 0.0
    filled = int(30 * done / max(1, total))
    return (f"\r[{'#' * filled}{'.' * (30 - filled)}] {done}/{total} targets, {reached} reached, "
            f"{run.decided} decisions, {rate:.0f}/s, ~{left / 60:.1f} min left ")  # fmt: skip


TOPICS = {"why": "why/explanation", "task": "controller/task", "decision": "controller/decision"}
#: How long the last explanations may take to arrive after the mission is done (s).
DRAIN_TIMEOUT = 30.0


def collect(options: StackOptions, total: int, folder: Path, timeout: float) -> Run:
    """Start everything, run the mission, collect, stop everything."""
    run = Run()
    began = time.monotonic()
    explanation = msgspec.msgpack.Decoder(Explanation)
    task = msgspec.msgpack.Decoder(TaskEvent)
    pose = msgspec.msgpack.Decoder(_Pose)
    with watched(options, folder, TOPICS) as (stack, watch):
        run.stack = stack.run_folder
        deadline = began + timeout
        last: int | None = None  # the mission's last decision id, once it is done
        while time.monotonic() < deadline:
            if last is not None and run.explained >= last and run.decided >= last:
                break
            message = watch.take(0.5)
            if message is None:
                continue
            kind, payload = message
            if kind == "why":
                run.aggregate.add(explanation.decode(payload))
                run.explained += 1
            elif kind == "decision":
                p = pose.decode(payload)
                run.decided += 1
                if p.task is not None and p.pose is not None:
                    run.positions.setdefault(p.task, {})[p.decision] = (p.pose[0], p.pose[1])
            else:
                event = task.decode(payload)
                run.events.append(event)
                if event.kind in ("reached", "abandoned"):
                    print(_bar(run, total, began), end="", file=sys.stderr, flush=True)
                if event.kind == "mission_done":
                    last = event.decision
                    deadline = min(deadline, time.monotonic() + DRAIN_TIMEOUT)
        print(file=sys.stderr)
    run.wall_s = time.monotonic() - began
    return run

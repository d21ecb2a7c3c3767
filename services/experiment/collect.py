"""A whole-system run of a target set, watched from outside: every explanation aggregated as
it arrives, every pose kept for the paths, every task event, with a progress bar."""

from __future__ import annotations

import argparse
import queue
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import msgspec
import zenoh

from common.keys import Keys
from common.records import Explanation, TaskEvent
from common.service import open_session
from common.zenoh_conf import client_config
from services.experiment.aggregate import Aggregate
from services.ops.deploy import down_folder, up


class _Pose(msgspec.Struct):
    """The few fields of a DecisionRecord the paths need (the rest is skipped unread)."""

    decision: int
    task: int | None = None
    pose: tuple[float, float, float] | None = None


@dataclass
class Run:
    aggregate: Aggregate = field(default_factory=Aggregate)
    events: list[TaskEvent] = field(default_factory=list)
    #: task -> positions of its decisions, in order
    paths: dict[int, list[tuple[float, float]]] = field(default_factory=dict)
    explained: int = 0
    decided: int = 0
    wall_s: float = 0.0
    stack: Path | None = None


def _enqueue(inbox: queue.Queue[tuple[str, bytes]], kind: str) -> Callable[[zenoh.Sample], None]:
    """A subscriber callback that only hands the sample over."""

    def put(sample: zenoh.Sample) -> None:
        inbox.put((kind, sample.payload.to_bytes()))

    return put


def _bar(run: Run, total: int, began: float) -> str:
    done = sum(e.kind in ("reached", "abandoned") for e in run.events)
    reached = sum(e.kind == "reached" for e in run.events)
    elapsed = time.monotonic() - began
    rate = run.decided / elapsed if elapsed > 0 else 0.0
    left = (elapsed / done * (total - done)) if done else 0.0
    filled = int(30 * done / max(1, total))
    return (f"\r[{'#' * filled}{'.' * (30 - filled)}] {done}/{total} targets, {reached} reached, "
            f"{run.decided} decisions, {rate:.0f}/s, ~{left / 60:.1f} min left ")  # fmt: skip


def collect(args: argparse.Namespace, total: int, folder: Path, timeout: float) -> Run:
    """Start everything, run the mission, collect, stop everything."""
    run = Run()
    keys = Keys(args.robot)
    inbox: queue.Queue[tuple[str, bytes]] = queue.Queue()
    held: dict[str, object] = {}

    def watch(endpoint: str) -> None:
        session = open_session(client_config(endpoint))
        held["session"] = session
        subs = []
        for kind, key in (("why", keys.why_explanation), ("task", keys.controller_task),
                          ("decision", keys.controller_decision)):  # fmt: skip
            subs.append(session.declare_subscriber(key, _enqueue(inbox, kind)))
        held["subs"] = subs

    began = time.monotonic()
    status, _, stack = up(args, folder, ready=watch)
    run.stack = stack
    if status:
        raise RuntimeError(f"the system did not start (logs in {stack}/logs)")
    explanation = msgspec.msgpack.Decoder(Explanation)
    task = msgspec.msgpack.Decoder(TaskEvent)
    pose = msgspec.msgpack.Decoder(_Pose)
    finished_at: float | None = None
    try:
        deadline = began + timeout
        while time.monotonic() < deadline:
            if finished_at is not None and (run.explained >= run.decided
                                            or time.monotonic() > finished_at + 30):  # fmt: skip
                break
            try:
                kind, payload = inbox.get(timeout=0.5)
            except queue.Empty:
                continue
            if kind == "why":
                run.aggregate.add(explanation.decode(payload))
                run.explained += 1
            elif kind == "decision":
                p = pose.decode(payload)
                run.decided += 1
                if p.task is not None and p.pose is not None:
                    run.paths.setdefault(p.task, []).append((p.pose[0], p.pose[1]))
            else:
                event = task.decode(payload)
                run.events.append(event)
                if event.kind in ("reached", "abandoned") and event.pose is not None:
                    run.paths.setdefault(event.task, []).append((event.pose[0], event.pose[1]))
                    print(_bar(run, total, began), end="", file=sys.stderr, flush=True)
                if event.kind == "mission_done":
                    finished_at = time.monotonic()
        print(file=sys.stderr)
    finally:
        session = held.get("session")
        if isinstance(session, zenoh.Session):
            for sub in held.get("subs", []):  # type: ignore[attr-defined]
                sub.undeclare()
            session.close()
        down_folder(stack)
    run.wall_s = time.monotonic() - began
    return run

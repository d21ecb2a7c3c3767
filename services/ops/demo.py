"""`whynav demo`: the whole system on the default world, shown decision by decision:
what the robot does and why, progress over the targets, a summary, and everything stopped."""

from __future__ import annotations

import argparse
import queue
import statistics
import time
from pathlib import Path

import msgspec
import zenoh

from common.keys import Keys
from common.records import Explanation, TaskEvent
from common.service import open_session
from common.zenoh_conf import client_config
from services.ops.deploy import RUNS, add_up_arguments, down_folder, how_to_ask, up
from services.ops.launch import free_port


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_up_arguments(parser)
    parser.set_defaults(port=0)
    parser.add_argument("--every", type=int, default=1, metavar="K",
                        help="show every K-th decision (default: all)")  # fmt: skip
    parser.add_argument("--timeout", type=float, default=3600.0, help="give up after S seconds")


def _line(e: Explanation, target: str) -> str:
    why = e.answers.why or ""
    sure = e.answers.confidence or ""
    return f"#{e.decision:<5d} {target:>12s}  {why}\n{'':20s}{sure}"


def main(args: argparse.Namespace) -> int:
    if args.first is None and args.targets.isdigit():  # `--targets N` cuts the tour
        args.first, args.targets = int(args.targets), "default"
    args.port = args.port or free_port()
    folder = RUNS / f"demo-{args.port}"
    print(f"starting the router and the four services (logs in {folder}/logs) ...", flush=True)
    keys = Keys(args.robot)
    inbox: queue.Queue[tuple[str, bytes]] = queue.Queue()
    held: dict[str, object] = {}

    def watch(endpoint: str) -> None:  # before the controller starts: miss nothing
        session = open_session(client_config(endpoint))
        held["session"] = session
        held["subs"] = [
            session.declare_subscriber(keys.why_explanation,
                                       lambda s: inbox.put(("why", s.payload.to_bytes()))),
            session.declare_subscriber(keys.controller_task,
                                       lambda s: inbox.put(("task", s.payload.to_bytes()))),
        ]  # fmt: skip

    status, endpoint, folder = up(args, folder, ready=watch)
    if status or "session" not in held:
        return status or 1
    print("up. Meanwhile, from another terminal:\n" + how_to_ask(endpoint, args.robot) + "\n")
    session = held["session"]
    assert isinstance(session, zenoh.Session)
    subs = held["subs"]
    assert isinstance(subs, list)
    began = time.monotonic()
    explained: list[Explanation] = []
    events: list[TaskEvent] = []
    try:
        explanation = msgspec.msgpack.Decoder(Explanation)
        task = msgspec.msgpack.Decoder(TaskEvent)
        current = "starting"
        total = 0
        deadline = began + args.timeout
        while time.monotonic() < deadline:
            try:
                kind, payload = inbox.get(timeout=1.0)
            except queue.Empty:
                continue
            if kind == "why":
                e = explanation.decode(payload)
                explained.append(e)
                if e.decision % args.every == 0:
                    print(_line(e, current), flush=True)
                continue
            event = task.decode(payload)
            events.append(event)
            reached = sum(x.kind == "reached" for x in events)
            if event.kind == "started":
                total = max(total, event.task + 1)
                current = f"target {event.task + 1}"
                where = event.target or (0.0, 0.0)
                print(f"--- target {event.task + 1} at ({where[0]:.1f}, {where[1]:.1f}) ---",
                      flush=True)  # fmt: skip
            elif event.kind in ("reached", "abandoned"):
                print(f"--- target {event.task + 1} {event.kind} after {event.decisions} "
                      f"decisions ({reached} reached so far) ---", flush=True)  # fmt: skip
            elif event.kind == "mission_done":
                time.sleep(0.5)  # the last explanations are still on their way
                while not inbox.empty():
                    kind, payload = inbox.get()
                    if kind == "why":
                        explained.append(explanation.decode(payload))
                break
        for sub in subs:
            sub.undeclare()
    except KeyboardInterrupt:
        print("\ninterrupted", flush=True)
    finally:
        session.close()
        print("stopping everything ...", flush=True)
        down_folder(folder)
    outcomes = [e for e in events if e.kind in ("reached", "abandoned")]
    reached = sum(e.kind == "reached" for e in outcomes)
    times = [e.elapsed_ms for e in explained if e.elapsed_ms is not None]
    print("\n=== summary ===")
    print(f"targets reached: {reached} of {len(outcomes)}")
    print(f"decisions: {sum(e.decisions for e in outcomes)} ({len(explained)} explained)")
    if times:
        print(f"mean explanation time: {statistics.fmean(times):.3f} ms a decision "
              f"(all three answers; the paper: 2.52 ms)")  # fmt: skip
    print(f"wall time: {time.monotonic() - began:.1f} s; logs: {Path(folder) / 'logs'}")
    return 0 if outcomes and reached == len(outcomes) else 1

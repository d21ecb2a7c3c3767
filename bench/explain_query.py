"""Benchmark: the `why/explain?question=all` round trip through the router, from a separate
process (this one) to the Why service process; and the whole pipeline's decisions per
second on the default world. Goal: median <= 1 ms, p99 <= 5 ms. Prints and writes JSON.
Run: `.venv/bin/python bench/explain_query.py`."""

from __future__ import annotations

import argparse
import os
import platform
import random
import sys
import tempfile
import time
from pathlib import Path

import msgspec
import zenoh

from bench.results import latency, write_results
from common.keys import Keys
from common.records import TaskEvent
from common.shell import wait_for_token
from services.ops.launch import client, free_port, router
from services.ops.stack import StackOptions
from services.ops.watch import watched
from services.sim.world import default_world


def records_of_a_run(count: int) -> list[bytes]:
    """Real decisions: a default-world tour run in-process, encoded as the controller does."""
    from common.actions import parse_action
    from services.controller.cycle import DecisionCycle
    from services.controller.mission import Mission
    from services.controller.profile import load_controller_profile
    from services.sim.simulator import Simulator

    world = default_world()
    sim = Simulator(world)
    mission = Mission(world.targets("default") * 5, DecisionCycle(load_controller_profile()),
                      run="bench")  # fmt: skip
    out: list[bytes] = []
    state = sim.state
    while len(out) < count:
        step = mission.step(state)
        if step.done or step.record is None or step.action is None:
            break
        out.append(msgspec.msgpack.encode(step.record))
        state = sim.act(parse_action(step.action)).state
    return out


def round_trips(queries: int, decisions: int) -> dict[str, float]:
    keys = Keys("bench")
    payloads = records_of_a_run(decisions)
    with tempfile.TemporaryDirectory() as folder, router(Path(folder)) as (endpoint, processes):
        processes.start("why", "why", "--router", endpoint, "--robot", keys.robot,
                        "--catch-up-wait", "0")  # fmt: skip
        with client(endpoint) as session:
            assert wait_for_token(session, keys.alive("why"), 60.0), processes.log("why")
            publisher = session.declare_publisher(
                keys.controller_decision, congestion_control=zenoh.CongestionControl.BLOCK
            )
            for payload in payloads:
                publisher.put(payload)
            last = len(payloads)
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:  # until the service has them all
                replies = list(session.get(f"{keys.why_explain}?decision={last};question=why",
                                           timeout=5.0))  # fmt: skip
                if replies and replies[0].ok is not None:
                    break
                time.sleep(0.1)
            rng = random.Random(1)
            samples = []
            querier = session.declare_querier(keys.why_explain, timeout=5.0)
            for i in range(queries + 200):
                ident = rng.randint(1, last)
                start = time.perf_counter_ns()
                replies = list(querier.get(parameters=f"decision={ident};question=all"))
                elapsed = (time.perf_counter_ns() - start) / 1e6
                assert replies and replies[0].ok is not None
                if i >= 200:  # warm-up left out
                    samples.append(elapsed)
    return {**latency(samples), "queries": len(samples), "decisions_indexed": len(payloads)}


def pipeline() -> dict[str, float]:
    """Decisions per second of router, sim, spatial model, Why and controller together."""
    options = StackOptions(port=free_port(), robot="pipeline")
    events: list[tuple[float, TaskEvent]] = []
    decoder = msgspec.msgpack.Decoder(TaskEvent)
    with (
        tempfile.TemporaryDirectory() as folder,
        watched(options, Path(folder), {"task": "controller/task"}) as (_, watch),
    ):
        deadline = time.monotonic() + 600
        while not any(e.kind == "mission_done" for _, e in events):
            assert time.monotonic() < deadline, "the mission did not finish in 600 s"
            message = watch.take(1.0)
            if message is not None:
                events.append((time.perf_counter(), decoder.decode(message[1])))
    first = next(t for t, e in events if e.kind == "started")
    last, _done = next((t, e) for t, e in events if e.kind == "mission_done")
    outcomes = [e for _, e in events if e.kind in ("reached", "abandoned")]
    decisions = sum(e.decisions for e in outcomes)
    return {"decisions": decisions, "wall_s": last - first,
            "decisions_per_s": decisions / (last - first),
            "reached": sum(e.kind == "reached" for e in outcomes),
            "targets": len(outcomes)}  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=3000)
    parser.add_argument("--decisions", type=int, default=2000)
    parser.add_argument("--out", default="bench/results/explain_query.json")
    args = parser.parse_args()
    trips = round_trips(args.queries, args.decisions)
    print(f"why/explain question=all round trip: median {trips['median_ms']:.3f} ms, "
          f"p99 {trips['p99_ms']:.3f} ms over {trips['queries']} queries "
          "(goal: median <= 1 ms, p99 <= 5 ms)", flush=True)  # fmt: skip
    flow = pipeline()
    print(f"pipeline on the default world: {flow['decisions']} decisions in {flow['wall_s']:.1f} s "
          f"= {flow['decisions_per_s']:.0f} decisions/s ({flow['reached']}/{flow['targets']} "
          "targets reached)")  # fmt: skip
    results = {"benchmark": "explain_query", "python": platform.python_version(),
               "cpus": os.cpu_count(), "round_trip": trips, "pipeline": flow}  # fmt: skip
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())

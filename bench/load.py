"""Benchmark: the Why service under load. While the robot travels (hunter-10's paper230, or a
generated floor when the team's shared folder is absent), 16 client processes each ask 300
`question=all` for random stored decisions. Prints queries per second, latency (median, p99,
max), errors, and the robot's decision rate without and with the load; writes JSON.

Run: `.venv/bin/python -m bench.load [--clients 16] [--queries 300]`."""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import msgspec

from bench.results import latency, write_results
from bench.worlds import bench_world
from common.records import RunInfo
from services.ops.launch import client
from services.ops.stack import StackOptions, free_port
from services.ops.watch import watched


def run_client(endpoint: str, robot: str, count: int, seed: int, last: int) -> int:
    """One client process: says "ready", waits for "go" on stdin, then asks `count` queries
    for random decisions 1..last; its latencies and its start and end times as JSON."""
    rng = random.Random(seed)
    samples: list[float] = []
    errors = 0
    with client(endpoint) as session:
        querier = session.declare_querier(f"whynav/{robot}/why/explain", timeout=10.0)
        list(querier.get(parameters="decision=1;question=why"))  # warm up the route
        print("ready", flush=True)
        sys.stdin.readline()
        began = time.time()
        for _ in range(count):
            ident = rng.randint(1, last)
            start = time.perf_counter_ns()
            replies = list(querier.get(parameters=f"decision={ident};question=all"))
            samples.append((time.perf_counter_ns() - start) / 1e6)
            if not replies or replies[0].ok is None:
                errors += 1
        ended = time.time()
        querier.undeclare()
    print(json.dumps({"samples": samples, "errors": errors, "began": began, "ended": ended}),
          flush=True)  # fmt: skip
    return 0


def decisions(session: object, robot: str) -> int:
    import zenoh

    assert isinstance(session, zenoh.Session)
    for reply in session.get(f"whynav/{robot}/controller/run", timeout=5.0):
        if reply.ok is not None:
            return msgspec.msgpack.decode(reply.ok.payload.to_bytes(), type=RunInfo).decisions
    return 0


def rate(session: object, robot: str, seconds: float) -> float:
    """Decisions per second made over `seconds`."""
    first, began = decisions(session, robot), time.monotonic()
    time.sleep(seconds)  # the measurement interval itself
    return (decisions(session, robot) - first) / (time.monotonic() - began)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=16)
    parser.add_argument("--queries", type=int, default=300, help="per client")
    parser.add_argument("--stored", type=int, default=3000,
                        help="decisions to wait for before the load starts")  # fmt: skip
    parser.add_argument("--out", default="bench/results/load.json")
    parser.add_argument("--client", nargs=5, metavar=("ENDPOINT", "ROBOT", "N", "SEED", "LAST"),
                        help=argparse.SUPPRESS)  # fmt: skip
    args = parser.parse_args()
    if args.client:
        endpoint, robot, count, seed, last = args.client
        return run_client(endpoint, robot, int(count), int(seed), int(last))
    world, targets = bench_world()
    options = StackOptions(port=free_port(), robot="load", world=world, targets=targets)
    with tempfile.TemporaryDirectory() as folder, watched(options, Path(folder), {}) as (
        stack, watch,
    ):  # fmt: skip
        session = watch.session
        print(f"waiting for {args.stored} decisions on {world} ...", file=sys.stderr, flush=True)
        deadline = time.monotonic() + 900
        while (made := decisions(session, options.robot)) < args.stored:
            assert time.monotonic() < deadline, f"only {made} decisions"
            time.sleep(0.5)  # polling the controller's progress
        quiet = rate(session, options.robot, 10.0)
        last = decisions(session, options.robot)
        print(f"robot alone: {quiet:.0f} decisions/s; {args.clients} clients x {args.queries} "
              f"queries over decisions 1..{last} ...", file=sys.stderr, flush=True)  # fmt: skip
        command = [sys.executable, "-m", "bench.load", "--client", stack.endpoint,
                   options.robot, str(args.queries)]  # fmt: skip
        procs = [subprocess.Popen([*command, str(seed), str(last)], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True)
                 for seed in range(args.clients)]  # fmt: skip
        for p in procs:  # every client started and connected before the load begins
            assert p.stdout is not None and p.stdout.readline().strip() == "ready"
        first = decisions(session, options.robot)
        go = time.monotonic()
        for p in procs:
            assert p.stdin is not None
            p.stdin.write("go\n")
            p.stdin.flush()
        outputs = [json.loads(p.communicate(timeout=900)[0]) for p in procs]
        loaded = (decisions(session, options.robot) - first) / (time.monotonic() - go)
    wall = max(o["ended"] for o in outputs) - min(o["began"] for o in outputs)
    samples = [s for o in outputs for s in o["samples"]]
    errors = sum(o["errors"] for o in outputs)
    figures = latency(samples)
    figures["max_ms"] = max(samples)
    total = len(samples)
    results = {
        "benchmark": "load", "python": platform.python_version(), "cpus": os.cpu_count(),
        "world": world, "clients": args.clients, "queries": total, "errors": errors,
        "queries_per_s": total / wall, "latency": figures,
        "robot_decisions_per_s": {"alone": quiet, "under_load": loaded,
                                  "kept": loaded / quiet if quiet else 0.0},
    }  # fmt: skip
    print(f"{total} queries from {args.clients} clients in {wall:.1f} s = "
          f"{total / wall:.0f} queries/s, {errors} errors; latency median "
          f"{figures['median_ms']:.2f} ms, p99 {figures['p99_ms']:.2f} ms, max "
          f"{figures['max_ms']:.1f} ms; robot {quiet:.0f} -> {loaded:.0f} decisions/s "
          f"({100 * loaded / quiet if quiet else 0:.0f}% kept)")  # fmt: skip
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())

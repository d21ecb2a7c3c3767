"""Benchmark: how a decision's and a target's costs grow as the spatial model does.

The whole paper230 tour of hunter-10 in process (controller, simulator and learner, no
Zenoh), in buckets of 23 targets: the deciding thread's CPU per decision (median, p99), the
learner's CPU per learned target (median, p99), and what moving the model costs a target
(its MessagePack's size, encoding it, decoding it as the controller does, indexing it for
the Advisors). Issue 24: the pipeline's rate fell through a run because these grew with the
model; they should stay near flat. Thread CPU time, so that another process's load on a
shared machine does not show. Prints the figures and writes JSON.
Run: `.venv/bin/python -m bench.growth [--profile plan] [--targets 230]`.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path
from typing import Any

import msgspec

from bench.results import latency, write_results
from common.actions import parse_action
from services.controller.cycle import DecisionCycle
from services.controller.mission import Mission
from services.controller.model_feed import ModelDecoder
from services.controller.profile import PROFILES, load_controller_profile
from services.sim.simulator import SimConfig, Simulator
from services.sim.world import load_world
from services.spatial_model.keeper import ModelKeeper
from services.spatial_model.queries import ModelIndex

REPO = Path(__file__).resolve().parents[1]
HUNTER = Path(os.environ.get("WHYNAV_SHARED", REPO.parent / "shared")) / "worlds" / "hunter-10.json"
#: Targets a bucket holds (paper230 in ten).
BUCKET = 23


def _ms(clock: float) -> float:
    return 1000.0 * (time.thread_time() - clock)


def tour(profile_name: str, count: int) -> list[dict[str, Any]]:
    """Per bucket of targets: decisions, decide CPU, learning CPU, the model's moving costs."""
    world = load_world(str(HUNTER))
    profile = load_controller_profile(profile_name)
    sim = Simulator(world, SimConfig(actions=profile.actions.name, seed=1))
    keeper = ModelKeeper()
    mission = Mission(
        world.targets("paper230")[:count],
        DecisionCycle(profile, seed=1),
        run="bench",
        model=lambda: (keeper.index, keeper.model.revision),
    )
    decoder = ModelDecoder()  # as the controller decodes a model it hears
    buckets: dict[int, dict[str, list[float]]] = {}
    state = sim.state
    while True:
        events = mission.advance(state).events
        for event in events:
            bucket = buckets.setdefault(event.task // BUCKET, {})
            clock = time.thread_time()
            if keeper.observe_event(event):
                bucket.setdefault("learn_ms", []).append(_ms(clock))
                clock = time.thread_time()
                payload = msgspec.msgpack.encode(keeper.model)
                bucket.setdefault("encode_ms", []).append(_ms(clock))
                clock = time.thread_time()
                model = decoder.decode(payload)
                bucket.setdefault("decode_ms", []).append(_ms(clock))
                clock = time.thread_time()
                ModelIndex(model)
                bucket.setdefault("index_ms", []).append(_ms(clock))
                bucket["model_bytes"] = [float(len(payload))]
        if mission.target is None:
            break
        bucket = buckets.setdefault(mission.task // BUCKET, {})
        clock = time.thread_time()
        step = mission.decide(state)
        bucket.setdefault("decide_ms", []).append(_ms(clock))
        assert step.record is not None and step.action is not None
        keeper.observe_record(step.record)
        result = sim.act(parse_action(step.action))
        mission.acted(result.collided)
        state = result.state
    out = []
    for b, figures in sorted(buckets.items()):
        if not figures:  # the mission's end, past the last target
            continue
        row: dict[str, Any] = {"targets": [b * BUCKET + 1, min((b + 1) * BUCKET, count)]}
        for name in ("decide_ms", "learn_ms", "encode_ms", "decode_ms", "index_ms"):
            if figures.get(name):
                row[name] = latency(figures[name])
        row["model_bytes"] = int(figures.get("model_bytes", [0.0])[0])
        out.append(row)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="paper", choices=PROFILES)
    parser.add_argument("--targets", type=int, default=230, help="of paper230, from the first")
    parser.add_argument("--out", default="bench/results/growth.json")
    args = parser.parse_args()
    if not HUNTER.exists():
        print(f"no {HUNTER}: set WHYNAV_SHARED to the shared data folder")
        return 2
    began = time.monotonic()
    rows = tour(args.profile, args.targets)
    print(f"{args.profile}, paper230's first {args.targets} targets, CPU ms (median / p99):")
    for row in rows:
        first, last = row["targets"]
        line = f"  targets {first:3d}-{last:3d}: decide {_pair(row, 'decide_ms')}"
        line += f", learn a target {_pair(row, 'learn_ms')}"
        line += f", decode {_pair(row, 'decode_ms')}, model {row['model_bytes'] / 1e6:.1f} MB"
        print(line)
    write_results(
        args.out,
        {
            "profile": args.profile,
            "targets": args.targets,
            "buckets": rows,
            "wall_s": time.monotonic() - began,
            "loadavg": os.getloadavg(),
            "machine": platform.machine(),
            "python": platform.python_version(),
        },
    )
    return 0


def _pair(row: dict[str, Any], name: str) -> str:
    figures = row.get(name)
    if figures is None:
        return "-"
    return f"{figures['median_ms']:.2f} / {figures['p99_ms']:.2f}"


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: the simulator on hunter-10 (4,881 walls): one 660-beam scan, and one 1.6 m
move with its scan, for each way of casting the laser that was considered; and the simulator
with people (`--people N`, default 261, the largest SemaFORR scenario's count) on a generated
60 x 90 m office: how many times faster than real time its actions go, the robot wandering
among them (moves, turns, waits), every action with its scan and the people detector.

Goals: scan median <= 2 ms, move-and-scan median <= 4 ms; with people >= 10x real time.
Prints median and p99 and writes JSON. Run: `.venv/bin/python -m bench.sim [--world FILE]
[--people N] [--seconds S]`.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import pymunk

from bench.results import latency, write_results
from common.actions import Action
from common.records import Pose
from services.sim.generate import generate_office
from services.sim.laser import Laser, LaserSpec, brute_force_scan
from services.sim.people.walkers import walkers
from services.sim.reachability import free_space
from services.sim.simulator import SimConfig, Simulator
from services.sim.world import ROBOT_RADIUS, World, load_world

HUNTER = Path(__file__).resolve().parents[1].parent / "shared" / "worlds" / "hunter-10.json"


def poses(world: World, count: int, seed: int) -> list[Pose]:
    """Random poses the robot can reach, with random headings."""
    space = free_space(world, ROBOT_RADIUS, resolution=0.1)
    ii, jj = np.nonzero(space.reachable)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(ii), size=count)
    x = space.origin[0] + (jj[pick] + 0.5) * space.resolution
    y = space.origin[1] + (ii[pick] + 0.5) * space.resolution
    theta = rng.uniform(-math.pi, math.pi, size=count)
    return [Pose(float(a), float(b), float(c)) for a, b, c in zip(x, y, theta, strict=True)]


def pymunk_scanner(world: World) -> Callable[[float, float, float], list[float]]:
    """The alternative: one pymunk segment query per beam against the walls."""
    space = pymunk.Space()
    space.add(
        *(pymunk.Segment(space.static_body, (a, b), (c, d), 0.0) for a, b, c, d in world.walls)
    )
    spec = LaserSpec()
    relative = spec.relative_angles()
    everything = pymunk.ShapeFilter()

    def scan(x: float, y: float, theta: float) -> list[float]:
        out = []
        for angle in relative + theta:
            end = (x + spec.range_max * math.cos(angle), y + spec.range_max * math.sin(angle))
            hit = space.segment_query_first((x, y), end, 0.0, everything)
            out.append(spec.range_max if hit is None else hit.alpha * spec.range_max)
        return out

    return scan


def timed(calls: list[Callable[[], object]]) -> dict[str, float]:
    samples = []
    for call in calls:
        start = time.perf_counter_ns()
        call()
        samples.append((time.perf_counter_ns() - start) / 1e6)
    return latency(samples)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=str(HUNTER))
    parser.add_argument("--samples", type=int, default=2000)
    parser.add_argument("--people", type=int, default=261)
    parser.add_argument("--seconds", type=float, default=120.0, help="simulated, among people")
    parser.add_argument("--out", default="bench/results/sim.json")
    args = parser.parse_args()
    world = load_world(args.world)
    print(f"{world.name}: {len(world.walls)} walls; sampling {args.samples} reachable poses ...")
    sample = poses(world, args.samples, seed=1)
    laser = Laser(world.walls)
    laser.scan(world.start.x, world.start.y, 0.0)  # compile (or load the cached kernel)
    results: dict[str, object] = {
        "benchmark": "sim",
        "world": world.name,
        "walls": len(world.walls),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
    }
    results["scan_numba_grid"] = timed([partial(laser.scan, p.x, p.y, p.theta) for p in sample])
    few = sample[: max(20, args.samples // 100)]
    pymunk_scan = pymunk_scanner(world)
    results["scan_pymunk_queries"] = timed([partial(pymunk_scan, p.x, p.y, p.theta) for p in few])
    results["scan_numpy_brute_force"] = timed(
        [partial(brute_force_scan, world.walls, p.x, p.y, p.theta) for p in few[:20]]
    )
    sim = Simulator(world)

    def move(p: Pose) -> None:
        sim.body.place(p)
        sim.act(Action("forward", 4))  # 1.6 m in the paper profile, with its scan

    results["move_1_6m_and_scan"] = timed([partial(move, p) for p in sample])
    for name in (
        "scan_numba_grid",
        "scan_pymunk_queries",
        "scan_numpy_brute_force",
        "move_1_6m_and_scan",
    ):
        r = results[name]
        assert isinstance(r, dict)
        print(
            f"{name:24s} median {r['median_ms']:8.3f} ms   p99 {r['p99_ms']:8.3f} ms   "
            f"({r['samples']} samples)"
        )
    grid = results["scan_numba_grid"]
    assert isinstance(grid, dict)
    for name in ("scan_pymunk_queries", "scan_numpy_brute_force"):
        other = results[name]
        assert isinstance(other, dict)
        print(f"  numba grid is {other['median_ms'] / grid['median_ms']:.0f}x faster than {name}")
    if args.people:
        among = among_people(args.people, args.seconds)
        results["among_people"] = among
        print(
            f"among {args.people} people on {among['world']}: {among['x_real_time']:.1f}x real "
            f"time ({among['actions']} actions, {among['simulated_s']:.0f} simulated s in "
            f"{among['wall_s']:.1f} s, {among['seen_median']:.0f} people seen a scan)"
        )
    print("goals: scan median <= 2 ms, move-and-scan median <= 4 ms; among people >= 10x")
    write_results(args.out, results)
    return 0


def among_people(count: int, seconds: float, seed: int = 1) -> dict[str, object]:
    """The simulator's own pace among `count` walkers: Simulator.act (the crowd stepping,
    the body among people, the laser with people in it and the detector) for `seconds` of
    simulated time, the robot moving on where it can and turning where it cannot."""
    world = generate_office(3, 60, 90)
    sim = Simulator(world, SimConfig(seed=seed), walkers(world, count, seed=seed))
    rng = np.random.default_rng(seed)
    seen = []
    actions = 0
    began = time.perf_counter()
    while sim.time < seconds:
        state = sim.state
        ahead = state.ranges[len(state.ranges) // 2]
        if ahead > 2.0:
            action = Action("forward", 3)
        elif rng.random() < 0.2:
            action = Action("pause")
        else:
            action = Action("left" if rng.random() < 0.5 else "right", 2)
        sim.act(action)
        actions += 1
        seen.append(len(sim.state.people.people) if sim.state.people else 0)
    wall = time.perf_counter() - began
    return {
        "world": world.name,
        "people": count,
        "actions": actions,
        "simulated_s": sim.time,
        "wall_s": wall,
        "x_real_time": sim.time / wall,
        "seen_median": float(np.median(seen)) if seen else 0.0,
    }


if __name__ == "__main__":
    sys.exit(main())

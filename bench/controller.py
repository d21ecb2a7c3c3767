"""Benchmark: one SemaFORR decision cycle without the simulator round trip.

All eleven Advisors on realistic scans: poses along a real run on hunter-10 (so the
Explorer's memory grows as in a run), with a spatial model first learned from the first
40 targets of paper230 (so that its cost is measured at size). Goal: median <= 2 ms.
With a profile that has a tier 2 (`--profile plan`) the robot tours paper230 (the next
target once it is reached, as a mission does), and the decisions that planned are
timed apart from those that only followed: goals, planning median <= 20 ms and p99 <= 50 ms
(Nav2's planner server runs at 20 Hz), the cycle without planning median <= 2 ms. Prints
median, p99 and max and writes JSON. `--world generated:SEED:WxH` tours a generated floor.
Run: `.venv/bin/python -m bench.controller [--profile plan] [--world generated:7:136x96]`.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

from bench.results import latency, write_results
from common.actions import parse_action
from common.heap import keep_start_up
from services.controller.cycle import DecisionCycle
from services.controller.offline import navigate
from services.controller.perception import Scan
from services.controller.profile import PROFILES, load_controller_profile
from services.sim.generate import generate_office
from services.sim.simulator import Simulator
from services.sim.world import World, load_world
from services.spatial_model.keeper import ModelKeeper

REPO = Path(__file__).resolve().parents[1]
HUNTER = Path(os.environ.get("WHYNAV_SHARED", REPO.parent / "shared")) / "worlds" / "hunter-10.json"


def generate(spec: str) -> World:
    """generated:SEED[:WxH] (a varied office floor, default 136 x 96 m)."""
    parts = spec.split(":")
    sizes = [p for p in parts[2:] if "x" in p]
    width, height = (float(v) for v in sizes[0].split("x")) if sizes else (136.0, 96.0)
    return generate_office(int(parts[1]), width, height, tour=200)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--world",
        default=str(HUNTER),
        help="a world file, or generated:SEED:WxH (the tour: paper230, else its default set)",
    )
    parser.add_argument("--decisions", type=int, default=3000)
    parser.add_argument("--profile", default="paper", choices=PROFILES)
    parser.add_argument(
        "--learn",
        type=int,
        default=40,
        metavar="N",
        help="first learn a spatial model from a run over the world's first N targets (0: none)",
    )
    parser.add_argument("--out", default="bench/results/controller.json")
    args = parser.parse_args()
    world = generate(args.world) if args.world.startswith("generated:") else load_world(args.world)
    profile = load_controller_profile(args.profile)
    keeper = ModelKeeper()
    if args.learn:
        name = "paper230" if "paper230" in world.target_sets else "rooms"
        print(f"learning a spatial model over {args.learn} targets of {name} ...", flush=True)
        navigate(
            world, world.targets(name)[: args.learn], args.profile, 1, keeper=keeper, per_leg=True
        )
        m = keeper.model
        print(
            f"  model revision {m.revision}: {len(m.regions)} regions, "
            f"{sum(len(r.exits) for r in m.regions)} exits, "
            f"{sum(len(r.doors) for r in m.regions)} doors, {len(m.trails)} trails"
        )
    sim = Simulator(world)
    cycle = DecisionCycle(profile, seed=1)
    tour_set = "paper230" if "paper230" in world.target_sets else "default"
    tour = world.targets(tour_set) if tour_set in world.target_sets else [(0.0, 0.0)]
    planning = profile.tier2 is not None
    leg = 0
    target = tour[leg]
    samples: dict[str, list[float]] = {
        "cycle": [],
        "victory": [],
        "tier3_move": [],
        "tier3_turn": [],
    }
    if planning:
        samples |= {
            "cycle_without_planning": [],
            "enforcer": [],
            "planning": [],
            "planning_decision_cpu": [],
            "grid_update": [],
        }
    state = sim.state
    keep_start_up()  # as a service does once it is ready (common/shell.py)
    for _ in range(args.decisions):
        scan = Scan.from_state(state)
        if planning and math.dist((scan.x, scan.y), target) < profile.target_radius:
            leg = (leg + 1) % len(tour)
            target = tour[leg]
            cycle.new_target()
        start, cpu = time.perf_counter_ns(), time.thread_time_ns()
        decision = cycle.decide(scan, target, keeper.index)
        elapsed = (time.perf_counter_ns() - start) / 1e6
        cpu_ms = (time.thread_time_ns() - cpu) / 1e6
        samples["cycle"].append(elapsed)
        if decision.tier == "enforcer":
            kind = "enforcer"
        else:
            kind = "victory" if decision.tier == "victory" else f"tier3_{decision.mode}"
        samples[kind].append(elapsed)
        if planning:
            if "planning_ms" in decision.timings:
                samples["planning"].append(decision.timings["planning_ms"])
                # the deciding thread's CPU time in it (what a busy machine's preemption
                # leaves out of the wall-clock figures above)
                samples["planning_decision_cpu"].append(cpu_ms)
            else:
                samples["cycle_without_planning"].append(elapsed)
            samples["grid_update"].append(decision.timings.get("grid_ms", 0.0))
        state = sim.act(parse_action(decision.action)).state
    results: dict[str, object] = {
        "benchmark": "controller",
        "world": world.name,
        "profile": profile.name,
        "advisors": list(profile.commonsense),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "explorer_memory_at_end": len(cycle.visited),
        "model": {
            "revision": keeper.model.revision,
            "regions": len(keeper.model.regions),
            "exits": sum(len(r.exits) for r in keeper.model.regions),
            "trails": len(keeper.model.trails),
        },
    }
    for name, values in samples.items():
        if not values:
            continue
        figures = latency(values)
        results[name] = figures
        print(
            f"{name:22s} median {figures['median_ms']:.3f} ms  p99 {figures['p99_ms']:.3f} ms"
            f"  max {max(values):.1f} ms  ({len(values)} decisions)"
        )
        results[name] = {**figures, "max_ms": max(values)}
    print(
        "goal: one decision cycle median <= 2 ms"
        + (" (without planning); planning median <= 20 ms, p99 <= 50 ms" if planning else "")
    )
    if planning:
        results["targets_reached"] = leg
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())

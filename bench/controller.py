"""Benchmark: one SemaFORR decision cycle without the simulator round trip.

All eleven Advisors on realistic scans: poses along a real run on hunter-10 (so the
Explorer's memory grows as in a run), with a spatial model first learned from the first
40 targets of paper230 (so that its cost is measured at size). Goal: median <= 2 ms.
Prints median and p99 and writes JSON. Run: `.venv/bin/python -m bench.controller`.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

from bench.results import latency, write_results
from common.actions import parse_action
from services.controller.cycle import DecisionCycle
from services.controller.offline import navigate
from services.controller.perception import Scan
from services.controller.profile import PROFILES, load_controller_profile
from services.sim.simulator import Simulator
from services.sim.world import load_world
from services.spatial_model.keeper import ModelKeeper

HUNTER = Path(__file__).resolve().parents[1].parent / "shared" / "worlds" / "hunter-10.json"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default=str(HUNTER))
    parser.add_argument("--decisions", type=int, default=3000)
    parser.add_argument("--profile", default="paper", choices=PROFILES)
    parser.add_argument(
        "--learn", type=int, default=40, metavar="N",
        help="first learn a spatial model from a run over the world's first N targets (0: none)",
    )  # fmt: skip
    parser.add_argument("--out", default="bench/results/controller.json")
    args = parser.parse_args()
    world = load_world(args.world)
    profile = load_controller_profile(args.profile)
    keeper = ModelKeeper()
    if args.learn:
        name = "paper230" if "paper230" in world.target_sets else "default"
        print(f"learning a spatial model over {args.learn} targets of {name} ...", flush=True)
        navigate(world, world.targets(name)[: args.learn], args.profile, 1, keeper=keeper,
                 per_leg=True)  # fmt: skip
        m = keeper.model
        print(f"  model revision {m.revision}: {len(m.regions)} regions, "
              f"{sum(len(r.exits) for r in m.regions)} exits, "
              f"{sum(len(r.doors) for r in m.regions)} doors, {len(m.trails)} trails")  # fmt: skip
    sim = Simulator(world)
    cycle = DecisionCycle(profile, seed=1)
    target = world.targets("paper230")[0] if "paper230" in world.target_sets else (0.0, 0.0)
    samples: dict[str, list[float]] = {"cycle": [], "victory": [], "tier3_move": [],
                                       "tier3_turn": []}  # fmt: skip
    state = sim.state
    for _ in range(args.decisions):
        scan = Scan.from_state(state)
        start = time.perf_counter_ns()
        decision = cycle.decide(scan, target, keeper.index)
        elapsed = (time.perf_counter_ns() - start) / 1e6
        samples["cycle"].append(elapsed)
        kind = "victory" if decision.tier == "victory" else f"tier3_{decision.mode}"
        samples[kind].append(elapsed)
        state = sim.act(parse_action(decision.action)).state
    results: dict[str, object] = {
        "benchmark": "controller", "world": world.name, "profile": profile.name,
        "advisors": list(profile.commonsense), "python": platform.python_version(),
        "cpus": os.cpu_count(), "explorer_memory_at_end": len(cycle.visited),
        "model": {"revision": keeper.model.revision, "regions": len(keeper.model.regions),
                  "exits": sum(len(r.exits) for r in keeper.model.regions),
                  "trails": len(keeper.model.trails)},
    }  # fmt: skip
    for name, values in samples.items():
        if not values:
            continue
        figures = latency(values)
        results[name] = figures
        print(f"{name:11s} median {figures['median_ms']:.3f} ms  p99 {figures['p99_ms']:.3f} ms  "
              f"({len(values)} decisions)")  # fmt: skip
    print("goal: one decision cycle median <= 2 ms")
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())

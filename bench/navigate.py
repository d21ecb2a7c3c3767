"""Benchmark: controller and simulator in one process (no Zenoh) over a world's targets.

Prints targets reached and decisions per target, per controller profile, and writes
JSON. Run: `.venv/bin/python bench/navigate.py --world office --profiles paper spec`.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from common.actions import parse_action
from common.records import Pose, SensorState
from common.validation import RecordError
from services.controller.cycle import DecisionCycle
from services.controller.mission import Mission
from services.controller.profile import PROFILES, load_controller_profile, tuned
from services.sim.generate import generate_office
from services.sim.simulator import SimConfig, Simulator
from services.sim.world import World, load_world
from services.spatial_model.keeper import ModelKeeper


@dataclass
class Outcome:
    reached: int
    total: int
    decisions: list[int]
    collisions: int
    wall_s: float


def navigate(world: World, targets: list[tuple[float, float]], profile_name: str, seed: int,
             limit: int | None = None, progress: bool = False, spatial: bool = True,
             keeper: ModelKeeper | None = None, per_leg: bool = False) -> Outcome:  # fmt: skip
    """One run; with `spatial`, a ModelKeeper learns after every reached target (pass one
    in to carry a learned model from an earlier pass). With `per_leg`, a robot that gave
    up on a target is put next to it before the next one, so that one trap does not cost
    every later target too (semaforr.md §9)."""
    profile = load_controller_profile(profile_name)
    if limit is not None:
        profile = tuned(profile, decision_limit=limit)
    if not spatial:
        profile = tuned(profile, spatial=())
    keeper = keeper if keeper is not None else ModelKeeper()
    sim = Simulator(world, SimConfig(profile="paper" if profile.actions.profile == "paper"
                                     else profile.actions.profile, seed=seed))  # fmt: skip
    mission = Mission(targets, DecisionCycle(profile, seed=seed),
                      model=lambda: (keeper.index, keeper.model.revision))  # fmt: skip
    state = sim.state
    collisions = 0
    began = time.perf_counter()
    per_task: list[int] = []
    while True:
        step = mission.step(state)
        for event in step.events:
            if spatial:
                keeper.observe_event(event)
            if per_leg and event.kind == "abandoned" and event.target is not None:
                state = _place_near(sim, event.target)
            if event.kind in ("reached", "abandoned"):
                per_task.append(event.decisions)
                if progress:
                    done = len(per_task)
                    print(f"  [{done}/{len(targets)}] {event.kind} after {event.decisions} "
                          f"decisions", file=sys.stderr, flush=True)  # fmt: skip
        if step.done:
            break
        assert step.action is not None and step.record is not None
        if spatial:
            keeper.observe_record(step.record)
        result = sim.act(parse_action(step.action))
        collisions += result.collided
        state = result.state
    reached = mission.outcomes.count("reached")
    return Outcome(reached, len(targets), per_task, collisions, time.perf_counter() - began)


def _place_near(sim: Simulator, target: tuple[float, float]) -> SensorState:
    """The robot at the target, or the nearest free pose around it."""
    for radius in (0.0, 0.3, 0.5, 0.7, 0.9):
        for k in range(12 if radius else 1):
            angle = k * math.tau / 12
            pose = Pose(
                target[0] + radius * math.cos(angle), target[1] + radius * math.sin(angle), 0.0
            )
            try:
                return sim.reset(pose)
            except RecordError:
                continue
    return sim.state


def worlds(names: list[str]) -> list[tuple[str, World, list[tuple[float, float]]]]:
    out = []
    for name in names:
        if name.startswith("generated:"):
            seed = int(name.split(":", 1)[1])
            world = generate_office(seed, 60, 90)
            out.append((name, world, world.targets("default")))
        elif name.startswith("hunter"):
            count = int(name.split(":", 1)[1]) if ":" in name else 40
            world = load_world(Path(__file__).resolve().parents[1].parent / "shared" / "worlds"
                               / "hunter-10.json")  # fmt: skip
            out.append((name, world, world.targets("paper230")[:count]))
        else:
            world = load_world(name)
            out.append((name, world, world.targets("default")))
    return out


def _row(label: str, profile: str, run: int, args: argparse.Namespace, world: World,
         targets: list[tuple[float, float]], keeper: ModelKeeper) -> dict[str, object]:  # fmt: skip
    o = navigate(world, targets, profile, args.seed, args.limit, args.progress,
                 spatial=not args.no_spatial, keeper=keeper, per_leg=args.per_leg)  # fmt: skip
    decisions = sum(o.decisions)
    return {
        "world": label, "profile": profile, "pass": run, "spatial": not args.no_spatial,
        "per_leg": args.per_leg,
        "seed": args.seed, "reached": o.reached, "targets": o.total, "decisions": decisions,
        "decisions_per_target": decisions / max(1, len(o.decisions)),
        "median_decisions_per_target": statistics.median(o.decisions or [0]),
        "collisions": o.collisions, "wall_s": o.wall_s,
        "decisions_per_s": decisions / o.wall_s if o.wall_s else 0.0,
    }  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", nargs="+", default=["office"],
                        help="world files or names, generated:SEED, hunter[:N]")  # fmt: skip
    parser.add_argument("--profiles", nargs="+", default=list(PROFILES[:2]), choices=PROFILES)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--limit", type=int, help="decision limit per target")
    parser.add_argument("--progress", action="store_true")
    parser.add_argument("--no-spatial", action="store_true", help="commonsense Advisors only")
    parser.add_argument(
        "--per-leg", action="store_true", help="after giving up on a target, restart beside it"
    )
    parser.add_argument(
        "--passes", type=int, default=1, help="run the targets N times, keeping the learned model"
    )
    parser.add_argument("--out", default="bench/results/navigate.json")
    args = parser.parse_args()
    results = []
    for label, world, targets in worlds(args.world):
        for profile in args.profiles:
            keeper = ModelKeeper()
            for run in range(1, args.passes + 1):
                row = _row(label, profile, run, args, world, targets, keeper)
                results.append(row)
                print(
                    f"{label:16s} {profile:6s} pass {run} reached {row['reached']:3d}/"
                    f"{row['targets']:<3d} decisions/target {row['decisions_per_target']:7.1f} "
                    f"(median {row['median_decisions_per_target']:.0f}) "
                    f"collisions {row['collisions']:4d} {row['decisions_per_s']:6.0f} decisions/s",
                    flush=True,
                )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

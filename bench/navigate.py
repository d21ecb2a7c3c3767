"""Benchmark: controller and simulator in one process (no Zenoh) over a world's targets.

Prints targets reached and decisions per target, per controller profile, and writes
JSON. Run: `.venv/bin/python -m bench.navigate --world office --profiles paper spec`.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

from bench.results import write_results
from services.controller.offline import navigate
from services.controller.profile import PROFILES
from services.sim.generate import generate_office
from services.sim.world import World, load_world
from services.spatial_model.keeper import ModelKeeper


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
                 spatial=not args.no_spatial, keeper=keeper, per_leg=args.per_leg,
                 run=f"pass-{run}")  # fmt: skip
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
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())

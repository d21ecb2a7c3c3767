"""Benchmark: controller and simulator in one process (no Zenoh) over a world's targets.

Prints targets reached and decisions per target, per controller profile, and writes
JSON; for a profile with a tier 2 (`plan`) also the path length against the shortest
(median), the planning time and the decision cycle without planning (median, p99), and
why plans were made. Run: `.venv/bin/python -m bench.navigate --world office --profiles
paper plan`. Worlds: a file or shipped name, `generated:SEED[:WxH][:plain]` (default 60x90, varied),
`hunter[:N][:shuffle=SEED]` (hunter-10's paper230, the first N, optionally shuffled).
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
from pathlib import Path

import numpy as np

from bench.results import latency, write_results
from services.controller.offline import navigate, path_ratios
from services.controller.profile import PROFILES, load_controller_profile
from services.sim.generate import Style, generate_office
from services.sim.world import World, load_world
from services.spatial_model.keeper import ModelKeeper

SHARED = Path(
    os.environ.get("WHYNAV_SHARED", Path(__file__).resolve().parents[1].parent / "shared")
)
HUNTER = SHARED / "worlds" / "hunter-10.json"


def worlds(names: list[str]) -> list[tuple[str, World, list[tuple[float, float]]]]:
    out = []
    for name in names:
        if name.startswith("generated:"):
            parts = name.split(":")
            sizes = [p for p in parts[2:] if "x" in p]
            width, height = (float(v) for v in sizes[0].split("x")) if sizes else (60, 90)
            style: Style = "plain" if "plain" in parts else "varied"
            world = generate_office(int(parts[1]), width, height, style=style)
            out.append((name, world, world.targets("default")))
        elif name.startswith("hunter"):
            parts = name.split(":")[1:]
            world = load_world(HUNTER)
            targets = world.targets("paper230")
            shuffle = [p for p in parts if p.startswith("shuffle=")]
            if shuffle:
                random.Random(int(shuffle[0].split("=")[1])).shuffle(targets)
            counts = [int(p) for p in parts if p.isdigit()]
            out.append((name, world, targets[: counts[0]] if counts else targets[:40]))
        else:
            world = load_world(name)
            out.append((name, world, world.targets("default")))
    return out


def _row(
    label: str,
    profile: str,
    run: int,
    args: argparse.Namespace,
    world: World,
    targets: list[tuple[float, float]],
    keeper: ModelKeeper,
) -> dict[str, object]:
    o = navigate(
        world,
        targets,
        profile,
        args.seed,
        args.limit,
        args.progress,
        spatial=not args.no_spatial,
        keeper=keeper,
        per_leg=args.per_leg,
        run=f"pass-{run}",
        true_walls=args.true_walls,
        tier2=args.tier2,
    )
    decisions = sum(o.decisions)
    row: dict[str, object] = {
        "world": label,
        "profile": profile,
        "pass": run,
        "spatial": not args.no_spatial,
        "per_leg": args.per_leg,
        "true_walls": args.true_walls,
        "tier2": args.tier2,
        "seed": args.seed,
        "reached": o.reached,
        "targets": o.total,
        "decisions": decisions,
        "decisions_per_target": decisions / max(1, len(o.decisions)),
        "median_decisions_per_target": statistics.median(o.decisions or [0]),
        "collisions": o.collisions,
        "wall_s": o.wall_s,
        "decisions_per_s": decisions / o.wall_s if o.wall_s else 0.0,
        "tiers": dict(o.tiers),
    }
    if args.ratios or o.planning_ms:
        reach = load_controller_profile(profile).target_radius
        ratios = path_ratios(world, o, targets, reach)
        row["path_ratio_median"] = float(np.median(ratios)) if ratios else None
        row["path_ratio_p90"] = float(np.percentile(ratios, 90)) if ratios else None
    if o.planning_ms:
        row["planning"] = latency(o.planning_ms)
        row["planning_by_reason"] = {k: latency(v) for k, v in o.planning_by_reason.items()}
        row["cycle_without_planning"] = latency(o.cycle_ms)
        row["replans"] = dict(o.replans)
        row["failed"] = [i for i, k in enumerate(o.outcomes) if k != "reached"]
    return row


def _print_tier2(row: dict[str, object]) -> None:
    if row.get("path_ratio_median") is not None:
        print(
            f"{'':16s} path / shortest (any-angle, to the target radius): median "
            f"{row['path_ratio_median']:.2f}, p90 {row['path_ratio_p90']:.2f}"
        )
    planning, cycle = row.get("planning"), row.get("cycle_without_planning")
    if isinstance(planning, dict) and isinstance(cycle, dict):
        print(
            f"{'':16s} planning: median {planning['median_ms']:.1f} ms, p99 "
            f"{planning['p99_ms']:.1f} ms ({planning['samples']} plans; "
            f"{row['replans']}); cycle without planning: median {cycle['median_ms']:.2f} ms, "
            f"p99 {cycle['p99_ms']:.2f} ms; not reached: {row['failed']}",
            flush=True,
        )
        by = row.get("planning_by_reason")
        if isinstance(by, dict):
            print(
                f"{'':16s} planning by reason: "
                + "; ".join(
                    f"{k} median {v['median_ms']:.1f} p99 {v['p99_ms']:.1f} ms"
                    for k, v in by.items()
                )
            )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--world",
        nargs="+",
        default=["office"],
        help="world files or names, generated:SEED, hunter[:N]",
    )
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
    parser.add_argument(
        "--true-walls",
        action="store_true",
        help="tier 2 plans over the world's true walls (upper bound)",
    )
    parser.add_argument(
        "--ratios",
        action="store_true",
        help="path length against the shortest for profiles without a tier 2 too",
    )
    parser.add_argument(
        "--tier2",
        nargs="*",
        default=[],
        metavar="TABLE.KEY=VALUE",
        help="override [tier2] parameters, e.g. grid.cell=0.15",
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
                _print_tier2(row)
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())

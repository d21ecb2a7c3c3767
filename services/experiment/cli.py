"""`whynav experiment`: the paper's evaluation on a world file (issue 7)."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from common.exit_codes import INTERRUPTED
from common.occupancy import OCCUPANCY_FILE, load_occupancy
from services.controller.profile import PROFILES as CONTROLLER_PROFILES
from services.controller.profile import load_controller_profile
from services.experiment.collect import collect
from services.experiment.people import people_measures
from services.experiment.report import navigation, plot_histograms, plot_paths, report_md, versions
from services.ops.deploy import interrupt_on_sigterm
from services.ops.stack import StackError, StackOptions, free_port
from services.sim.people.track_log import TRACKS_FILE
from services.sim.plot import plot_paths_over_heat
from services.sim.world import WorldError, load_world, shipped_world_path
from services.spatial_model import store
from services.spatial_model.crowd_feed import load_crowd_model
from services.spatial_model.plot import plot_model, plot_occupancy
from services.why.profile import PROFILES as WHY_PROFILES


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", required=True, help="world file or shipped name")
    parser.add_argument("--targets", default="default", help="target set of the world")
    parser.add_argument("--out", required=True, help="folder for report.json, report.md, plots")
    parser.add_argument("--seed", type=int, default=1, help="the controller's tie-breaking seed")
    parser.add_argument(
        "--profile", default="paper", choices=CONTROLLER_PROFILES, help="controller profile"
    )
    parser.add_argument(
        "--why-profile",
        default="paper",
        choices=WHY_PROFILES,
        help="how the explanations are worded",
    )
    parser.add_argument("--first", type=int, metavar="N", help="only the first N targets")
    parser.add_argument(
        "--timeout", type=float, default=7200.0, metavar="S", help="give up after S seconds"
    )


def main(args: argparse.Namespace) -> int:
    command = "whynav experiment " + shlex.join(sys.argv[2:] if len(sys.argv) > 2 else [])
    try:
        world = load_world(args.world)
        targets = world.targets(args.targets)
    except WorldError as e:
        print(f"whynav experiment: {e}", file=sys.stderr)
        return e.code
    path = Path(args.world)
    world_file = str(path.resolve()) if path.exists() else str(shipped_world_path(args.world))
    total = min(len(targets), args.first) if args.first else len(targets)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    options = StackOptions(
        port=free_port(),
        world=world_file,
        targets=args.targets,
        robot="experiment",
        seed=args.seed,
        first=args.first,
        profile=args.profile,
        why_profile=args.why_profile,
    )
    print(
        f"{world.name}: {total} targets of {args.targets}; starting the system ...",
        file=sys.stderr,
        flush=True,
    )
    interrupt_on_sigterm()
    try:
        run = collect(options, total, out / "stack", args.timeout)
    except StackError as e:
        print(f"whynav experiment: {e}", file=sys.stderr)
        return e.code
    except KeyboardInterrupt:
        print("\nwhynav experiment: interrupted; everything was stopped", file=sys.stderr)
        return INTERRUPTED
    reach = load_controller_profile(args.profile).target_radius
    nav = navigation(world, run.legs, reach)
    assert run.stack is not None
    people = people_measures(world, run.events, run.stack / "sim" / TRACKS_FILE)
    if people is not None:
        for row, leg in zip(nav["legs"], people.legs, strict=False):
            row["social"] = leg
    report = {
        "targets": nav["targets"],
        **run.aggregate.report(),
        "wall_s": run.wall_s,
        "world": world.name,
        "target_set": args.targets,
        "seed": args.seed,
        "profile": args.profile,
        "why_profile": args.why_profile,
        "decisions_per_target": nav["decisions_per_target"],
        "path_ratio_median": nav["path_ratio_median"],
        "path_ratio_p90": nav["path_ratio_p90"],
        "explained": run.explained,
        "versions": versions(),
        **({"social": people.run, "people": people.count} if people is not None else {}),
        "legs": nav["legs"],
    }
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (out / "report.md").write_text(report_md(report, command))
    plot_paths(world, run.legs, out / "paths.png")
    if people is not None:
        plot_paths_over_heat(
            world,
            people.heat,
            people.cell,
            {args.profile: [leg.path for leg in run.legs]},
            out / "paths_people.png",
            f"{world.name}: the robot's paths ({args.profile}) over where people walked",
        )
    plot_histograms(run, out / "statistics.png")
    assert run.stack is not None
    model, _ = store.load(run.stack / "model")
    grid_file = run.stack / "controller" / OCCUPANCY_FILE
    grid = load_occupancy(grid_file) if grid_file.exists() else None
    plot_model(world, model, out / "spatial_model.png", grid, load_crowd_model(run.stack / "model"))
    if grid is not None:
        plot_occupancy(world, grid, out / "occupancy.png")
    t = report["targets"]
    print(
        f"{t['reached']}/{t['total']} targets reached, {report['decisions']['total']} "
        f"decisions, explained in {report['explain_ms']['all']:.3f} ms on average, "
        f"readability {report['readability']['overall']['all']:.2f}, {run.wall_s:.0f} s; "
        f"report in {out}"
    )
    return 0

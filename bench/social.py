"""Benchmark: the `social` profile against `plan` among people, in one process (no Zenoh), on
the two shared Menge crowd scenarios (openOfficeFlow, 90 people; openOffice-random with 30
and with 60) and on generated floors with walkers: the same targets, the same seed, the same
crowd. Per run and per leg, under "social", the measures HuNavSim and SocNavBench use
(services/sim/people/social_runs.py), with targets reached; and whether CUSUM notices a
crowd that moved, and after how many observations.

Goals (issue 25), social against plan: >= 95% of targets reached, 0 robot-on-person
collisions and 0 wall contacts, at least 30% less time with someone in personal space, path
at most 10% longer (summed over the legs both reached).

Writes JSON, report.md and a plot per scenario of the paths over a heat map of where people
walked. The shared scenarios are read from ../shared (or $WHYNAV_SHARED) and imported into
a temporary folder; a missing one is skipped, named.
Each scenario runs with every seed (default 1, 2 and 3) and is summed up over them
(bench/social_summary.py). Long: run it niced, in the background; `--only` and `--targets`
make it shorter.
Run: `.venv/bin/python -m bench.social [--targets N] [--seeds 1 2 3] [--only NAME ...]`.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.results import write_results
from bench.social_summary import GOALS, compare, over_seeds, seed_goals
from common.records import Pose
from services.controller.offline import SocialRun, navigate_among_people
from services.sim.body import Body
from services.sim.generate import generate_office
from services.sim.laser import Laser, LaserSpec
from services.sim.menge import import_menge
from services.sim.menge_folder import read_menge_folder
from services.sim.people.menge_import import import_people, read_people_folder
from services.sim.people.session import PeopleOnFloor
from services.sim.people.social_runs import SOCIAL_NAMES, heat, legs_social, social
from services.sim.people.spec import (
    Choice,
    GoalSelector,
    GoalSet,
    PeopleSpec,
    Person,
    PointGoal,
    State,
    Timer,
    Transition,
)
from services.sim.people.walkers import walkers
from services.sim.plot import plot_paths_over_heat
from services.sim.world import World, check_world
from services.spatial_model.crowd import CrowdKeeper

SHARED = Path(
    os.environ.get("WHYNAV_SHARED", Path(__file__).resolve().parents[1].parent / "shared")
)
PROFILES = ("plan", "social")
HEAT_CELL = 0.5
Scenario = tuple[str, World, PeopleSpec | None, list[tuple[float, float]]]


def menge(folder: Path, scene: str | None, name: str) -> tuple[World, PeopleSpec] | None:
    if not folder.is_dir():
        print(f"skipping {name}: needs {folder} (the team's shared folder)", file=sys.stderr)
        return None
    sources = read_menge_folder(folder, scene)
    world = import_menge(sources, name, f"bench.social: {folder}", []).world
    people = import_people(read_people_folder(folder, scene), world).spec
    return world, people


def scenarios(targets: int, only: list[str] | None) -> list[Scenario]:
    out: list[Scenario] = []
    shared = SHARED / "menge"
    found = [
        ("openOfficeFlow", shared / "openOfficeFlow", None),
        ("openOffice-random-30", shared / "openOffice-random", "openOffice30S.xml"),
        ("openOffice-random-60", shared / "openOffice-random", "openOffice90S.xml"),
    ]
    for name, folder, scene in found:
        if only and name not in only:
            continue
        got = menge(folder, scene, name)
        if got is not None:
            world, people = got
            # A scenario with fewer targets than asked for tours them again.
            listed = world.targets("all")
            out.append((name, world, people, (listed * targets)[:targets]))
    for seed, (w, h), n in ((3, (40.0, 30.0), 30), (5, (60.0, 40.0), 60)):
        name = f"generated-{seed}-{w:g}x{h:g}-{n}"
        if only and name not in only:
            continue
        world = generate_office(seed, w, h)
        out.append((name, world, walkers(world, n, seed=seed), world.targets("default")[:targets]))
    return out


def measure(run: SocialRun, world: World) -> dict[str, Any]:
    per_leg = legs_social(run.samples, run.legs, world.walls)
    legs = [
        {
            "task": leg.task,
            "target": list(leg.target),
            "outcome": leg.outcome,
            "social": m,
        }
        for leg, m in zip(run.legs, per_leg, strict=True)
    ]
    return {
        "reached": run.reached,
        "total": run.total,
        "reached_pct": 100.0 * run.reached / max(1, run.total),
        "decisions": run.decisions,
        "tiers": dict(run.tiers),
        "wall_s": run.wall_s,
        "simulated_s": run.samples[-1].time if run.samples else 0.0,
        "social": social(run.samples, world.walls),
        "legs": legs,
    }


def cusum_moved_crowd(seed: int = 1) -> dict[str, Any]:
    """Twelve people stand in the east end of a 30 x 10 m hall for 40 s, then walk to the
    west end and stay there; the robot stands in the middle looking west, its CUSUM crowd
    model learning from its detector once a second. How many observations after the people
    arrived (all of them west of x = 6 m) before the model notices the change in the west
    cells (a change counted there, and a density of at least half what stands there), against
    plain counts."""
    walls = [(0, 0, 30, 0), (30, 0, 30, 10), (30, 10, 0, 10), (0, 10, 0, 0)]
    world = check_world(
        World(
            "hall",
            "bench.social",
            (0.0, 0.0, 30.0, 10.0),
            np.asarray(walls, dtype=np.float64),
            Pose(15.0, 5.0, math.pi),
            {},
        ).to_file()
    )
    east = [(x, y) for x in (25.0, 26.5, 28.0) for y in (2.5, 4.0, 6.0, 7.5)]
    west = [(x, y) for x in (2.0, 3.5, 5.0) for y in (2.5, 4.0, 6.0, 7.5)]
    goal_sets = [GoalSet(id=k, goals=[PointGoal(id=0, x=x, y=y)]) for k, (x, y) in enumerate(west)]
    states = [State(name="wait", selector=GoalSelector(kind="identity"), walk="stand")]
    transitions = []
    for k in range(len(west)):
        states.append(
            State(name=f"go{k}", selector=GoalSelector(kind="explicit", goal_set=k, goal=0))
        )
    people = []
    for k, (x, y) in enumerate(east):
        people.append(
            Person(x=x, y=y, radius=0.25, pref_speed=1.2, max_speed=1.8, state=f"wait{k}")
        )
        states.append(State(name=f"wait{k}", selector=GoalSelector(kind="identity"), walk="stand"))
        transitions.append(
            Transition(
                source=f"wait{k}",
                condition=Timer(min=40.0, max=40.0, per_agent=False),
                to=[Choice(state=f"go{k}")],
            )
        )
    spec = PeopleSpec(people=people, goal_sets=goal_sets, states=states, transitions=transitions)
    body = Body(world.walls, 0.2794)
    body.place(world.start)
    floor = PeopleOnFloor(world, spec, body, seed=seed)
    laser, geometry = Laser(world.walls), LaserSpec().geometry
    keepers = {"cusum": CrowdKeeper("cusum", seed), "counts": CrowdKeeper("counts", seed)}
    found: dict[str, int | None] = dict.fromkeys(keepers)
    arrived: float | None = None
    # Per observation after the arrival: the model's density over the west cells, whether a
    # change was found there, and how many people the detector saw in them (the new rate).
    history: dict[str, list[tuple[float, bool]]] = {name: [] for name in keepers}
    seen_west: list[int] = []
    counted: dict[str, int] = dict.fromkeys(keepers, 0)
    for _ in range(int(160 / body.time_step)):
        floor.pause(body, body.time_step)
        pose = body.pose
        ranges, seen = floor.see(pose, laser.scan(pose.x, pose.y, pose.theta), geometry)
        here = floor.crowd.positions
        if arrived is None and np.all(here[:, 0] < 6.0):
            arrived = seen.time
        for name, keeper in keepers.items():
            model = keeper.observe(seen, pose, ranges, geometry)
            if model is None or arrived is None or model.observations == counted[name]:
                continue
            counted[name] = model.observations
            cells = {model.cell_index(x, y) for x, y in west} - {None}
            density = sum(model.density[c] for c in cells if c is not None)
            changed = any(model.changes[c] > 0 for c in cells if c is not None)
            history[name].append((density, changed))
            if name == "cusum":
                seen_west.append(sum(1 for q in seen.people if q.x < 6.5))
    rate = float(np.mean(seen_west)) if seen_west else 0.0
    for name, rows in history.items():
        for k, (density, changed) in enumerate(rows):
            if density >= 0.5 * rate and (changed or name != "cusum"):
                found[name] = k + 1
                break
    observations_after = len(history["cusum"])
    return {
        "people": len(people),
        "arrived_s": arrived,
        "seen_there_per_look": rate,
        "observations_to_notice": found,
        "observed_after_arrival": observations_after,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=12, help="targets per scenario")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--only", nargs="*", help="scenario names to run")
    parser.add_argument("--out", default="bench/results/social")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, Any] = {
        "benchmark": "social",
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "goals": GOALS,
        "seeds": args.seeds,
        "targets": args.targets,
        "scenarios": {},
    }
    with tempfile.TemporaryDirectory():
        chosen = scenarios(args.targets, args.only)
    for name, world, people, targets in chosen:
        count = len(people.people) if people else 0
        print(f"{name}: {count} people, {len(targets)} targets", flush=True)
        entry: dict[str, Any] = {"people": count, "targets": len(targets), "runs": {}}
        for seed in args.seeds:
            runs: dict[str, Any] = {}
            paths: dict[str, list[list[tuple[float, float]]]] = {}
            grid = None
            for profile in PROFILES:
                began = time.perf_counter()
                run = navigate_among_people(world, people, targets, profile, seed)
                m = measure(run, world)
                runs[profile] = m
                paths[profile] = run.paths
                if grid is None:
                    grid = heat(run.samples, world.bounds, HEAT_CELL)
                s = m["social"] or {}
                personal = s.get("personal_space_time_pct") or 0.0
                intimate = s.get("intimate_space_time_pct") or 0.0
                print(
                    f"  seed {seed} {profile:6s}: {m['reached']}/{m['total']} reached, "
                    f"robot-on-person {s.get('collisions_robot_on_person')}, "
                    f"person-on-robot {s.get('collisions_person_on_robot')}, walls "
                    f"{s.get('collisions_wall')}, personal {personal:.1f}%, intimate "
                    f"{intimate:.1f}%, path {s.get('path_length_m', 0):.0f} m, "
                    f"{m['simulated_s']:.0f} s simulated ({time.perf_counter() - began:.0f} s)",
                    flush=True,
                )
            vs = compare(runs["plan"], runs["social"])
            met = seed_goals(runs["social"], vs)
            print(f"  social vs plan: {vs}; goals {met}", flush=True)
            entry["runs"][str(seed)] = {**runs, "social_vs_plan": vs, "goals_met": met}
            if grid is not None:
                plot_paths_over_heat(
                    world,
                    grid,
                    HEAT_CELL,
                    paths,
                    out / f"{name}-seed{seed}.png",
                    f"{name} (seed {seed}): plan (blue) and social (green) over where people "
                    "walked",
                )
        pairs = [(r["plan"], r["social"]) for r in entry["runs"].values()]
        entry["over_seeds"] = over_seeds(pairs)
        print(
            f"  over seeds {args.seeds}: {entry['over_seeds']['social_vs_plan_pooled']}; "
            f"goals {entry['over_seeds']['goals_met']}",
            flush=True,
        )
        results["scenarios"][name] = entry
        write_results(out / "social.json", results)  # a long run keeps what it has so far
    print("CUSUM and a crowd that moved ...", flush=True)
    results["cusum_moved_crowd"] = cusum_moved_crowd()
    print(f"  {results['cusum_moved_crowd']}", flush=True)
    write_results(out / "social.json", results)
    (out / "report.md").write_text(report_md(results))
    print(f"wrote {out / 'report.md'}")
    return 0


def _f(value: Any, fmt: str = ".1f") -> str:
    return "-" if value is None else format(value, fmt)


def _by(pct: float | None, up: str, down: str) -> str:
    """A change in words: "12.5% less", never "-12.5% more"."""
    if pct is None:
        return "-"
    return f"{abs(pct):.1f}% {up if pct >= 0 else down}"


def _observations(count: int | None, watched: int) -> str:
    return f"after {count} observations" if count is not None else f"not within {watched}"


def over_seeds_md(results: dict[str, Any]) -> list[str]:
    """The table of each scenario over its seeds (collisions summed, medians otherwise) and
    the goals judged on the pooled figures."""
    seeds = ", ".join(str(k) for k in results.get("seeds", []))
    lines = [
        f"## Over the seeds ({seeds})",
        "",
        "Targets reached and collisions summed over the seeds; the other measures are medians "
        "of the seeds' runs. Social against plan pooled: personal-space time as the mean over "
        "the seeds of each profile's share, paths summed over every leg both reached.",
        "",
        "| scenario | profile | reached | robot-on-person | walls | min dist (m) | intimate % | "
        "personal % | not moving % | path (m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    goals: list[str] = []
    for name, entry in results["scenarios"].items():
        agg = entry.get("over_seeds")
        if agg is None:
            continue
        for profile in PROFILES:
            a = agg[profile]
            lines.append(
                f"| {name} | {profile} | {a['reached']}/{a['total']} | "
                f"{a['collisions_robot_on_person']} | {a['collisions_wall']} | "
                f"{_f(a['min_distance_to_person_m_median'], '.2f')} | "
                f"{_f(a['intimate_space_time_pct_median'])} | "
                f"{_f(a['personal_space_time_pct_median'])} | "
                f"{_f(a['time_not_moving_pct_median'])} | {_f(a['path_length_m_median'], '.0f')} |"
            )
        pooled, median = agg["social_vs_plan_pooled"], agg["social_vs_plan_median"]
        goals.append(
            f"- **{name}**: personal-space time "
            f"{_by(pooled['personal_space_reduction_pct'], 'less', 'more')} than plan (seeds' "
            f"median {_by(median['personal_space_reduction_pct'], 'less', 'more')}), intimate "
            f"{_by(pooled['intimate_space_reduction_pct'], 'less', 'more')}; paths "
            f"{_by(pooled['path_longer_pct'], 'longer', 'shorter')} over "
            f"{pooled['legs_both_reached']} legs (median "
            f"{_by(median['path_longer_pct'], 'longer', 'shorter')}); reached "
            f"{_f(agg['social']['reached_pct'])}%. Goals: "
            + ", ".join(
                f"{k} {'met' if v else 'missed' if v is False else 'n/a'}"
                for k, v in agg["goals_met"].items()
            )
            + "."
        )
    return [*lines, "", *goals]


def report_md(results: dict[str, Any]) -> str:
    lines = [
        "# social against plan among people (bench/social.py)",
        "",
        "Same targets, seed and crowd for both profiles; in-process (no Zenoh). Measures as "
        "HuNavSim and SocNavBench define them (docs/people.md).",
        "",
        "| scenario | seed | profile | reached | robot-on-person | person-on-robot | walls | "
        "min dist (m) | intimate % | personal % | social % | not moving % | path (m) | "
        "irregularity (rad/m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    words: list[str] = []
    for name, entry in results["scenarios"].items():
        for seed, runs in entry["runs"].items():
            for profile in PROFILES:
                m = runs[profile]
                s = m["social"] or dict.fromkeys(SOCIAL_NAMES)
                lines.append(
                    f"| {name} | {seed} | {profile} | {m['reached']}/{m['total']} | "
                    f"{s['collisions_robot_on_person']} | {s['collisions_person_on_robot']} | "
                    f"{s['collisions_wall']} | {_f(s['min_distance_to_person_m'], '.2f')} | "
                    f"{_f(s['intimate_space_time_pct'])} | {_f(s['personal_space_time_pct'])} | "
                    f"{_f(s['social_space_time_pct'])} | {_f(s['time_not_moving_pct'])} | "
                    f"{_f(s['path_length_m'], '.0f')} | "
                    f"{_f(s['path_irregularity_rad_per_m'], '.2f')} |"
                )
            vs, met = runs["social_vs_plan"], runs["goals_met"]
            soc = runs["social"]["social"] or {}
            words.append(
                f"- **{name}** ({entry['people']} people, seed {seed}): social reached "
                f"{runs['social']['reached']} of {runs['social']['total']} targets (plan "
                f"{runs['plan']['reached']}), touched a person "
                f"{soc.get('collisions_robot_on_person')} times by its own motion (people walked "
                f"into it "
                f"{soc.get('collisions_person_on_robot')} times) and a wall "
                f"{soc.get('collisions_wall')} times; it had someone in its personal space "
                f"{_by(vs['personal_space_reduction_pct'], 'less', 'more')} of the time than "
                f"plan, on paths {_by(vs['path_longer_pct'], 'longer', 'shorter')} over the "
                f"{vs['legs_both_reached']} legs both reached, taking "
                f"{_by(vs['time_longer_pct'], 'longer', 'less time')}. Goals: "
                + ", ".join(
                    f"{k} {'met' if v else 'missed' if v is False else 'n/a'}"
                    for k, v in met.items()
                )
                + "."
            )
    c = results.get("cusum_moved_crowd", {})
    lines += ["", *over_seeds_md(results), "", "## In words", "", *words, ""]
    if c:
        seen = c["observations_to_notice"]
        lines += [
            "## A crowd that moved",
            "",
            f"{c['people']} people stood at one end of a hall and then walked to the other; "
            f"the robot, standing in between, learned once a second from its detector. After "
            f"they arrived (the detector then saw {c['seen_there_per_look']:.1f} of them a look "
            f"there, the nearest hiding the others), the CUSUM model noticed the change in the "
            "cells they now stand in, its density there reaching half that, "
            f"{_observations(seen.get('cusum'), c['observed_after_arrival'])}; plain "
            "counts, diluted by the empty looks before, reached it "
            f"{_observations(seen.get('counts'), c['observed_after_arrival'])}.",
            "",
        ]
    lines += [
        "Plots: `<scenario>-seed<N>.png`: the paths over a heat map of where people walked.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())

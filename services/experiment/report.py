"""The experiment's report: report.json (the paper's layout), report.md and the plots."""

from __future__ import annotations

import math
import platform
import tomllib
from importlib import metadata, resources
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from services.experiment.collect import Run
from services.experiment.legs import Leg
from services.sim.plot import floor_axes, save_figure
from services.sim.shortest import ShortestPaths
from services.sim.world import World
from services.why.profile import load_profile


def paper_figures() -> dict[str, Any]:
    text = resources.files("services.experiment").joinpath("paper.toml").read_text("utf-8")
    return tomllib.loads(text)


def _failure(path: list[tuple[float, float]], target: tuple[float, float]) -> str:
    """Why a target was given up: out of decisions close to it (within 5 m), trapped (its
    last quarter of decisions spent within a 15 m box: a room or a dead end), or wandering."""
    if not path:
        return "out of decisions"
    if min(math.dist(p, target) for p in path[len(path) // 2 :]) < 5.0:
        return "out of decisions (within 5 m)"
    tail = np.asarray(path[3 * len(path) // 4 :])
    span = float(np.hypot(*(tail.max(axis=0) - tail.min(axis=0))))
    return "trapped in a room" if span < 15.0 else "wandering"


def navigation(world: World, legs: list[Leg], reach: float) -> dict[str, Any]:
    """Targets reached, and each leg's length against the shortest drive from where the leg
    began to within `reach` (the target radius) of its target (services/sim/shortest.py)."""
    shortest = ShortestPaths.of_world(world)
    rows = []
    for leg in legs:
        best = shortest.length(leg.start, leg.target, reach)
        row: dict[str, Any] = {
            "task": leg.task,
            "target": list(leg.target),
            "outcome": leg.outcome,
            "decisions": leg.decisions,
            "contacts": leg.contacts,
            "start": list(leg.start),
            "path_m": leg.length,
            "shortest_m": best if math.isfinite(best) else None,
        }
        if leg.outcome == "abandoned":
            row["failure"] = _failure(leg.path[1:], leg.target)
        rows.append(row)
    ratios = reached_ratios(rows)
    return {
        "targets": {
            "total": len(legs),
            "reached": sum(leg.outcome == "reached" for leg in legs),
            "abandoned": sum(leg.outcome == "abandoned" for leg in legs),
        },
        "decisions_per_target": (sum(leg.decisions for leg in legs) / len(legs) if legs else 0.0),
        "contacts": sum(leg.contacts for leg in legs),
        "path_ratio_median": float(np.median(ratios)) if ratios else None,
        "path_ratio_p90": float(np.percentile(ratios, 90)) if ratios else None,
        "legs": rows,
    }


def reached_ratios(rows: list[dict[str, Any]]) -> list[float]:
    """path_m / shortest_m of the reached legs whose shortest drive is over 0.5 m."""
    return [
        row["path_m"] / row["shortest_m"]
        for row in rows
        if row["outcome"] == "reached" and (row["shortest_m"] or 0.0) > 0.5
    ]


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in ("whynav", "eclipse-zenoh", "msgspec", "numpy", "pymunk", "numba", "scipy"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "unknown"
    return out


def plot_paths(world: World, legs: list[Leg], out: Path) -> None:
    fig, ax = floor_axes(world, linewidth=0.5)
    for leg in legs:
        ok = leg.outcome == "reached"
        if len(leg.path) > 1:
            xs, ys = zip(*leg.path, strict=True)
            ax.plot(xs, ys, color="tab:blue" if ok else "tab:red", lw=0.4, alpha=0.6)
        ax.plot(*leg.target, "*", color="tab:green" if ok else "tab:red", ms=4)
    reached = sum(leg.outcome == "reached" for leg in legs)
    ax.set_title(
        f"{world.name}: paths to {len(legs)} targets ({reached} reached: blue; given up: red)"
    )
    save_figure(fig, out)


def plot_histograms(run: Run, out: Path) -> None:
    profile = load_profile("paper")
    bounds = {
        "G": (profile.agreement.bounds[:2], "level of agreement G (low agreement = high G)"),
        "T": (profile.overall_support.bounds[:2], "overall support T"),
        "L": (profile.confidence.bounds[:2], "confidence L"),
        "dt": ((-profile.clear_preference, profile.clear_preference), "t_ik - t_ij"),
        "dT": (profile.support_difference.bounds[:2], "T_k - T_j"),
    }
    fig, axes = plt.subplots(1, 5, figsize=(18, 3.4))
    for ax, (name, (marks, label)) in zip(axes, bounds.items(), strict=True):
        values = np.asarray(run.aggregate.values.get(name, []))
        values = values[np.isfinite(values)]
        if len(values):
            ax.hist(values, bins=50, color="tab:blue", alpha=0.8)
        for m in marks:
            ax.axvline(m, color="tab:red", ls="--", lw=1)
        ax.set_title(label, fontsize=9)
    fig.suptitle("Tier-3 statistics with the paper's interval bounds (red)", fontsize=10)
    save_figure(fig, out, dpi=130)


def _pct(value: float) -> str:
    return f"{100 * value:.2f}%"


def _m(value: float | None, unit: str, fmt: str = ".2f") -> str:
    return "never" if value is None else f"{value:{fmt}}{unit}"


def people_md(report: dict[str, Any]) -> list[str]:
    """The social measures in words (a run among people), else nothing."""
    s = report.get("social")
    if not s:
        return []
    legs = [leg for leg in report["legs"] if leg.get("social")]
    touched = [leg["task"] + 1 for leg in legs if leg["social"]["collisions_robot_on_person"]]
    lines = [
        "## Among people",
        "",
        f"{report.get('people', 0)} people walked the floor. The robot drove into someone "
        f"{s['collisions_robot_on_person']} times and someone walked into the robot "
        f"{s['collisions_person_on_robot']} times; it touched a wall {s['collisions_wall']} "
        f"times. The closest it came to anyone was {_m(s['min_distance_to_person_m'], ' m')} "
        f"(body to body), and the closest person was on average "
        f"{_m(s['avg_distance_to_closest_person_m'], ' m')} away.",
        "",
        f"Someone was in its intimate space (under 0.45 m) "
        f"{s['intimate_space_time_pct']:.1f}% of the time, in its personal space (0.45 to "
        f"1.2 m) {s['personal_space_time_pct']:.1f}% and in its social space (1.2 to 3.6 m) "
        f"{s['social_space_time_pct']:.1f}%; it stood still {s['time_not_moving_pct']:.1f}% "
        f"of the time. It drove {s['path_length_m']:.0f} m, turning "
        f"{_m(s['path_irregularity_rad_per_m'], ' rad')} per metre beyond what facing each "
        f"goal needed.",
        "",
    ]
    if touched:
        lines += [f"Legs on which it drove into someone: {', '.join(map(str, touched))}.", ""]
    lines += [
        "Every measure is in report.json under `social`, for the run and for each leg; "
        "`paths_people.png` draws the paths over a heat map of where people walked.",
        "",
    ]
    return lines


def report_md(report: dict[str, Any], command: str) -> str:
    paper = paper_figures()
    lines = [
        f"# Experiment: {report['world']}, target set {report['target_set']}",
        "",
        f"Command: `{command}`",
        "",
        f"Seed {report['seed']}, controller profile {report['profile']}, wall time "
        f"{report['wall_s']:.0f} s.",
        "",
        "## Navigation",
        "",
    ]
    t = report["targets"]
    share = _pct(t["reached"] / max(1, t["total"]))
    lines += [
        f"Targets reached: {t['reached']} of {t['total']} ({share}); "
        f"abandoned: {t['abandoned']}. Decisions per target: "
        f"{report['decisions_per_target']:.0f}. Wall contacts (moves a wall stopped): "
        f"{report.get('contacts', 0)}.",
        "",
    ]
    if report.get("path_ratio_median"):
        lines += [
            f"Path length over the shortest drive from where each leg began to within "
            f"the target radius (reached targets): median "
            f"{report['path_ratio_median']:.2f}, p90 {report['path_ratio_p90']:.2f}.",
            "",
        ]
    failed = [leg for leg in report["legs"] if leg["outcome"] == "abandoned"]
    if failed:
        lines += ["| target | at | why it failed |", "| --- | --- | --- |"]
        lines += [
            f"| {leg['task'] + 1} | ({leg['target'][0]:.1f}, {leg['target'][1]:.1f}) | "
            f"{leg['failure']} |"
            for leg in failed
        ]
        lines.append("")
    lines += people_md(report)
    lines += [
        "## Table 4: explanations (this run / the paper)",
        "",
        "| | tier 1 | tier 3 | all |",
        "| --- | --- | --- | --- |",
    ]

    def row(label: str, ours: dict[str, float], theirs: dict[str, float], fmt: str) -> str:
        cells = [f"{ours[k]:{fmt}} / {theirs[k]:{fmt}}" for k in ("tier1", "tier3", "all")]
        return f"| {label} | " + " | ".join(cells) + " |"

    d = dict(report["decisions"])
    d["all"] = d.pop("total")
    pd = dict(paper["decisions"])
    pd["all"] = pd.pop("total")
    lines.append(row("decisions", d, pd, ".0f"))
    lines.append(row("mean ms to explain", report["explain_ms"], paper["explain_ms"], ".3f"))
    for q, label in (
        ("why", "why?"),
        ("confidence", "confidence?"),
        ("why_not", "something else?"),
    ):
        lines.append(
            row(
                f"unique phrasings: {label}",
                report["unique_phrasings"][q],
                paper["unique_phrasings"][q],
                ".0f",
            )
        )
    for q, label in (
        ("why", "why?"),
        ("confidence", "confidence?"),
        ("why_not", "something else?"),
        ("overall", "overall"),
    ):
        lines.append(
            row(f"readability: {label}", report["readability"][q], paper["readability"][q], ".2f")
        )
    lines += [
        "",
        "## Table 5: tier-3 statistics by interval (this run / the paper)",
        "",
        "| | low | medium | high |",
        "| --- | --- | --- | --- |",
    ]
    names = {"G": "G_k", "T": "T_k", "L": "L_k", "dt": "t_ik - t_ij", "dT": "T_k - T_j"}
    for key, label in names.items():
        ours, theirs = report["distributions"][key], paper["distributions"][key]
        cells = [f"{_pct(ours[k])} / {_pct(theirs[k])}" for k in ("low", "medium", "high")]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "Plots: `paths.png`, `spatial_model.png`, `statistics.png`.", ""]
    return "\n".join(lines)

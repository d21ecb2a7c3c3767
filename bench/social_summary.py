"""social against plan, summed up: the goals' figures of one seed's pair of runs, and of a
scenario over all its seeds (one seed is too few to tell a difference from the crowd's
chaos). Pure: the measured runs in (bench/social.py's `measure`), figures out."""

from __future__ import annotations

import statistics
from typing import Any

GOALS = {
    "reached_pct_min": 95.0,
    "collisions_robot_on_person": 0,
    "collisions_wall": 0,
    "personal_space_reduction_pct_min": 30.0,
    "path_longer_pct_max": 10.0,
}
#: The measures given per seed and as medians over the seeds.
MEASURES = (
    "collisions_robot_on_person",
    "collisions_person_on_robot",
    "collisions_wall",
    "min_distance_to_person_m",
    "intimate_space_time_pct",
    "personal_space_time_pct",
    "social_space_time_pct",
    "time_not_moving_pct",
    "path_length_m",
    "path_irregularity_rad_per_m",
)


def _both_reached(plan: dict[str, Any], soc: dict[str, Any]) -> list[tuple[float, float]]:
    """Path lengths (plan, social) of the legs both reached."""
    return [
        (a["social"]["path_length_m"], b["social"]["path_length_m"])
        for a, b in zip(plan["legs"], soc["legs"], strict=False)
        if a["outcome"] == b["outcome"] == "reached" and a["social"] and b["social"]
    ]


def _pct(run: dict[str, Any], name: str) -> float:
    return float((run["social"] or {}).get(name) or 0.0)


def _reduction(before: float, after: float) -> float | None:
    return 100.0 * (1.0 - after / before) if before else None


def compare(plan: dict[str, Any], soc: dict[str, Any]) -> dict[str, Any]:
    """One seed, social against plan: the goals' figures."""
    both = _both_reached(plan, soc)
    plan_len, soc_len = sum(a for a, _ in both), sum(b for _, b in both)
    pp, sp = _pct(plan, "personal_space_time_pct"), _pct(soc, "personal_space_time_pct")
    pi, si = _pct(plan, "intimate_space_time_pct"), _pct(soc, "intimate_space_time_pct")
    return {
        "legs_both_reached": len(both),
        "path_longer_pct": 100.0 * (soc_len / plan_len - 1.0) if plan_len > 0 else None,
        "personal_space_reduction_pct": _reduction(pp, sp),
        "intimate_space_reduction_pct": _reduction(pi, si),
        "intimate_or_personal_reduction_pct": _reduction(pp + pi, sp + si),
        "time_longer_pct": (
            100.0 * (soc["simulated_s"] / plan["simulated_s"] - 1.0)
            if plan["simulated_s"]
            else None
        ),
    }


def goals_met(
    reached_pct: float, robot_on_person: int, walls: int, vs: dict[str, Any]
) -> dict[str, bool | None]:
    """The issue's goals against social's figures (None: not measurable, e.g. no legs)."""
    reduction, longer = vs["personal_space_reduction_pct"], vs["path_longer_pct"]
    return {
        "reached": reached_pct >= GOALS["reached_pct_min"],
        "no_robot_on_person": robot_on_person == GOALS["collisions_robot_on_person"],
        "no_wall_contact": walls == GOALS["collisions_wall"],
        "personal_space": (
            None if reduction is None else reduction >= GOALS["personal_space_reduction_pct_min"]
        ),
        "path_length": None if longer is None else longer <= GOALS["path_longer_pct_max"],
    }


def seed_goals(soc: dict[str, Any], vs: dict[str, Any]) -> dict[str, bool | None]:
    s = soc["social"] or {}
    return goals_met(
        soc["reached_pct"],
        s.get("collisions_robot_on_person", 0),
        s.get("collisions_wall", 0),
        vs,
    )


def _median(values: list[Any]) -> float | None:
    present = [float(v) for v in values if v is not None]
    return statistics.median(present) if present else None


def profile_over_seeds(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """One profile over the seeds: targets reached in all, collisions summed, and the
    median of every other measure."""
    socials = [r["social"] or {} for r in runs]
    reached, total = sum(r["reached"] for r in runs), sum(r["total"] for r in runs)
    out: dict[str, Any] = {
        "reached": reached,
        "total": total,
        "reached_pct": 100.0 * reached / max(1, total),
        "simulated_s_median": _median([r["simulated_s"] for r in runs]),
    }
    for name in MEASURES:
        values = [s.get(name) for s in socials]
        if name.startswith("collisions_"):
            out[name] = sum(int(v or 0) for v in values)
        else:
            out[f"{name}_median"] = _median(values)
    return out


def over_seeds(pairs: list[tuple[dict[str, Any], dict[str, Any]]]) -> dict[str, Any]:
    """A scenario over its seeds, from each seed's (plan, social) runs: each profile's
    aggregate; social against plan pooled (personal-space time as the mean over the seeds of
    each profile's share, paths summed over every leg both reached) and the median of the
    seeds' own figures; and the goals judged on the pooled figures."""
    plans, socs = [p for p, _ in pairs], [s for _, s in pairs]
    both = [length for p, s in pairs for length in _both_reached(p, s)]
    plan_len, soc_len = sum(a for a, _ in both), sum(b for _, b in both)

    def mean(runs: list[dict[str, Any]], name: str) -> float:
        return statistics.fmean(_pct(r, name) for r in runs)

    pooled = {
        "legs_both_reached": len(both),
        "path_longer_pct": 100.0 * (soc_len / plan_len - 1.0) if plan_len > 0 else None,
        "personal_space_reduction_pct": _reduction(
            mean(plans, "personal_space_time_pct"), mean(socs, "personal_space_time_pct")
        ),
        "intimate_space_reduction_pct": _reduction(
            mean(plans, "intimate_space_time_pct"), mean(socs, "intimate_space_time_pct")
        ),
    }
    seeds = [compare(p, s) for p, s in pairs]
    medians = {
        name: _median([v[name] for v in seeds])
        for name in (
            "path_longer_pct",
            "personal_space_reduction_pct",
            "intimate_space_reduction_pct",
            "time_longer_pct",
        )
    }
    soc = profile_over_seeds(socs)
    return {
        "plan": profile_over_seeds(plans),
        "social": soc,
        "social_vs_plan_pooled": pooled,
        "social_vs_plan_median": medians,
        "goals_met": goals_met(
            soc["reached_pct"], soc["collisions_robot_on_person"], soc["collisions_wall"], pooled
        ),
    }

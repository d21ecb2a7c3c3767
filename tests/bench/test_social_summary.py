"""bench/social_summary.py on hand-made runs: one seed's figures, and a scenario's over its
seeds (collisions summed, medians, the goals judged on the pooled figures)."""

from __future__ import annotations

from typing import Any

import pytest

from bench.social_summary import compare, over_seeds, seed_goals


def run(
    personal: float, intimate: float, legs: list[tuple[str, float]], **more: Any
) -> dict[str, Any]:
    """A measured run: its share of time with someone in personal and intimate space, and
    its legs (outcome, path length)."""
    reached = sum(1 for outcome, _ in legs if outcome == "reached")
    social = {
        "personal_space_time_pct": personal,
        "intimate_space_time_pct": intimate,
        "collisions_robot_on_person": more.get("touched", 0),
        "collisions_person_on_robot": 0,
        "collisions_wall": 0,
        "min_distance_to_person_m": 0.2,
        "social_space_time_pct": 10.0,
        "time_not_moving_pct": 30.0,
        "path_length_m": sum(length for _, length in legs),
        "path_irregularity_rad_per_m": 0.5,
    }
    return {
        "reached": reached,
        "total": len(legs),
        "reached_pct": 100.0 * reached / len(legs),
        "simulated_s": more.get("time", 100.0),
        "social": social,
        "legs": [{"outcome": o, "social": {"path_length_m": d}} for o, d in legs],
    }


def test_one_seed_compares_paths_only_over_the_legs_both_reached() -> None:
    plan = run(20.0, 10.0, [("reached", 10.0), ("reached", 10.0), ("abandoned", 50.0)])
    soc = run(12.0, 5.0, [("reached", 10.5), ("abandoned", 30.0), ("reached", 9.0)], time=150.0)
    vs = compare(plan, soc)
    assert vs["legs_both_reached"] == 1
    assert vs["path_longer_pct"] == pytest.approx(5.0)
    assert vs["personal_space_reduction_pct"] == pytest.approx(40.0)
    assert vs["intimate_space_reduction_pct"] == pytest.approx(50.0)
    assert vs["time_longer_pct"] == pytest.approx(50.0)
    met = seed_goals(soc, vs)
    assert met == {
        "reached": False,
        "no_robot_on_person": True,
        "no_wall_contact": True,
        "personal_space": True,
        "path_length": True,
    }


def test_over_the_seeds_the_goals_are_judged_on_the_pooled_figures() -> None:
    # Seed 1 social looks good, seed 2 bad: pooled, personal space is 1 - 30/40 = 25% less.
    pairs = [
        (run(20.0, 4.0, [("reached", 10.0)]), run(10.0, 2.0, [("reached", 10.0)])),
        (run(20.0, 4.0, [("reached", 10.0)]), run(20.0, 2.0, [("reached", 11.0)], touched=1)),
    ]
    agg = over_seeds(pairs)
    pooled = agg["social_vs_plan_pooled"]
    assert pooled["personal_space_reduction_pct"] == pytest.approx(25.0)
    assert pooled["path_longer_pct"] == pytest.approx(5.0)
    assert agg["social_vs_plan_median"]["personal_space_reduction_pct"] == pytest.approx(25.0)
    assert agg["social"]["collisions_robot_on_person"] == 1
    assert agg["social"]["personal_space_time_pct_median"] == pytest.approx(15.0)
    assert agg["social"]["reached"] == 2 and agg["plan"]["total"] == 2
    assert agg["goals_met"]["personal_space"] is False
    assert agg["goals_met"]["no_robot_on_person"] is False
    assert agg["goals_met"]["path_length"] is True

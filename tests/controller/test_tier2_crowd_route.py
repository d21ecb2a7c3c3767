"""Tier 2 records where a plan's route runs through what the crowd model holds crowded
(Plan.crowded, crowd.toml [route]), from a hand-made model; without one it records nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from common.people import CrowdModel
from common.records import CrowdedStretch, Plan
from services.controller.crowd_params import CrowdRouteParams
from services.controller.profile import load_controller_profile
from services.controller.tier1 import Geometry
from services.controller.tier2.crowd_planners import crowded_stretches
from services.controller.tier2.tier_two import Measures, TierTwo
from tests.controller.scenes import box, scan_in

SOCIAL = load_controller_profile("social")
PLAN = load_controller_profile("plan")


def corridor_model(
    density: float = 3.0, exposures: float = 5.0, observations: int = 5
) -> CrowdModel:
    """2 m cells over a 20 x 4 m corridor from the origin: the column from x = 10 to 12
    holds `density` people a look, the rest nobody; every cell seen `exposures` times."""
    row = [density if j == 5 else 0.0 for j in range(10)]
    return CrowdModel(
        origin_x=0.0,
        origin_y=0.0,
        cell=2.0,
        width=10,
        height=2,
        observations=observations,
        density=row * 2,
        exposures=[exposures] * 20,
    )


def points(*xy: tuple[float, float]) -> np.ndarray:
    return np.array(xy, dtype=np.float64)


def rows(stretches: list[CrowdedStretch]) -> list[tuple[float, ...]]:
    return [(s.leg, s.x0, s.y0, s.x1, s.y1, s.density) for s in stretches]


def test_a_crowded_stretch_on_one_leg() -> None:
    assert rows(crowded_stretches(corridor_model(), points((1, 1), (19, 1)))) == [
        pytest.approx((0, 10.0, 1.0, 12.0, 1.0, 3.0))
    ]


def test_a_stretch_across_a_waypoint_is_split_per_leg() -> None:
    # The route turns at (11, 1) inside the crowded column, and at (11, 3) on to the goal.
    route = points((1, 1), (11, 1), (11, 3), (19, 3))
    assert rows(crowded_stretches(corridor_model(), route)) == [
        pytest.approx((0, 10.0, 1.0, 11.0, 1.0, 3.0)),
        pytest.approx((1, 11.0, 1.0, 11.0, 3.0, 3.0)),
        pytest.approx((2, 11.0, 3.0, 12.0, 3.0, 3.0)),
    ]


def test_what_is_not_crowded_enough_or_not_seen_enough_or_too_short() -> None:
    route = points((1, 1), (19, 1))
    assert crowded_stretches(corridor_model(density=0.9), route) == []
    assert crowded_stretches(corridor_model(exposures=2.0), route) == []
    # Ending 0.3 m into the crowded column (read every 0.25 m, one point of it is there):
    # shorter than min_length.
    assert crowded_stretches(corridor_model(), points((1, 1), (10.3, 1))) == []
    assert len(crowded_stretches(corridor_model(), points((1, 1), (10.8, 1)))) == 1
    strict = CrowdRouteParams(crowded=3.5, evidence=3, step=0.25, min_length=0.5)
    assert crowded_stretches(corridor_model(), route, strict) == []


def test_nothing_without_a_model_or_before_it_learned() -> None:
    route = points((1, 1), (19, 1))
    assert crowded_stretches(None, route) == []
    assert crowded_stretches(corridor_model(observations=0), route) == []


def tier_two(profile_name: str) -> TierTwo:
    profile = SOCIAL if profile_name == "social" else PLAN
    assert profile.tier2 is not None
    body = Measures(profile.robot_radius, profile.corridor_half_width, profile.target_radius)
    return TierTwo(profile.tier2, body, Geometry.of(profile), np.random.default_rng(0))


def plan_along_the_corridor(t2: TierTwo) -> tuple[Plan | None, Plan | None]:
    """The plan made for (19, 2) from (1, 2) in the corridor, and the one the next decision
    follows."""
    walls = box(20, 4)
    for theta in (0.0, 2.0, 4.0):
        t2.observe(scan_in(walls, 1.0, 2.0, theta))
    made = t2.guide(scan_in(walls, 1.0, 2.0, 0.0), (19.0, 2.0), None, 0, [], mandated=True).plan
    after = t2.guide(scan_in(walls, 1.3, 2.0, 0.0), (19.0, 2.0), None, 0, [], mandated=True).plan
    return made, after


def test_tier_two_records_the_crowded_stretch_of_the_plan_it_makes() -> None:
    t2 = tier_two("social")
    t2.planner.crowd = corridor_model()
    made, after = plan_along_the_corridor(t2)
    assert made is not None and after is not None
    assert made.crowded, "the corridor's crowded column is on every way to the goal"
    assert all(0 <= s.leg <= len(made.waypoints) for s in made.crowded)
    assert all(s.density == 3.0 for s in made.crowded)
    # Together the stretches cross the 2 m column, from x = 10 to x = 12.
    assert min(min(s.x0, s.x1) for s in made.crowded) == pytest.approx(10.0, abs=0.25)
    assert max(max(s.x0, s.x1) for s in made.crowded) == pytest.approx(12.0, abs=0.25)
    across = sum(math.hypot(s.x1 - s.x0, s.y1 - s.y0) for s in made.crowded)
    assert across >= 2.0 - 0.25
    # The decisions that follow the plan carry what it recorded when it was made.
    assert not after.replanned and after.crowded == made.crowded


def test_no_crowd_model_no_crowded_stretch() -> None:
    social = tier_two("social")
    made, _ = plan_along_the_corridor(social)
    assert made is not None and made.crowded == [] and made.alternative_crowded == []
    plan = tier_two("plan")
    made, _ = plan_along_the_corridor(plan)
    assert made is not None and made.crowded == [] and made.alternative_crowded == []

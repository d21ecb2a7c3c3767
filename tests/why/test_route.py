"""question=route, "Which way are we going?", word for word on hand-made plans."""

from __future__ import annotations

import json
import math
from typing import Any

import msgspec
import pytest

from common.records import CrowdedStretch
from common.validation import RecordError
from services.why.profile import WhyProfile, load_profile
from services.why.replies import answer, answer_text
from services.why.route import route_answer
from tests.why.plans import decision, plan

PAPER = load_profile("paper")
ORIGINAL = load_profile("semaforr-2021")
Point = tuple[float, float] | tuple[float, float, str]


def route(
    waypoints: list[Point],
    target: tuple[float, float],
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    profile: WhyProfile = PAPER,
    **fields: Any,
) -> str:
    """The route from `pose` through `waypoints` to `target`."""
    followed = plan(waypoints=waypoints, **fields)
    return route_answer(
        decision(followed, pose=pose, target=target), profile.route, profile.distances
    )[0]


def test_the_issues_example_one_turn_through_a_doorway() -> None:
    assert route([(10, 0, "doorway")], (10, 4), pose=(0, 0, 0.1)) == (
        "We will go straight about 10 meters, turn left through the doorway, then go about "
        "4 meters to reach our target."
    )


def test_direct_no_waypoint_left() -> None:
    assert route([], (10, 0)) == "We will go directly to our target."
    # Every waypoint passed: the plan heads for the target itself.
    assert route([(3, 0, "corner"), (10, 0)], (10, 4), current=2) == (
        "We will go directly to our target."
    )


def test_only_the_remaining_waypoints_count() -> None:
    assert route([(-3, 0, "corner"), (10, 0, "doorway")], (10, 4), current=1) == (
        "We will go straight about 10 meters, turn left through the doorway, then go about "
        "4 meters to reach our target."
    )


def test_straight_only_the_legs_merge() -> None:
    assert route([(5, 0), (10, 0.2)], (16, 0)) == (
        "We will go straight about 15 meters to reach our target."
    )


def test_several_turns_with_landmarks() -> None:
    assert route([(6, 0, "corner"), (6, 8, "doorway"), (12, 8)], (12, 5)) == (
        "We will go straight about 6 meters, turn left at the corner, go about 8 meters, turn "
        "right through the doorway, go about 6 meters, turn right, then go about 3 meters to "
        "reach our target."
    )


def test_turn_around_from_where_the_robot_faces() -> None:
    assert route([(-5, 0)], (-5, 6)) == (
        "We will turn around, go about 5 meters, turn right, then go about 6 meters to reach "
        "our target."
    )


def test_turn_around_at_a_doorway() -> None:
    assert route([(5, 0, "doorway")], (1, 0.1)) == (
        "We will go straight about 5 meters, turn around at the doorway, then go about "
        "4 meters to reach our target."
    )


def test_two_clauses_a_turn_then_one_straight_leg() -> None:
    assert route([(5, 0), (10, 0.1)], (15, 0), pose=(0, 0, math.pi / 2)) == (
        "We will turn right, then go about 15 meters to reach our target."
    )


def test_first_leg_turns_from_the_robots_heading() -> None:
    assert route([(10, 0, "doorway")], (10, 4), pose=(0, 0, math.pi / 2)) == (
        "We will turn right, go about 10 meters, turn left through the doorway, then go about "
        "4 meters to reach our target."
    )


@pytest.mark.parametrize(
    ("target", "turn"),
    [
        ((9, 3), "turn slightly left"),  # 37 degrees
        ((5, 5), "turn left"),
        ((1, 3), "turn sharply left"),  # 143 degrees
        ((1, -3), "turn sharply right"),
        ((5, -5), "turn right"),
        ((9, -3), "turn slightly right"),
    ],
)
def test_every_turn_in_words(target: tuple[float, float], turn: str) -> None:
    assert route([(5, 0)], target) == (
        f"We will go straight about 5 meters, {turn}, then go about 5 meters to reach our target."
    )


def test_a_doorway_passed_straight_on_is_kept_when_legs_merge() -> None:
    assert route([(4, 0, "doorway"), (9, 0.5)], (9, 6)) == (
        "We will go straight about 10 meters through the doorway, turn left, then go about "
        "5 meters to reach our target."
    )


def test_gentle_bends_add_up_to_a_turn() -> None:
    # 0, 20, 28, 28 degrees: each bend is slight, but 28 degrees from where the leg began is
    # a turn (a per-leg comparison would call the whole route straight).
    assert route([(5, 0), (10, 1.8), (15, 4.5)], (20, 7.2)) == (
        "We will go straight about 10 meters, turn slightly left, then go about 10 meters to "
        "reach our target."
    )


def test_very_short_legs_fold_into_the_next() -> None:
    # The robot is at the doorway already: it is passed on the first leg.
    assert route([(0.3, 0.1, "doorway"), (6, 0)], (6, 5)) == (
        "We will go straight about 6 meters through the doorway, turn left, then go about "
        "5 meters to reach our target."
    )
    # A jog of 0.3 m between two turns is no turn at all.
    assert route([(5, 0), (5, 0.3)], (10, 0.3)) == (
        "We will go straight about 10 meters to reach our target."
    )
    # The last waypoint is at the target.
    assert route([(6, 0, "corner")], (6, 0.3)) == "We will go directly to our target."


def test_a_short_leg_between_two_turns_is_spoken() -> None:
    assert route([(5, 0), (5, 0.6)], (10, 0.6)) == (
        "We will go straight about 5 meters, turn left, go less than a meter, turn right, then "
        "go about 5 meters to reach our target."
    )


def test_one_meter_is_singular() -> None:
    assert route([(1.2, 0)], (1.2, 1.0)) == (
        "We will go straight about 1 meter, turn left, then go about 1 meter to reach our target."
    )


@pytest.mark.parametrize(
    ("metres", "spoken"),
    [
        (0.6, "less than a meter"),
        (0.75, "less than a meter"),
        (1.0, "about 1 meter"),
        (1.5, "about 1 meter"),
        (1.51, "about 2 meters"),
        (4.4, "about 4 meters"),
        (7.0, "about 6 meters"),
        (7.2, "about 8 meters"),
        (12.6, "about 15 meters"),
        (33.0, "about 30 meters"),
        (100.0, "about 100 meters"),
        (300.0, "more than 250 meters"),
    ],
)
def test_distances_rounded_for_speech(metres: float, spoken: str) -> None:
    assert PAPER.distances.phrase(metres) == spoken


def test_a_landmark_the_profile_does_not_name() -> None:
    assert route([(5, 0, "stairs"), (10, 0.1, "Stairs"), (10, 5)], (16, 5)) == (
        "We will go straight about 10 meters past the stairs, turn left at the Stairs, go "
        "about 5 meters, turn right, then go about 6 meters to reach our target."
    )


def test_the_route_statistics() -> None:
    explained, answers = answer(
        decision(plan(waypoints=[(10, 0, "doorway")]), target=(10, 4)), PAPER, "route", None
    )
    assert answers.route is not None and answers.route_alternative is None
    assert answer_text(answers) == answers.route
    assert explained.stats == {
        "legs": [
            {"turn": 0, "length": 10.0, "landmark": "", "passed": []},
            {"turn": 2, "length": 4.0, "landmark": "doorway", "passed": []},
        ]
    }


@pytest.mark.parametrize(
    ("fields", "code", "field"),
    [
        ({"followed": None}, "no_plan", "plan"),
        ({"pose": None}, "no_pose", "pose"),
        ({"target": None}, "no_target", "target"),
    ],
)
def test_what_a_route_needs(fields: dict[str, Any], code: str, field: str) -> None:
    values: dict[str, Any] = {"followed": plan(waypoints=[(1, 1)])} | fields
    with pytest.raises(RecordError) as caught:
        answer(decision(**values), PAPER, "route", None)
    assert (caught.value.code, caught.value.field) == (code, field)
    assert caught.value.message.startswith(f"{field}: decision 42 ")


# ----------------------------------------------------------------------------- crowded stretches


def crowded(leg: int, start: tuple[float, float], end: tuple[float, float]) -> CrowdedStretch:
    """A stretch on `leg` the crowd model held crowded (2 people a look) when planned."""
    return CrowdedStretch(leg, *start, *end, density=2.0)


def test_the_issues_example_crowded_after_the_doorway() -> None:
    # The leg from the doorway (waypoint 0) to the target is leg 1.
    stretch = crowded(1, (10, 1), (10, 3))
    assert route([(10, 0, "doorway")], (10, 4), pose=(0, 0, 0.1), crowded=[stretch]) == (
        "We will go straight about 10 meters, turn left through the doorway, then go about "
        "4 meters through a crowded stretch to reach our target."
    )


def test_a_crowded_first_leg_after_the_landmarks_it_passes() -> None:
    assert route([(10, 0, "doorway")], (10, 4), crowded=[crowded(0, (4, 0), (6, 0))]) == (
        "We will go straight about 10 meters through a crowded stretch, turn left through the "
        "doorway, then go about 4 meters to reach our target."
    )
    # Legs merged straight on: a doorway passed, and the crowd on the leg after it.
    stretch = crowded(1, (5, 0.1), (7, 0.3))
    assert route([(4, 0, "doorway"), (9, 0.5)], (9, 6), crowded=[stretch]) == (
        "We will go straight about 10 meters through the doorway and through a crowded "
        "stretch, turn left, then go about 5 meters to reach our target."
    )


def test_every_crowded_leg_is_said_once() -> None:
    stretches = [
        crowded(0, (2, 0), (3, 0)),
        crowded(0, (4, 0), (5, 0)),
        crowded(3, (12, 7), (12, 6)),
    ]
    assert route([(6, 0, "corner"), (6, 8, "doorway"), (12, 8)], (12, 5), crowded=stretches) == (
        "We will go straight about 6 meters through a crowded stretch, turn left at the corner, "
        "go about 8 meters, turn right through the doorway, go about 6 meters, turn right, then "
        "go about 3 meters through a crowded stretch to reach our target."
    )


def test_a_crowded_stretch_on_a_folded_leg_is_on_the_leg_it_folds_into() -> None:
    # The robot is at the doorway already (0.3 m away): the leg from it, leg 1, is the first.
    stretch = crowded(1, (2, 0), (4, 0))
    assert route([(0.3, 0.1, "doorway"), (6, 0)], (6, 5), crowded=[stretch]) == (
        "We will go straight about 6 meters through the doorway and through a crowded "
        "stretch, turn left, then go about 5 meters to reach our target."
    )


def test_a_crowded_stretch_behind_the_robot_is_not_said() -> None:
    # On the leg the robot is on, but passed: it ends 4 m before the doorway, the robot 3 m.
    passed = crowded(0, (4, 0), (6, 0))
    assert route([(10, 0, "doorway")], (10, 4), pose=(7, 0, 0), crowded=[passed]) == (
        "We will go straight about 3 meters, turn left through the doorway, then go about "
        "4 meters to reach our target."
    )
    # Still ahead on it: the robot stands in it.
    assert route([(10, 0, "doorway")], (10, 4), pose=(5, 0, 0), crowded=[passed]) == (
        "We will go straight about 5 meters through a crowded stretch, turn left through the "
        "doorway, then go about 4 meters to reach our target."
    )
    # On a leg before the waypoint pursued.
    earlier = crowded(0, (-2, 0), (-1, 0))
    assert route(
        [(-3, 0, "corner"), (10, 0, "doorway")], (10, 4), current=1, crowded=[earlier]
    ) == (
        "We will go straight about 10 meters, turn left through the doorway, then go about "
        "4 meters to reach our target."
    )


def test_the_direct_way_through_a_crowded_stretch() -> None:
    assert route([], (10, 0), crowded=[crowded(0, (4, 0), (6, 0))]) == (
        "We will go directly to our target through a crowded stretch."
    )
    # The stretch is behind the robot.
    assert route([], (10, 0), pose=(7, 0, 0), crowded=[crowded(0, (4, 0), (6, 0))]) == (
        "We will go directly to our target."
    )


#: Routes of the tests above: waypoints, target, pose.
ROUTES: list[tuple[list[Point], tuple[float, float], tuple[float, float, float]]] = [
    ([(10, 0, "doorway")], (10, 4), (0, 0, 0.1)),
    ([], (10, 0), (0, 0, 0)),
    ([(6, 0, "corner"), (6, 8, "doorway"), (12, 8)], (12, 5), (0, 0, 0)),
    ([(4, 0, "doorway"), (9, 0.5)], (9, 6), (0, 0, 0)),
    ([(-5, 0)], (-5, 6), (0, 0, 0)),
]


@pytest.mark.parametrize(("waypoints", "target", "pose"), ROUTES)
def test_a_route_without_crowd_data_reads_exactly_as_before(
    waypoints: list[Point], target: tuple[float, float], pose: tuple[float, float, float]
) -> None:
    before = route_answer(
        decision(plan(waypoints=waypoints), pose=pose, target=target),
        PAPER.route,
        PAPER.distances,
    )
    empty = plan(waypoints=waypoints, crowded=[], alternative_crowded=[])
    assert route_answer(
        decision(empty, pose=pose, target=target), PAPER.route, PAPER.distances
    ) == (before)
    assert "crowded" not in json.dumps(before[2])
    assert "crowded" not in before[0]


def test_the_route_statistics_with_a_crowded_stretch() -> None:
    followed = plan(waypoints=[(10, 0, "doorway")], crowded=[crowded(1, (10, 1), (10, 3))])
    explained, _ = answer(decision(followed, target=(10, 4)), PAPER, "route", None)
    assert explained.stats == {
        "legs": [
            {"turn": 0, "length": 10.0, "landmark": "", "passed": [], "crowded": False},
            {"turn": 2, "length": 4.0, "landmark": "doorway", "passed": [], "crowded": True},
        ],
        "crowded": True,
    }


def test_a_profile_without_crowd_words_says_no_crowd() -> None:
    # semaforr-2021 has no `crowded` phrase: its route and alternative read as the original's.
    followed = plan(
        waypoints=[(10, 0, "doorway")],
        alternative="distance",
        alternative_waypoints=[(0, 4)],
        crowded=[crowded(1, (10, 1), (10, 3))],
        alternative_crowded=[crowded(0, (0, 1), (0, 3))],
    )
    ours, theirs, _ = route_answer(
        decision(followed, pose=(0, 0, math.pi), target=(10, 4)), ORIGINAL.route, ORIGINAL.distances
    )
    assert ours == (
        "We will go straight about 10 meters, turn left, and go straight about 4 meters to "
        "reach our target."
    )
    assert theirs == (
        "We could go straight about 4 meters, turn right, and go straight about 10 meters to "
        "reach our target."
    )


def test_the_alternatives_crowded_stretch_where_a_profile_words_it() -> None:
    words = msgspec.structs.replace(
        ORIGINAL.route,
        crowded="through a crowded stretch",
        alternative_direct_crowded="We could go directly to our target through a crowd.",
    )
    followed = plan(
        waypoints=[(10, 0, "doorway")],
        alternative="distance",
        alternative_waypoints=[(0, 4)],
        alternative_crowded=[crowded(1, (2, 4), (5, 4))],
    )
    ours, theirs, stats = route_answer(
        decision(followed, pose=(0, 0, math.pi), target=(10, 4)), words, ORIGINAL.distances
    )
    assert ours == (
        "We will go straight about 10 meters, turn left, and go straight about 4 meters to "
        "reach our target."
    )
    assert theirs == (
        "We could go straight about 4 meters, turn right, and go straight about 10 meters "
        "through a crowded stretch to reach our target."
    )
    assert [leg["crowded"] for leg in stats["alternative_legs"]] == [False, True]
    direct = plan(alternative="distance", alternative_crowded=[crowded(0, (1, 1), (2, 2))])
    assert route_answer(decision(direct, target=(5, 5)), words, ORIGINAL.distances)[1] == (
        "We could go directly to our target through a crowd."
    )


# ----------------------------------------------------------------------------- semaforr-2021


def test_original_route_and_the_alternatives() -> None:
    # The original ignores the robot's heading, says "go straight" after every turn, joins
    # with "and", names no landmark; then words the alternative's route.
    followed = plan(
        waypoints=[(10, 0, "doorway")], alternative="distance", alternative_waypoints=[(0, 4)]
    )
    ours, theirs, stats = route_answer(
        decision(followed, pose=(0, 0, math.pi), target=(10, 4)), ORIGINAL.route, ORIGINAL.distances
    )
    assert ours == (
        "We will go straight about 10 meters, turn left, and go straight about 4 meters to "
        "reach our target."
    )
    assert theirs == (
        "We could go straight about 4 meters, turn right, and go straight about 10 meters to "
        "reach our target."
    )
    assert len(stats["alternative_legs"]) == 2


def test_original_three_clauses_the_intersections_and_rounding_up() -> None:
    assert route([(6, 0), (6, 4.2)], (10, 4.2), profile=ORIGINAL, planner="hallwayskel") == (
        "We will go straight about 6 meters, turn left at an intersection, go straight about "
        "6 meters, turn right at an intersection, and go straight about 4 meters to reach our "
        "target."
    )
    assert route([(2, 0.01)], (4.2, 0), profile=ORIGINAL) == (
        "We will go straight about 6 meters to reach our target."
    )


def test_original_direct_routes() -> None:
    followed = plan(alternative="distance")
    ours, theirs, _ = route_answer(
        decision(followed, target=(5, 5)), ORIGINAL.route, ORIGINAL.distances
    )
    assert (ours, theirs) == (
        "We will go directly to our target.",
        "We could go directly to our target.",
    )
    # No alternative, no alternative route.
    assert (
        route_answer(decision(plan(), target=(5, 5)), ORIGINAL.route, ORIGINAL.distances)[1] is None
    )


#: The spec's bins of a corner's turn (docs/why.md §13): within 22.5 degrees straight on, then
#: 45-degree sectors, an edge belonging to the smaller turn, the same on either side.
BINS = [
    (22.5, "straight"),
    (22.6, "turn slightly left"),
    (67.5, "turn slightly left"),
    (67.6, "turn left"),
    (112.5, "turn left"),
    (112.6, "turn sharply left"),
    (157.5, "turn sharply left"),
    (157.6, "turn around"),
    (180.0, "turn around"),
]


@pytest.mark.parametrize("side", [1, -1], ids=["left", "right"])
@pytest.mark.parametrize(("degrees", "words"), BINS)
def test_every_turn_bin_at_its_edges(degrees: float, words: str, side: int) -> None:
    turn = math.radians(side * degrees)
    corner = (10.0, 0.0)
    target = (corner[0] + 6 * math.cos(turn), corner[1] + 6 * math.sin(turn))
    said = route([(*corner, "corner")], target)
    if side < 0:
        words = words.replace("left", "right")
    if words == "straight":
        assert said == "We will go straight about 15 meters past the corner to reach our target."
    else:
        assert said.startswith(f"We will go straight about 10 meters, {words} at the corner"), said


def test_a_corner_after_a_gentle_bend_is_worded_by_its_own_turn() -> None:
    """A bend of 20 degrees right (straight on), then 80 degrees left at the corner: the
    robot turns 80 degrees there, "turn left"; measured from where the leg began it was 60,
    and the route said "turn slightly left" where the robot then turned hard."""
    bend = math.radians(-20)
    a = (10.0, 0.0)
    b = (a[0] + 5 * math.cos(bend), a[1] + 5 * math.sin(bend))
    out = math.radians(60)
    target = (b[0] + 6 * math.cos(out), b[1] + 6 * math.sin(out))
    assert route([a, (*b, "corner")], target) == (
        "We will go straight about 15 meters, turn left at the corner, then go about 6 meters "
        "to reach our target."
    )


def test_gentle_bends_that_add_up_are_spoken_as_one_turn() -> None:
    """Three bends of 15 degrees left, each straight on alone: together 45, a slight left."""
    points: list[tuple[float, float]] = [(0.0, 0.0)]
    heading = 0.0
    for _ in range(4):
        x, y = points[-1]
        points.append((x + 5 * math.cos(heading), y + 5 * math.sin(heading)))
        heading += math.radians(15)
    said = route(list(points[1:-1]), points[-1])
    assert "turn slightly left" in said and said.startswith("We will go straight about 10"), said

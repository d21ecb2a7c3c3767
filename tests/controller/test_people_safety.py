"""Tier 1 among people: AvoidPeople's vetoes and GiveWay, on hand-made encounters.

The robot stands at the origin facing +x with the paper's actions (moves of 0.2 to 3.2 m at
1 m/s); with the margin these encounters were worked out for (0.3 m, not growing, and waiting
whatever a crossing person does: P) it keeps 0.2794 + 0.3 + 0.3 = 0.88 m between its centre
and a person's. The shipped parameters (crowd.toml) are tested at the end."""

from __future__ import annotations

import math

import msgspec
import numpy as np

from common.actions import action_set
from common.people import PeopleSeen, PersonSeen
from services.controller.crowd_params import people_control
from services.controller.people_safety import (
    AVOID_PEOPLE,
    closest,
    give_way,
    no_worse_than_standing,
    people_vetoes,
)

TABLE = action_set("paper")
P = msgspec.structs.replace(people_control().safety, margin=0.3, growth=0.0, wait_margin=0.0)
MOVES = tuple(f"forward:{k}" for k in range(1, 6))
TURNS = TABLE.turn_set


def seen(*people: tuple[float, float, float, float]) -> PeopleSeen:
    return PeopleSeen(
        time=0.0, people=[PersonSeen(k, x, y, h, s) for k, (x, y, h, s) in enumerate(people)]
    )


def vetoed(
    people: PeopleSeen, candidates: tuple[str, ...] = MOVES, theta: float = 0.0
) -> list[str]:
    return sorted(people_vetoes(0.0, 0.0, theta, candidates, people, TABLE, P))


def test_closest_approach_of_two_straight_walks() -> None:
    got = closest(np.array([[-4.0, 1.0], [3.0, 0.0]]), np.array([[1.0, 0.0], [1.0, 0.0]]), 2.0)
    assert got.tolist() == [2.0 * 1 + 0.0 + math.hypot(2.0, 1.0) - 2.0, 3.0]


def test_head_on_the_long_moves_are_vetoed_and_the_robot_steps_aside() -> None:
    # Someone 4 m ahead walking at the robot at 1 m/s: they close 2 m a second.
    people = seen((4.0, 0.0, math.pi, 1.0))
    # forward:1 (0.2 m, 0.2 s, then 1 s standing): they come to 4 - 1.2 - 0.2 = 2.6 m: fine.
    # forward:3 (0.8 m): they reach 4 - 1.8 - 0.8 = 1.4 m: fine; forward:4 and 5 close in.
    assert vetoed(people) == ["forward:4", "forward:5"]
    assert give_way(0.0, 0.0, 0.0, people, TABLE, P) == "right:1"
    # Turning away is allowed; turning 0.25 rad keeps facing them: forward:1 after it is fine
    # (2.6+ m), so no turn is vetoed.
    assert vetoed(people, TURNS) == []


def test_crossing_ahead_the_robot_waits() -> None:
    # Someone 2 m ahead and 2 m to the right walking north across the robot's way.
    people = seen((2.0, -2.0, math.pi / 2, 1.0))
    assert give_way(0.0, 0.0, 0.0, people, TABLE, P) == "pause"
    # A 1.6 m move puts the robot where they will be in 2 s: vetoed; 0.2 m is not.
    bad = vetoed(people)
    assert "forward:4" in bad and "forward:1" not in bad
    assert people_vetoes(0.0, 0.0, 0.0, ("pause",), people, TABLE) == {}


def test_overtaking_the_robot_follows_rather_than_gives_way() -> None:
    # Someone 1.5 m ahead walking the same way at 0.5 m/s: no giving way, but no move that
    # would catch up with them: 0.8 m leaves 1.9 - 0.8 = 1.1 m; 1.6 m leaves 2.3 - 1.6 = 0.7.
    people = seen((1.5, 0.0, 0.0, 0.5))
    assert give_way(0.0, 0.0, 0.0, people, TABLE, P) is None
    assert vetoed(people) == ["forward:4", "forward:5"]
    assert all(v == AVOID_PEOPLE for v in people_vetoes(0, 0, 0, MOVES, people, TABLE, P).values())


def test_someone_coming_through_a_doorway_stops_the_robot_before_it() -> None:
    # A doorway 3 m ahead: a person stepping through it toward the robot at 1.2 m/s, a second
    # one standing beside the door (no traffic, but an obstacle). 0.4 m and a second's wait
    # leave 3 - 1.68 - 0.4 = 0.92 m (> 0.88); 0.8 m leaves 0.04 m.
    people = seen((3.0, 0.0, math.pi, 1.2), (3.0, 1.0, 0.0, 0.0))
    assert give_way(0.0, 0.0, 0.0, people, TABLE, P) == "right:1"
    assert vetoed(people) == ["forward:3", "forward:4", "forward:5"]
    # Nobody walking toward it and nobody near its way: nothing to avoid.
    assert give_way(0.0, 0.0, 0.0, seen((3.0, 3.0, 0.0, 1.0)), TABLE) is None
    assert vetoed(seen((3.0, 3.0, 0.0, 1.0))) == []


def test_moving_away_from_someone_already_too_close_is_allowed() -> None:
    # Someone standing 0.5 m behind: every move forward opens the gap.
    people = seen((-0.5, 0.0, 0.0, 0.0))
    assert vetoed(people) == []
    # Facing them (theta = pi), every move closes in: all vetoed, and every turn that keeps
    # pointing at them.
    assert vetoed(people, theta=math.pi) == list(MOVES)
    assert "right:1" in vetoed(people, TURNS, theta=math.pi)
    assert "left:4" not in vetoed(people, TURNS, theta=math.pi)


def test_the_robot_may_step_out_of_the_way_of_someone_walking_up_from_the_side() -> None:
    # Someone 1.5 m to the right walking straight at the robot at 1 m/s: standing, they reach
    # it in under a second. Without the escape only the moves that end beyond the margin
    # (1.6 m and more) go; with it 0.8 m goes too, each moment farther from them than
    # standing. 0.4 m is not enough (they would touch it), nor is any turn (it would stand
    # in their way while it turns), and turning towards them stays vetoed.
    people = seen((0.0, -1.5, math.pi / 2, 1.0))
    every = TABLE.names
    without = msgspec.structs.replace(P, escape=False)
    before = people_vetoes(0, 0, 0, every, people, TABLE, without)
    assert sorted(a for a in before if a.startswith("forward")) == [
        "forward:1",
        "forward:2",
        "forward:3",
    ]
    now = people_vetoes(0, 0, 0, every, people, TABLE, P)
    assert sorted(a for a in now if a.startswith("forward")) == ["forward:1", "forward:2"]
    assert {"right:1", "right:2", "right:3", "right:4", "left:1"} <= set(now)


def test_stepping_aside_never_counts_as_escaping_a_walker_it_would_meet() -> None:
    # Head on, 4 m ahead at 1 m/s: a long move toward them is worse than standing (they are
    # met sooner), so the escape does not apply and it stays vetoed.
    people = seen((4.0, 0.0, math.pi, 1.0))
    assert vetoed(people) == ["forward:4", "forward:5"]
    # Someone catching up from 1 m behind at 1.2 m/s would, predicted straight on, walk into
    # the robot whatever it did within the dwell: no move forward is taken as an escape.
    behind = seen((-1.0, 0.0, 0.0, 1.2))
    assert vetoed(behind) == list(MOVES)


def test_no_worse_than_standing_compares_moment_by_moment_up_to_their_closest() -> None:
    xy = np.array([[0.0, -1.5], [3.0, 0.0]])
    v = np.array([[0.0, 1.0], [-1.0, 0.0]])
    touch = 0.2794 + P.person_radius
    # Driving 1.6 m east: away from the first (walking north at it) at every moment, and
    # toward the second (walking west at it).
    got = no_worse_than_standing(0.0, 0.0, 0.0, 1.6, 0.0, xy, v, P, touch)
    assert got.tolist() == [True, False]
    # Standing, the first would walk into the robot; a move of 0.2 m leaves it in their way.
    assert no_worse_than_standing(0.0, 0.0, 0.0, 0.2, 0.0, xy, v, P, touch).tolist() == [
        False,
        False,
    ]


def test_hemmed_in_the_people_pressed_round_are_taken_as_standing() -> None:
    # Two people pressed against the robot (0.17 m body to body), ahead and to its right,
    # walking at it at 0.3 m/s: predicted walking on, every motion brings one of them closer
    # (the long left turn lets them walk 0.4 m while it turns). Taken as standing, as people
    # stopped by the robot are, the long left turn and a step along it go: room to move off.
    people = seen((0.75, 0.0, math.pi, 0.3), (0.0, -0.75, math.pi / 2, 0.3))
    every = TABLE.names
    assert "left:4" in people_vetoes(0, 0, 0, every, people, TABLE, P)
    still = people_vetoes(0, 0, 0, every, people, TABLE, P, still=True)
    assert "left:4" not in still
    assert set(MOVES) <= set(still)  # still never into the one ahead


def test_the_robot_does_not_wait_while_someone_else_walks_into_it() -> None:
    crossing = (2.0, -2.0, math.pi / 2, 1.0)
    assert give_way(0.0, 0.0, 0.0, seen(crossing), TABLE) == "pause"
    # Someone catching up from 1.5 m behind would walk into a robot that waited: no wait.
    assert give_way(0.0, 0.0, 0.0, seen(crossing, (-1.5, 0.0, 0.0, 1.0)), TABLE) is None
    # Someone walking by 3 m off keeps clear of it: the wait stands.
    assert give_way(0.0, 0.0, 0.0, seen(crossing, (-1.5, 3.0, 0.0, 1.0)), TABLE) == "pause"


def test_nobody_perceived_vetoes_nothing() -> None:
    assert people_vetoes(0, 0, 0, MOVES, None, TABLE, P) == {}
    assert give_way(0, 0, 0, PeopleSeen(time=0.0), TABLE) is None


def test_the_shipped_margin_keeps_off_the_inner_half_of_personal_space_and_grows() -> None:
    shipped = people_control().safety
    # Between the edges of intimate (0.45 m) and personal space (1.2 m).
    assert shipped.margin == 0.8 and shipped.growth > 0
    # Someone standing 3 m ahead: the body-to-body gap after a move of d is 3 - d - 0.58.
    people = seen((3.0, 0.0, 0.0, 0.0))
    # forward:3 (0.8 m) leaves 1.62 m (> 0.8 + 0.15 x 0.8 = 0.92); forward:4 (1.6 m) leaves
    # 0.82 m (< 0.8 + 0.24 = 1.04); forward:5 (3.2 m) would touch.
    assert sorted(people_vetoes(0, 0, 0, MOVES, people, TABLE)) == ["forward:4", "forward:5"]
    # With 0.3 m and no growth forward:4 would still go, and forward:5 not.
    assert vetoed(people) == ["forward:5"]
    # Standing 2.2 m ahead: forward:3 leaves 0.82 m: fine at 0.3, not at 0.8 + 0.12 = 0.92;
    # forward:2 (0.4 m) leaves 1.22 m (> 0.86); forward:4 leaves 0.02 m: vetoed both ways.
    near = seen((2.2, 0.0, 0.0, 0.0))
    assert sorted(people_vetoes(0, 0, 0, MOVES, near, TABLE)) == [
        "forward:3",
        "forward:4",
        "forward:5",
    ]
    assert vetoed(near) == ["forward:4", "forward:5"]


def test_the_robot_waits_only_for_someone_who_will_pass_clear_of_it() -> None:
    # Crossing 2 m ahead, 2 m to the right, walking north: standing, the robot has them pass
    # 2 m ahead (1.42 m body to body): waiting is safe.
    assert give_way(0.0, 0.0, 0.0, seen((2.0, -2.0, math.pi / 2, 1.0)), TABLE) == "pause"
    # Crossing 0.9 m ahead: standing, they pass 0.9 - 0.58 = 0.32 m off the robot's body,
    # within intimate space: waiting would let them brush it, so no wait is mandated.
    close = seen((0.9, -2.0, math.pi / 2, 1.0))
    assert give_way(0.0, 0.0, 0.0, close, TABLE) is None
    assert give_way(0.0, 0.0, 0.0, close, TABLE, P) == "pause"
    # Crossing 1.6 m ahead: they pass 1.02 m off, within personal space (the shipped wait
    # margin is its edge, 1.2 m): no better than picking its way on, so no wait either.
    assert people_control().safety.wait_margin == 1.2
    personal = seen((1.6, -2.0, math.pi / 2, 1.0))
    assert give_way(0.0, 0.0, 0.0, personal, TABLE) is None
    assert give_way(0.0, 0.0, 0.0, personal, TABLE, P) == "pause"


def test_in_a_knot_of_people_only_the_bodies_are_kept_apart() -> None:
    # Four people standing 0.17 m (body to body) round the robot. Hemmed in, the shipped
    # margin is 0: turning 1 rad left and stepping 0.2 m squeezes between the two ahead and
    # to the left (0.08 m off the one ahead, 0.01 m off the other), which 0.1 m would not
    # allow; a step straight at the one ahead would touch them, and stays vetoed.
    knot = seen(
        (0.75, 0.0, 0.0, 0.0), (0.0, 0.75, 0.0, 0.0), (-0.75, 0.0, 0.0, 0.0), (0.0, -0.75, 0.0, 0.0)
    )
    actions = ("left:3", "forward:1")
    shipped = people_control().safety
    assert shipped.stuck_margin == 0.0
    hemmed = msgspec.structs.replace(P, margin=shipped.stuck_margin)
    tenth = msgspec.structs.replace(P, margin=0.1)
    assert sorted(people_vetoes(0, 0, 0, actions, knot, TABLE, tenth, still=True)) == [
        "forward:1",
        "left:3",
    ]
    assert sorted(people_vetoes(0, 0, 0, actions, knot, TABLE, hemmed, still=True)) == ["forward:1"]

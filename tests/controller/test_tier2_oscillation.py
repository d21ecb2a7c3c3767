"""Alternating plans (tier2/oscillation.py): routes compared by what they retrace, the
A-B-A pattern detected, the hold it starts counted down and released."""

from __future__ import annotations

import numpy as np

from services.controller.tier2.oscillation import Oscillation, resample, same_route
from services.controller.tier2.params import OscillationParams

PARAMS = OscillationParams(memory=4, same_within=1.0, step=0.5, commit_for=5)
#: Two ways from (0, 0) to (10, 0): round a block by the north or by the south.
NORTH = np.array([[0, 0], [0, 4], [10, 4], [10, 0]], float)
SOUTH = np.array([[0, 0], [0, -4], [10, -4], [10, 0]], float)


def test_resample_keeps_the_ends_and_spaces_the_points() -> None:
    pts = resample(np.array([[0, 0], [3, 0]], float), 0.5)
    assert pts[0].tolist() == [0, 0] and pts[-1].tolist() == [3, 0]
    assert np.allclose(np.diff(pts[:, 0]), 0.5)


def test_a_route_from_a_little_further_along_is_the_same_route() -> None:
    moved = NORTH.copy()
    moved[0] = (0.0, 1.5)  # the robot went up the way a little since
    assert same_route(resample(moved, 0.5), resample(NORTH, 0.5), 1.0)
    shifted = NORTH + np.array([0.0, 0.4])  # a wall seen nudged it over
    assert same_route(resample(shifted, 0.5), resample(NORTH, 0.5), 1.0)


def test_routes_round_the_other_side_or_to_another_goal_differ() -> None:
    assert not same_route(resample(SOUTH, 0.5), resample(NORTH, 0.5), 1.0)
    elsewhere = np.array([[0, 0], [0, 4], [10, 4], [10, 8]], float)
    assert not same_route(resample(elsewhere, 0.5), resample(NORTH, 0.5), 1.0)


def test_north_south_north_alternates_and_holds_for_a_while() -> None:
    o = Oscillation(PARAMS)
    assert not o.planned(NORTH)
    assert not o.planned(SOUTH)
    assert o.planned(NORTH)  # back to the first: the plans alternate
    assert o.holding
    for _ in range(PARAMS.commit_for):
        o.tick()
    assert not o.holding


def test_the_same_plan_again_or_a_new_one_is_no_alternation() -> None:
    o = Oscillation(PARAMS)
    for _ in range(4):
        assert not o.planned(NORTH)  # repairs of one way
    o = Oscillation(PARAMS)
    east = np.array([[0, 0], [12, 0], [10, 0]], float)
    assert not o.planned(NORTH) and not o.planned(SOUTH) and not o.planned(east)
    assert not o.holding


def test_a_new_target_or_a_block_ends_the_hold_and_the_memory() -> None:
    o = Oscillation(PARAMS)
    o.planned(NORTH), o.planned(SOUTH), o.planned(NORTH)
    o.release()
    assert not o.holding
    o.new_target()
    assert not o.planned(SOUTH)  # the memory of the last target's plans is gone
    assert not o.holding


def test_memory_zero_never_detects() -> None:
    o = Oscillation(OscillationParams(memory=0))
    assert not any(o.planned(r) for r in (NORTH, SOUTH, NORTH, SOUTH))

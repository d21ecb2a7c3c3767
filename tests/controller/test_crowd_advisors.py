"""The crowd Advisors against their formulas, on hand-made scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from common.people import CrowdModel, PeopleSeen, PersonSeen
from services.controller.advisors.crowd import (
    CROWD,
    At,
    CrowdAvoid,
    CrowdScene,
    FindTheCrowd,
    FindTheFlow,
    FindTheRisk,
    FlowAvoid,
    Front,
    Interpersonal,
    Rear,
    RiskAvoid,
    Side,
    Visible,
)

#: The robot at the origin facing +x; three candidates: stay, 1 m ahead, 1 m to the left.
HERE = At(0.0, 0.0, 0.0)
CANDIDATES = ("pause", "forward:1", "left:1")
PX, PY = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])


def scene(
    *people: tuple[float, float, float, float], crowd: CrowdModel | None = None
) -> CrowdScene:
    seen = PeopleSeen(
        time=0.0, people=[PersonSeen(k, x, y, h, s) for k, (x, y, h, s) in enumerate(people)]
    )
    return CrowdScene(HERE, CANDIDATES, PX, PY, seen, crowd)


def test_nobody_perceived_means_no_comment() -> None:
    empty = CrowdScene(HERE, CANDIDATES, PX, PY, PeopleSeen(time=0.0), None)
    for advisor in CROWD.values():
        assert advisor.values(empty) is None, advisor.name
    assert len(CROWD) == 11


def test_interpersonal() -> None:
    v = Interpersonal().values(scene((3.0, 0.0, math.pi, 1.0), (10.0, 0.0, 0.0, 0.0)))
    assert v is not None
    # The far person always adds 1; the near one -ln(4.22 - d) + 0.44 at d = 3, 2, sqrt(10).
    expected = [1 - math.log(4.22 - d) + 0.44 for d in (3.0, 2.0, math.sqrt(10))]
    assert v == pytest.approx(expected)


def test_front_counts_only_those_coming_at_the_robot() -> None:
    v = Front().values(scene((3.0, 0.0, math.pi, 1.0), (3.0, 2.0, 0.0, 1.0)))
    assert v is not None
    # Person 0 heads at the robot: forward closes 1 m, left opens (sqrt(10) - 3 > 0: 0).
    assert v == pytest.approx([0.0, -1.0, 0.0])


def test_rear_counts_those_ahead_walking_the_same_way() -> None:
    v = Rear().values(scene((2.0, 0.0, 0.2, 1.0), (-2.0, 0.0, 0.0, 1.0), (2.0, 1.0, math.pi, 1)))
    assert v is not None
    assert v == pytest.approx([0.0, -1.0, math.sqrt(4) - 2.0 + 0.0])


def test_side_measures_the_way_to_the_crossing() -> None:
    # Someone at (2, -2) walking north crosses the robot's ray at (2, 0): 2 m for them; for
    # the robot 2 m from here, 1 m from forward:1's (1, 0). Turning left (heading north) they
    # walk side by side, crossing nothing: as far as the rays reach, sqrt(5^2 + 5^2).
    v = Side().values(scene((2.0, -2.0, math.pi / 2, 1.0)))
    assert v is not None
    assert v == pytest.approx([math.hypot(2, 2), math.hypot(2, 1), math.hypot(5, 5)])


def test_visible_counts_who_would_see_the_robot() -> None:
    # From (0.5, 0.5) looking east: the origin is 135 deg off its heading, (1, 0) 45 deg
    # (seen), (0, 1) 135 deg. The person at (-3, 0) looking west never sees the robot.
    v = Visible().values(scene((0.5, 0.5, 0.0, 0.0), (-3.0, 0.0, math.pi, 0.0)))
    assert v == pytest.approx([0.0, 1.0, 0.0])
    # Looking south from (1, 3): the origin 18.4 deg off, (1, 0) ahead, (0, 1) 26.6 deg: all
    # seen now and after, so nothing changes.
    w = Visible().values(scene((1.0, 3.0, -math.pi / 2, 0.0)))
    assert w == pytest.approx([0.0, 0.0, 0.0])


def model(
    density: list[float] | None = None,
    risk: list[float] | None = None,
    exposures: list[float] | None = None,
    visits: list[float] | None = None,
    seen: list[float] | None = None,
    flow: list[float] | None = None,
) -> CrowdModel:
    """A 2 x 2 grid of 2 m cells from (-1, -1): the robot's cell 0, ahead cell 1, left 2."""
    zero = [0.0] * 4
    return CrowdModel(
        origin_x=-1.0,
        origin_y=-1.0,
        cell=2.0,
        width=2,
        height=2,
        observations=5,
        density=density or zero,
        risk=risk or zero,
        exposures=exposures or zero,
        visits=visits or zero,
        seen=seen or zero,
        flow=flow or [0.0] * 32,
    )


def test_the_model_advisors_read_the_cell_of_each_expected_position() -> None:
    m = model(
        density=[0.5, 2.0, 1.0, 0.0],
        risk=[0.1, 0.0, 0.3, 0.0],
        exposures=[8.0, 3.0, 0.0, 1.0],
        visits=[4.0, 0.0, 1.0, 0.0],
        seen=[0.0, 15.0, 3.0, 0.0],
    )
    s = scene((9.0, 9.0, 0.0, 0.0), crowd=m)
    assert CrowdAvoid().values(s) == pytest.approx([-0.5, -2.0, -1.0])
    assert RiskAvoid().values(s) == pytest.approx([-0.1, -0.0, -0.3])
    assert FindTheCrowd.values(s) == pytest.approx([1 / 3, 1 / 2, 1.0])
    assert FindTheRisk.values(s) == pytest.approx([1 / math.sqrt(5), 1.0, 1 / math.sqrt(2)])
    assert FindTheFlow.values(s) == pytest.approx([1.0, 0.25, 0.5])
    unlearned = CrowdModel(origin_x=-1.0, origin_y=-1.0, cell=2.0, width=2, height=2)
    assert CrowdAvoid().values(scene((9.0, 9.0, 0.0, 0.0), crowd=unlearned)) is None


def test_flow_avoid_charges_the_flow_against_each_move() -> None:
    flow = [0.0] * 32
    flow[1 * 8 + 4] = 2.0  # cell ahead: 2 people per exposure walking west (against forward)
    flow[2 * 8 + 2] = 1.0  # cell to the left: 1 walking north (with the left candidate)
    flow[0 * 8 + 6] = 1.0  # the robot's cell: 1 walking south
    v = FlowAvoid().values(scene((9.0, 9.0, 0.0, 0.0), crowd=model(flow=flow)))
    assert v is not None
    # pause keeps heading east: south is at right angles (0); forward east against west: -2;
    # left (heading north) with the flow north: 0.
    assert v == pytest.approx([0.0, -2.0, 0.0])


def test_a_situation_gets_its_people_through_the_adapter() -> None:
    people = PeopleSeen(time=0.0, people=[PersonSeen(0, 3.0, 0.0, math.pi, 1.0)])
    bare = CrowdScene(HERE, CANDIDATES, PX, PY)
    lifted = CrowdScene.of(bare, people, None)
    assert Interpersonal().values(bare) is None
    assert Interpersonal().values(lifted) is not None and lifted.candidates == CANDIDATES

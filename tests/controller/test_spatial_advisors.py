"""The six spatial-model Advisors' raw values on a hand-made model against the formulas."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.actions import action_set
from common.records import Door, Marker, Region, RegionExit, SpatialModel, Trail
from services.controller.advisors.spatial import (
    Access,
    Convey,
    Enter,
    Trailer,
    Unlikely,
    sees_segment,
    segments_seen,
)
from services.controller.advisors.spatial import Exit as ExitAdvisor
from services.controller.perception import Scan
from services.controller.situation import Situation, expected_positions
from services.sim.laser import LaserSpec
from services.spatial_model.queries import ModelIndex
from tests.controller.scenes import box, scan_in

TABLE = action_set("paper")
WALLS = box(30, 10)

# Region 0 holds the robot; 1 (east) holds the target; 2 (west) is a dead end.
HOME = Region(
    x=10.0,
    y=5.0,
    r=3.0,
    exits=[RegionExit(13.0, 5.0, 1), RegionExit(12.9, 5.6, 1), RegionExit(7.0, 5.0, 2)],
    doors=[Door(0, 1, 2)],
)
EAST = Region(x=18.0, y=5.0, r=4.0, exits=[RegionExit(14.0, 5.0, 0)])
WEST = Region(x=4.0, y=5.0, r=2.0, exits=[RegionExit(6.0, 5.0, 0)])
MODEL = SpatialModel(
    revision=3,
    regions=[HOME, EAST, WEST],
    skeleton=[(0, 1), (0, 2)],
    conveyors={"5,2": 4, "6,2": 1},
    conveyor_cell=2.0,
)


def situation(
    model: SpatialModel = MODEL,
    target: tuple[float, float] = (19.0, 5.0),
    x: float = 10.0,
    theta: float = 0.0,
    mode: str = "move",
) -> Situation:
    scan = scan_in(WALLS, x, 5.0, theta)
    candidates = TABLE.turn_set if mode == "turn" else TABLE.move_set
    px, py, turns = expected_positions(scan, candidates, TABLE)
    return Situation(
        scan,
        target,
        mode,  # type: ignore[arg-type]
        candidates,
        px,
        py,
        turns,
        np.zeros((0, 2)),
        ModelIndex(model),
    )


def gap(px: np.ndarray, py: np.ndarray, r: Region) -> np.ndarray:
    return np.asarray(np.hypot(px - r.x, py - r.y) - r.r)


def test_access() -> None:
    s = situation()
    expected = sum(len(r.doors) / np.maximum(1.0, gap(s.px, s.py, r)) for r in MODEL.regions)
    assert Access().values(s) == pytest.approx(expected)
    no_doors = SpatialModel(revision=1, regions=[EAST, WEST])
    assert Access().values(situation(no_doors)) is None


def test_convey() -> None:
    s = situation()
    counts = [
        MODEL.conveyors.get(f"{math.floor(x / 2)},{math.floor(y / 2)}", 0)
        for x, y in zip(s.px, s.py, strict=True)
    ]
    expected = np.hypot(s.px - 10, s.py - 5) * np.array(counts)
    values = Convey().values(s)
    assert values is not None and values == pytest.approx(expected)
    assert values[0] == 0  # the pause goes nowhere


def test_enter_is_pulled_to_the_boundary_of_the_neighbour_holding_the_target() -> None:
    s = situation()
    assert Enter().values(s) == pytest.approx(-np.abs(gap(s.px, s.py, EAST)))
    assert Enter().values(situation(target=(10.5, 5.0))) is None  # target here: no comment
    assert Enter().values(situation(target=(28.0, 9.0))) is None  # target in no region


def test_exit_is_pulled_to_the_strongest_nearby_door() -> None:
    s = situation(target=(28.0, 9.0))  # not in the robot's region
    index = ModelIndex(MODEL)
    door = index.doors[0][0]
    dd = np.abs(index.door_distance(s.px, s.py, door))
    assert ExitAdvisor().values(s) == pytest.approx(door.strength / np.maximum(0.1, dd))
    inside = situation(target=(11.0, 5.0))
    assert ExitAdvisor().values(inside) is None  # the target is in this region


def test_door_distance_inside_the_arc_and_beyond_it() -> None:
    index = ModelIndex(MODEL)
    door = index.doors[0][0]  # from angle 0 to atan2(0.6, 2.9)
    px, py = np.array([12.0, 10.0]), np.array([5.1, 8.5])
    d = index.door_distance(px, py, door)
    assert d[0] == pytest.approx(math.hypot(2.0, 0.1) - 3.0)  # inside the arc: to the circle
    assert d[1] == pytest.approx(
        min(math.dist((10, 8.5), (13, 5)), math.dist((10, 8.5), (12.9, 5.6)))
    )


def test_unlikely_pushes_away_from_neighbouring_dead_ends() -> None:
    s = situation()
    index = ModelIndex(MODEL)
    assert index.dead_end == [False, True, True]
    # EAST holds the target, so only WEST counts.
    expected = -1.0 / np.maximum(0.1, np.abs(gap(s.px, s.py, WEST)))
    assert Unlikely().values(s) == pytest.approx(expected)


def _trail_model(walls: np.ndarray) -> SpatialModel:
    markers = []
    for x, y in [(11.0, 6.0), (16.0, 4.0), (21.0, 5.0)]:
        scan = scan_in(walls, x, y, 0.0)
        markers.append(Marker(x=x, y=y, theta=0.0, ranges=scan.ranges.tolist()))
    return SpatialModel(
        revision=4,
        regions=[HOME, EAST, WEST],
        skeleton=[(0, 1), (0, 2)],
        trails=[Trail(markers=markers)],
        laser=LaserSpec().geometry,
    )


def test_trailer_goes_forward_when_only_a_later_marker_sees_the_target() -> None:
    walls = np.vstack([WALLS, [[22, 7, 22, 10]]])  # hides (25, 9.5) from the first markers
    model = _trail_model(walls)
    scan = scan_in(walls, 10.0, 5.0, 0.0)
    px, py, turns = expected_positions(scan, TABLE.move_set, TABLE)
    s = Situation(
        scan,
        (25.0, 9.5),
        "move",
        TABLE.move_set,
        px,
        py,
        turns,
        np.zeros((0, 2)),
        ModelIndex(model),
    )
    values = Trailer().values(s)
    assert values is not None
    assert values == pytest.approx(-np.hypot(px - 21.0, py - 5.0))  # the furthest visible marker


def test_trailer_goes_back_when_the_first_marker_already_sees_the_target() -> None:
    model = _trail_model(WALLS)
    trailer = Trailer()
    s = situation(model, target=(25.0, 5.0))
    values = trailer.values(s)
    assert values is not None
    assert values == pytest.approx(-np.hypot(s.px - 11.0, s.py - 6.0))
    trailer.reset()  # a new target: the choice is made again
    assert trailer._chosen is None


def test_sees_segment() -> None:
    scan = scan_in(WALLS, 10.0, 5.0, 0.0)
    assert sees_segment(scan, (15.0, 4.0), (15.0, 6.0))
    assert not sees_segment(scan, (5.0, 4.0), (5.0, 6.0))  # behind the robot


@settings(max_examples=60, deadline=None)
@given(
    st.floats(1.0, 19.0),
    st.floats(1.0, 9.0),
    st.floats(-math.pi, math.pi),
    st.lists(st.tuples(st.floats(-5.0, 25.0), st.floats(-5.0, 15.0)), min_size=1, max_size=40),
)
def test_segments_seen_answers_as_sees_segment_does_for_each(
    x: float, y: float, theta: float, points: list[tuple[float, float]]
) -> None:
    """The Trailer's one pass over a trail gives every segment the answer sees_segment gives
    it (the paper profile's decisions rest on it: exactly, not nearly)."""
    scan = scan_in(WALLS, x, y, theta)
    polyline = np.array(points, dtype=np.float64).reshape(-1, 2)
    expected = [sees_segment(scan, points[i], points[i + 1]) for i in range(len(points) - 1)]
    assert segments_seen(scan, polyline).tolist() == expected


def test_segments_seen_in_pieces_of_a_long_trail() -> None:
    """A trail longer than the pass holds at once is judged in pieces, the same."""
    scan = scan_in(WALLS, 10.0, 5.0, 0.0)
    xs = np.linspace(2.0, 18.0, 700)
    polyline = np.column_stack([xs, 5.0 + 3.0 * np.sin(xs)])
    points = [(float(a), float(b)) for a, b in polyline]
    expected = [sees_segment(scan, points[i], points[i + 1]) for i in range(len(points) - 1)]
    assert segments_seen(scan, polyline).tolist() == expected
    assert any(expected) and not all(expected)


def test_no_model_no_comment() -> None:
    empty = situation(SpatialModel())
    for advisor in (Access(), Convey(), Enter(), ExitAdvisor(), Trailer(), Unlikely()):
        assert advisor.values(empty) is None


def _chosen_one_by_one(
    s: Situation, model: SpatialModel, epsilon: float
) -> tuple[int, bool] | None:
    """The Trailer's choice the straightforward way: every trail, every marker, every segment
    asked on its own."""
    assert model.laser is not None
    chosen = None
    for t, trail in enumerate(model.trails):
        first = next(
            (
                j
                for j, m in enumerate(trail.markers)
                if _marker_scan_of(m, model).can_see_point(*s.target, epsilon)
            ),
            -1,
        )
        if first < 0:
            continue
        points = [(m.x, m.y) for m in trail.markers]
        seen = [i for i, (a, b) in enumerate(pairwise(points)) if sees_segment(s.scan, a, b)]
        if seen:
            chosen = (t, first > seen[-1])
    return chosen


def _marker_scan_of(m: Marker, model: SpatialModel) -> Scan:
    assert model.laser is not None
    laser = model.laser
    ranges = np.asarray(m.ranges, dtype=np.float64)
    return Scan(m.x, m.y, m.theta, ranges, laser.angle_min, laser.angle_increment, laser.range_max)


_point = st.tuples(st.floats(1.0, 29.0), st.floats(1.0, 9.0))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.lists(_point, min_size=1, max_size=8), min_size=1, max_size=6),
    _point,
    _point,
    st.floats(-math.pi, math.pi),
)
def test_the_trailer_chooses_as_asking_every_trail_one_by_one_would(
    trails: list[list[tuple[float, float]]],
    target: tuple[float, float],
    robot: tuple[float, float],
    theta: float,
) -> None:
    """The trails seeing the target, found once per revision and target and judged in one
    pass, give the choice asking each trail's markers and segments one at a time gives (the
    paper profile's decisions rest on it: exactly)."""
    walls = np.vstack([WALLS, [[12, 0, 12, 6], [20, 4, 20, 10]]])
    model = SpatialModel(
        revision=5,
        regions=[HOME, EAST, WEST],
        skeleton=[(0, 1), (0, 2)],
        trails=[
            Trail(
                markers=[
                    Marker(x=x, y=y, theta=0.3, ranges=scan_in(walls, x, y, 0.3).ranges.tolist())
                    for x, y in points
                ]
            )
            for points in trails
        ],
        laser=LaserSpec().geometry,
    )
    scan = scan_in(walls, *robot, theta)
    px, py, turns = expected_positions(scan, TABLE.move_set, TABLE)
    s = Situation(
        scan, target, "move", TABLE.move_set, px, py, turns, np.zeros((0, 2)), ModelIndex(model)
    )
    trailer = Trailer()
    trailer.values(s)
    assert trailer._chosen == _chosen_one_by_one(s, model, trailer.visible_epsilon)
    trailer.reset()
    trailer.values(s)  # asked again of the same revision and target: the same
    assert trailer._chosen == _chosen_one_by_one(s, model, trailer.visible_epsilon)

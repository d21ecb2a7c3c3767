"""Trail sights: the first marker that sees a point, worked out once per trail, is the one
asking each marker's own scan finds (exactly: the paper profile's Trailer rests on it)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from common.records import Marker, Trail
from services.controller.advisors.trail_sight import (
    MARKERS_AT_ONCE,
    TrailSight,
    TrailSights,
    marker_scan,
)
from services.sim.laser import LaserSpec
from tests.controller.scenes import box, scan_in

WALLS = np.vstack([box(30, 10), [[12, 0, 12, 6], [20, 4, 20, 10]]])
LASER = LaserSpec().geometry
_point = st.tuples(st.floats(1.0, 29.0), st.floats(1.0, 9.0))


def trail_through(points: list[tuple[float, float]], theta: float = 0.3) -> Trail:
    return Trail(
        markers=[
            Marker(x=x, y=y, theta=theta, ranges=scan_in(WALLS, x, y, theta).ranges.tolist())
            for x, y in points
        ]
    )


def first_one_by_one(trail: Trail, bx: float, by: float, epsilon: float) -> int:
    for j, m in enumerate(trail.markers):
        if marker_scan(m, LASER).can_see_point(bx, by, epsilon):
            return j
    return -1


@settings(max_examples=60, deadline=None)
@given(
    st.lists(_point, min_size=0, max_size=2 * MARKERS_AT_ONCE + 3),
    _point,
    st.floats(-math.pi, math.pi),
    st.sampled_from([0.0, 0.05, 0.5]),
)
def test_the_first_marker_seeing_a_point_is_the_one_each_scan_finds(
    points: list[tuple[float, float]],
    target: tuple[float, float],
    theta: float,
    epsilon: float,
) -> None:
    trail = trail_through(points, theta)
    sight = TrailSight.of(trail, LASER)
    assert sight.first_seeing(*target, epsilon) == first_one_by_one(trail, *target, epsilon)


def test_a_shorter_scan_sees_only_with_the_beams_it_has() -> None:
    """A model from elsewhere may hold a marker with fewer ranges: its missing beams see
    nothing, its own see as they would."""
    full = trail_through([(5.0, 5.0), (25.0, 5.0)])
    short = Marker(x=25.0, y=5.0, theta=0.0, ranges=full.markers[1].ranges[:100])
    ragged = Trail(markers=[full.markers[0], short, Marker(x=2.0, y=2.0, theta=0.0, ranges=[])])
    sight = TrailSight.of(ragged, LASER)
    for target in [(26.0, 5.0), (28.0, 8.0), (24.0, 2.0), (3.0, 3.0), (10.0, 9.0)]:
        assert sight.first_seeing(*target, 0.05) == first_one_by_one(ragged, *target, 0.05)
    # nothing is padded: a sight holds as many endpoints as its scans have ranges
    held = sum(block.ex.size for block in sight.blocks)
    assert held == sum(len(m.ranges) for m in ragged.markers)


def test_a_trail_the_next_revision_still_holds_is_not_worked_out_again() -> None:
    sights = TrailSights()
    a, b = trail_through([(5.0, 5.0), (8.0, 5.0)]), trail_through([(25.0, 8.0)])
    first = sights.of([a], LASER)
    second = sights.of([a, b], LASER)
    assert second[0] is first[0]
    # the same content in another Trail (decoded afresh) is worked out afresh
    copy = Trail(markers=list(a.markers))
    third = sights.of([copy, b], LASER)
    assert third[0] is not second[0] and third[1] is second[1]
    # another laser: every sight again
    other = LaserSpec(beams=331).geometry
    assert all(x is not y for x, y in zip(sights.of([copy, b], other), third, strict=True))
    # a shorter model keeps only its own trails (bounded)
    assert len(sights.of([b], LASER)) == 1

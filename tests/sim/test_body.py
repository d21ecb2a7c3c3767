"""The body never passes through a wall, stops at contact, and turns in place."""

from __future__ import annotations

import math

import numpy as np
import pytest

from common.records import Pose
from services.sim.body import Body, wrap_angle
from services.sim.world import ROBOT_RADIUS, point_segment_distances

SQUARE = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)


@pytest.mark.parametrize("degrees", range(0, 360, 15))
def test_driving_into_a_wall_stops_at_contact_from_every_angle(degrees: int) -> None:
    body = Body(SQUARE, ROBOT_RADIUS)
    theta = math.radians(degrees)
    body.place(Pose(5, 5, theta))
    motion = body.drive(20.0)
    assert motion.collided
    gap = float(point_segment_distances(body.pose.x, body.pose.y, SQUARE).min())
    assert ROBOT_RADIUS - 1e-6 <= gap <= ROBOT_RADIUS + 1e-3
    assert 0 < body.pose.x < 10 and 0 < body.pose.y < 10
    assert motion.moved == pytest.approx(math.hypot(body.pose.x - 5, body.pose.y - 5))
    again = body.drive(1.0)  # pressing on moves nothing
    assert again.collided and again.moved == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("degrees", range(-80, 81, 20))
def test_a_zero_thickness_wall_is_never_crossed(degrees: int) -> None:
    wall = np.array([[5, -10, 5, 10]], float)
    for side in (-1, 1):
        body = Body(wall, ROBOT_RADIUS, time_step=0.5, max_speed=1.0)
        heading = math.radians(degrees) + (0 if side < 0 else math.pi)
        body.place(Pose(5 + side * 2, 0, heading))
        body.drive(10.0)
        assert (body.pose.x - 5) * side >= ROBOT_RADIUS - 1e-6


def test_an_open_path_moves_the_whole_distance_at_the_speed_limit() -> None:
    body = Body(SQUARE, ROBOT_RADIUS, time_step=0.05, max_speed=1.0)
    body.place(Pose(2, 5, 0))
    motion = body.drive(1.6)
    assert not motion.collided
    assert body.pose.x == pytest.approx(3.6)
    assert motion.duration == pytest.approx(1.6)


@pytest.mark.parametrize("angle", [0.25, -0.5, 1.0, -2.0, 7.0])
def test_turns_leave_the_position_unchanged(angle: float) -> None:
    body = Body(SQUARE, ROBOT_RADIUS)
    body.place(Pose(3, 4, 0.3))
    motion = body.turn(angle)
    assert (body.pose.x, body.pose.y) == (3, 4)
    assert body.pose.theta == pytest.approx(wrap_angle(0.3 + angle))
    assert motion.moved == 0 and not motion.collided


def test_wrap_angle() -> None:
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)

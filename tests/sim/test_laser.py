"""Scans against analytic ranges in hand-made rooms, and the fast caster against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.sim.generate import generate_office
from services.sim.laser import Laser, LaserSpec, brute_force_scan
from services.sim.world import load_world
from tests.shared_data import HUNTER_10, shared_file

SQUARE = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)


def square_range(x: float, y: float, angle: float) -> float:
    """Distance from (x, y) inside the 10 m square to its boundary along `angle`."""
    dx, dy = math.cos(angle), math.sin(angle)
    ts = []
    if dx > 1e-12:
        ts.append((10 - x) / dx)
    if dx < -1e-12:
        ts.append(-x / dx)
    if dy > 1e-12:
        ts.append((10 - y) / dy)
    if dy < -1e-12:
        ts.append(-y / dy)
    return min(min(ts), 25.0)


def test_the_spec_of_the_freights_laser() -> None:
    spec = LaserSpec()
    assert spec.beams == 660
    assert spec.angle_min == -1.91986 and spec.range_max == 25.0
    # 660 beams from -1.91986 by 0.005817: beam 659 at 1.9135 rad, short of the nominal
    # end angle 1.9194, and beam 330 at -0.00025 rad, straight ahead (docs/semaforr.md §8).
    assert spec.angle_max == pytest.approx(1.9135, abs=1e-4) and spec.angle_max <= 1.9194
    assert spec.relative_angles()[330] == pytest.approx(-0.00025, abs=1e-5)


@pytest.mark.parametrize(
    ("x", "y", "theta"), [(5, 5, 0), (2, 7, 1.0), (9.5, 0.5, -2.5), (5, 5, math.pi)]
)
def test_square_room(x: float, y: float, theta: float) -> None:
    ranges = Laser(SQUARE).scan(x, y, theta)
    angles = LaserSpec().relative_angles() + theta
    expected = [square_range(x, y, a) for a in angles]
    np.testing.assert_allclose(ranges, expected, atol=1e-9)


def test_out_of_range_walls_read_range_max() -> None:
    far = np.array([[40, -5, 40, 5]], float)
    ranges = Laser(far).scan(0, 0, 0)
    assert (ranges == 25.0).all()
    ranges = Laser(far).scan(20, 0, 0)
    assert ranges[330] == pytest.approx(20.0, abs=1e-3)


def test_a_thin_wall_is_seen_from_both_sides() -> None:
    wall = np.array([[5, -3, 5, 3]], float)
    assert Laser(wall).scan(4, 0, 0)[330] == pytest.approx(1.0, abs=1e-5)
    assert Laser(wall).scan(6, 0, math.pi)[330] == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize("world", ["hunter", "generated"])
def test_the_grid_caster_agrees_with_brute_force(world: str) -> None:
    if world == "hunter":
        walls = load_world(shared_file(*HUNTER_10)).walls
        points = [(25, 20), (30.3, 18.7), (65, 13), (45, 20.5)]
    else:
        w = generate_office(5, 60, 90)
        walls = w.walls
        points = [(w.start.x, w.start.y), *w.targets("default")[:5]]
    laser = Laser(walls)
    rng = np.random.default_rng(3)
    for x, y in points:
        theta = float(rng.uniform(-math.pi, math.pi))
        np.testing.assert_allclose(
            laser.scan(x, y, theta), brute_force_scan(walls, x, y, theta), atol=1e-9
        )

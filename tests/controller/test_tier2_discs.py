"""add_discs (tier2/maps.py): a cost added around points, per disc or once, never to a
blocked cell nor to one the mask leaves out."""

from __future__ import annotations

import numpy as np

from services.controller.profile import load_controller_profile
from services.controller.tier2.grid import GridMap
from services.controller.tier2.maps import add_discs

PLAN = load_controller_profile("plan")
assert PLAN.tier2 is not None
TIER2 = PLAN.tier2


def grid_and_base() -> tuple[GridMap, np.ndarray]:
    grid = GridMap(TIER2.grid, TIER2.cost.cost_radius, (0.0, 0.0, 10.0, 6.0))
    return grid, np.ones(grid.nx * grid.ny, dtype=np.float32)


def within(grid: GridMap, x: float, y: float, r: float) -> np.ndarray:
    cx, cy = grid.centre(np.arange(grid.nx * grid.ny))
    return np.asarray((cx - x) ** 2 + (cy - y) ** 2 <= r * r)


def test_overlapping_discs_add_per_disc_or_once_and_spare_blocked_and_skipped_cells() -> None:
    grid, base = grid_and_base()
    a, b = within(grid, 4.0, 3.0, 1.0), within(grid, 4.6, 3.0, 1.0)
    blocked = np.flatnonzero(a & b)[:3]
    base[blocked] = -1.0
    points = np.array([[4.0, 3.0], [4.6, 3.0]])
    per_disc = base.copy()
    add_discs(per_disc, grid, points, 1.0, 2.5)
    expected = base + 2.5 * a + 2.5 * b
    expected[blocked] = -1.0
    assert np.array_equal(per_disc, expected.astype(np.float32))
    skip = np.zeros(grid.nx * grid.ny, dtype=np.bool_)
    skip[: grid.nx * grid.ny // 2] = True  # the lower half (rows first) left out
    once = base.copy()
    add_discs(once, grid, points, 1.0, 2.5, skip=skip, once=True)
    expected = base + 2.5 * ((a | b) & ~skip)
    expected[blocked] = -1.0
    assert np.array_equal(once, expected.astype(np.float32))
    assert (once != base).any() and (once[skip] == base[skip]).all()

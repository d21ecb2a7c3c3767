"""Memory of the ways found closed (tier2/closed.py): which blocked places count as closed,
the radius that grows with them, the unseen floor it makes dearer, and a plan that then
takes another door."""

from __future__ import annotations

import math

import msgspec
import numpy as np

from services.controller.profile import load_controller_profile
from services.controller.tier2.closed import ClosedWays, blocking_point, passes_within
from services.controller.tier2.grid import GridMap
from services.controller.tier2.params import ClosedParams
from services.controller.tier2.planner import Planner, Reach

PLAN = load_controller_profile("plan")
assert PLAN.tier2 is not None
TIER2 = PLAN.tier2
PARAMS = ClosedParams(cost=10.0, radius=2.0, growth=1.0, max_radius=3.5, max_points=3, away=2.0)


def wall_grid(walls: list[tuple[float, float, float, float]]) -> GridMap:
    """A 20 x 14 m grid that has seen only these walls' cells (the rest never seen)."""
    grid = GridMap(TIER2.grid, TIER2.cost.cost_radius, (0.0, 0.0, 20.0, 14.0))
    xs, ys = [], []
    for ax, ay, bx, by in walls:
        t = np.linspace(0.0, 1.0, max(2, math.ceil(math.dist((ax, ay), (bx, by)) / 0.02)))
        xs.append(ax + t * (bx - ax))
        ys.append(ay + t * (by - ay))
    grid.add_wall_points(np.concatenate(xs), np.concatenate(ys))
    return grid


def test_places_near_one_already_kept_add_nothing_and_the_oldest_go() -> None:
    c = ClosedWays(PARAMS)
    assert c.radius == 0.0
    c.close((1.0, 1.0))
    c.close((1.05, 1.0))
    assert c.points == [(1.0, 1.0)] and c.radius == 2.0
    for x in (3.0, 5.0, 7.0):
        c.close((x, 1.0))
    assert c.points == [(3.0, 1.0), (5.0, 1.0), (7.0, 1.0)]
    assert c.radius == 3.5  # 2 + 1 + 1 = 4, at most 3.5
    c.new_target()
    assert c.points == [] and c.radius == 0.0
    late = ClosedWays(msgspec.structs.replace(PARAMS, after=2))
    late.close((1.0, 1.0))
    late.close((3.0, 1.0))
    assert late.radius == 0.0  # two doors found closed: ordinary exploring
    late.close((5.0, 1.0))
    assert late.radius == 2.0


def test_a_route_moved_over_is_not_closed_one_that_keeps_away_is() -> None:
    c = ClosedWays(PARAMS)
    c.judge((5.0, 5.0), np.array([[0.0, 4.0], [10.0, 4.0]]))  # 1 m off: moved over
    assert c.points == []
    c.judge((5.0, 5.0), np.array([[0.0, 0.0], [10.0, 0.0]]))  # 5 m off: another way
    assert c.points == [(5.0, 5.0)]
    assert passes_within(np.array([[0.0, 0.0], [10.0, 0.0]]), (5.0, 3.0)) == 3.0


def test_the_blocking_point_is_where_the_leg_meets_the_wall() -> None:
    grid = wall_grid([(5.0, 0.0, 5.0, 12.0)])
    x, y = blocking_point(grid, (1.0, 6.0), (9.0, 6.0), 0.4)
    assert abs(x - 5.0) < 0.25 and y == 6.0


def test_only_unseen_unblocked_floor_near_a_closed_place_costs_more() -> None:
    grid = wall_grid([(0.0, 6.0, 20.0, 6.0)])
    grid.observed[grid.index(10.0, 4.0)] = True  # a seen free cell near the place
    base = np.ones(grid.nx * grid.ny, dtype=np.float32)
    blocked = grid.index(10.0, 6.0)
    base[blocked] = -1.0
    c = ClosedWays(PARAMS)
    c.close((10.0, 5.0))
    c.penalise(base, grid)
    assert base[grid.index(10.0, 3.5)] == 11.0  # unseen, 1.5 m away
    assert base[grid.index(10.0, 4.0)] == 1.0  # seen
    assert base[blocked] == -1.0  # a wall stays a wall
    assert base[grid.index(13.0, 5.0)] == 1.0  # beyond the radius
    c.close((16.0, 5.0))  # two places overlap: a cell near both pays once
    base[:] = 1.0
    c.penalise(base, grid)
    assert base[grid.index(13.0, 5.0)] == 11.0 and base.max() == 11.0


def test_a_plan_takes_the_far_door_once_the_near_one_was_found_closed() -> None:
    """A wall along y = 6 with two doors, at x = 5 and x = 15; the robot below at (4, 2),
    the target above at (6, 11). Nothing above the wall has been seen: the near door is the
    freespace guess. Once a route through it was found closed just above it, the plan goes
    by the far door."""
    wall = [(-20.0, 6.0, 4.4, 6.0), (5.6, 6.0, 14.4, 6.0), (15.6, 6.0, 40.0, 6.0)]
    here, target = (4.0, 2.0), (6.0, 11.0)
    reach = Reach(0.3845, PLAN.robot_radius, PLAN.target_radius)

    def door(closed: ClosedWays | None) -> float:
        grid = wall_grid(wall)
        planner = Planner(TIER2, reach, np.random.default_rng(0))
        planned = planner.plan(grid, here, target, None, "blocked", [], closed)
        assert planned is not None
        pts = planned.route.points
        crossing = np.argmax(pts[:, 1] > 6.0)
        a, b = pts[crossing - 1], pts[crossing]
        return float(a[0] + (6.0 - a[1]) / (b[1] - a[1]) * (b[0] - a[0]))

    assert abs(door(None) - 5.0) < 0.6
    closed = ClosedWays(ClosedParams(cost=10.0, radius=3.0, growth=0.0))
    closed.close((5.0, 7.0))
    assert abs(door(closed) - 15.0) < 0.6

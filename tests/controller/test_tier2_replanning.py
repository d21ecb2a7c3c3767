"""The blocked test of tier2/replanning.py agrees with the route it was planned with: a leg
planned through a passage tighter than the drive corridor is not blocked at once, only when a
wall seen since planning closes it further."""

from __future__ import annotations

import math

import numpy as np

from services.controller.profile import load_controller_profile
from services.controller.tier2.follower import Follower
from services.controller.tier2.grid import GridMap
from services.controller.tier2.replanning import Replanning
from services.controller.tier2.route import Route

PLAN = load_controller_profile("plan")
assert PLAN.tier2 is not None
TIER2 = PLAN.tier2
#: Made-up measures with the drive corridor wider than the lethal margin, so that a passage
#: can lie between the two.
DRIVE, LETHAL = 0.5, 0.3
HERE = (5.0, 6.0)
Wall = tuple[float, float, float, float]


def see(grid: GridMap, walls: list[Wall]) -> None:
    """The grid sees these walls (sampled every 2 cm)."""
    for ax, ay, bx, by in walls:
        t = np.linspace(0.0, 1.0, max(2, math.ceil(math.dist((ax, ay), (bx, by)) / 0.02)))
        grid.add_wall_points(ax + t * (bx - ax), ay + t * (by - ay))


def gap_in_a_wall() -> tuple[GridMap, Follower, Replanning]:
    """A wall across x = 10 with a 0.8 m gap at y = 6, and a route through it, planned."""
    grid = GridMap(TIER2.grid, TIER2.cost.cost_radius, (0.0, 0.0, 20.0, 12.0))
    see(grid, [(10.0, 0.0, 10.0, 5.6), (10.0, 6.4, 10.0, 12.0)])
    follower = Follower(TIER2.follow, LETHAL)
    follower.follow(Route(np.array([HERE, (10.0, 6.0), (15.0, 6.0)]), ("",)))
    replanning = Replanning(TIER2.replan, DRIVE, LETHAL)
    replanning.planned((15.0, 6.0))
    replanning.route_planned(follower, grid)
    return grid, follower, replanning


def test_a_route_through_a_passage_tighter_than_the_corridor_is_not_blocked_at_once() -> None:
    grid, follower, replanning = gap_in_a_wall()
    assert LETHAL < grid.clearance(HERE, (10.0, 6.0)) < DRIVE  # the passage lies between
    assert replanning.reason(HERE, (15.0, 6.0), follower, grid) == ""
    assert replanning.closed_at is None


def test_a_wall_seen_since_planning_in_the_passage_blocks_the_route() -> None:
    grid, follower, replanning = gap_in_a_wall()
    see(grid, [(10.0, 5.6, 10.0, 5.85)])  # the gap's lower side was nearer than it looked
    assert replanning.reason(HERE, (15.0, 6.0), follower, grid) == "blocked"
    assert replanning.closed_at is not None
    assert math.dist(replanning.closed_at, (10.0, 6.0)) < 0.3


def test_a_wall_seen_across_an_open_route_blocks_it_down_to_the_corridor() -> None:
    grid = GridMap(TIER2.grid, TIER2.cost.cost_radius, (0.0, 0.0, 20.0, 12.0))
    follower = Follower(TIER2.follow, LETHAL)
    follower.follow(Route(np.array([HERE, (15.0, 6.0)]), ()))
    replanning = Replanning(TIER2.replan, DRIVE, LETHAL)
    replanning.planned((15.0, 6.0))
    replanning.route_planned(follower, grid)
    see(grid, [(10.0, 6.6, 10.0, 12.0)])  # 0.6 m off the route: the corridor still fits
    assert replanning.reason(HERE, (15.0, 6.0), follower, grid) == ""
    see(grid, [(10.0, 6.4, 10.0, 6.6)])  # 0.4 m off: narrower than the corridor
    assert replanning.reason(HERE, (15.0, 6.0), follower, grid) == "blocked"

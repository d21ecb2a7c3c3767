"""The plan profile on a floor where the freespace guess keeps failing: a corridor with a row
of rooms along it, each room's back wall hidden behind a screen, and the target beyond the
rooms, reached only by the connector at the corridor's far end. Every door looks like the
way until its room is entered; without a memory of the ways found closed the planner tries
them back and forth and never gets there in the budget (tier2/closed.py)."""

from __future__ import annotations

import numpy as np

from common.records import Pose
from services.controller.offline import navigate
from services.sim.world import World

Wall = tuple[float, float, float, float]


def rooms_world(rooms: int = 10, width: float = 4.0, door: float = 1.2) -> World:
    """A corridor (y 0-2) below `rooms` rooms (y 2-6, doors in their front walls, a screen
    inside each); above them a second corridor (y 6-9), joined to the first only by a
    connector (x beyond the rooms). The robot starts in the lower corridor, the target is
    in the upper one, just above the robot's side of the rooms."""
    walls: list[Wall] = []
    end = rooms * width
    walls += [(0, 0, end + 2, 0), (end + 2, 0, end + 2, 9), (0, 9, end + 2, 9), (0, 0, 0, 9)]
    for k in range(rooms):
        x0 = k * width
        centre = x0 + width / 2
        walls += [(x0, 2, centre - door / 2, 2), (centre + door / 2, 2, x0 + width, 2)]
        if k > 0:
            walls.append((x0, 2, x0, 6))
        walls.append((x0 + 0.6, 3.4, x0 + width - 1.2, 3.4))  # hides the back wall
    walls += [(end, 2, end, 6), (0, 6, end, 6)]
    start = Pose(14.0, 1.0, 0.0)
    bounds = (-1.0, -1.0, end + 3, 10.0)
    return World("rooms", "test", bounds, np.array(walls, float), start, {"default": [(12, 7.5)]})


def test_a_target_behind_a_row_of_closed_rooms_is_reached_by_the_one_way_round() -> None:
    world = rooms_world()
    outcome = navigate(world, world.targets("default"), "plan", 1, limit=1000)
    assert outcome.collisions == 0
    assert outcome.outcomes == ["reached"], (outcome.decisions, dict(outcome.replans))

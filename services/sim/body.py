"""The Freight's body in pymunk: a disc among static wall segments that it may not cross.

Motion is stepped at a fixed time step. Before each step a swept-disc query (pymunk's
segment query with the robot's radius) finds the first wall contact on the way, so the
robot stops touching the wall and never tunnels through it, however thin the wall.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pymunk

from common.records import Pose

#: Stop this far short of contact, so that the next query does not start inside a wall.
CONTACT_GAP = 1e-4


@dataclass(frozen=True)
class Motion:
    """What one executed action did."""

    moved: float
    turned: float
    collided: bool
    duration: float


class Body:
    """A disc robot; `drive` and `turn` change its pose, nothing else does."""

    def __init__(
        self,
        walls: npt.NDArray[np.float64],
        radius: float,
        *,
        time_step: float = 0.05,
        max_speed: float = 1.0,
        turn_rate: float = 1.5,
    ) -> None:
        self.radius = radius
        self.time_step = time_step
        self.max_speed = max_speed
        self.turn_rate = turn_rate
        self.space = pymunk.Space()
        static = self.space.static_body
        self._walls = [
            pymunk.Segment(static, (float(a), float(b)), (float(c), float(d)), 0.0)
            for a, b, c, d in walls
        ]
        self.space.add(*self._walls)
        self.body = pymunk.Body(1.0, math.inf, body_type=pymunk.Body.KINEMATIC)
        self.shape = pymunk.Circle(self.body, radius)
        self.shape.filter = pymunk.ShapeFilter(categories=0b10, mask=0b01)
        for wall in self._walls:
            wall.filter = pymunk.ShapeFilter(categories=0b01, mask=0b10)
        self.space.add(self.body, self.shape)
        self._walls_only = pymunk.ShapeFilter(mask=0b01)
        self.theta = 0.0

    @property
    def pose(self) -> Pose:
        x, y = self.body.position
        return Pose(float(x), float(y), self.theta)

    def place(self, pose: Pose) -> None:
        self.body.position = (pose.x, pose.y)
        self.theta = wrap_angle(pose.theta)
        self.space.reindex_shapes_for_body(self.body)

    def clearance(self) -> float:
        """Distance from the robot's centre to the nearest wall (inf if none within 100 m)."""
        hit = self.space.point_query_nearest(self.body.position, 100.0, self._walls_only)
        return math.inf if hit is None else float(hit.distance)

    def turn(self, angle: float) -> Motion:
        """Turn in place by exactly `angle` (positive: left, counter-clockwise)."""
        steps = max(1, math.ceil(abs(angle) / (self.turn_rate * self.time_step) - 1e-9))
        self.theta = wrap_angle(self.theta + angle)
        return Motion(moved=0.0, turned=angle, collided=False, duration=steps * self.time_step)

    def drive(self, distance: float, speed: float | None = None) -> Motion:
        """Drive forward up to `distance`, stepping at the time step; stop at first contact."""
        speed = min(speed or self.max_speed, self.max_speed)
        ux, uy = math.cos(self.theta), math.sin(self.theta)
        per_step = speed * self.time_step
        moved = 0.0
        duration = 0.0
        collided = False
        while moved < distance - 1e-12:
            step = min(per_step, distance - moved)
            x, y = self.body.position
            end = (x + ux * step, y + uy * step)
            hit = self.space.segment_query_first((x, y), end, self.radius, self._walls_only)
            if hit is not None:
                advance = max(0.0, step * hit.alpha - CONTACT_GAP)
                self.body.position = (x + ux * advance, y + uy * advance)
                moved += advance
                duration += self.time_step * (advance / per_step)
                collided = True
                break
            self.body.position = end
            moved += step
            duration += self.time_step * (step / per_step)
        self.space.reindex_shapes_for_body(self.body)
        return Motion(moved=moved, turned=0.0, collided=collided, duration=duration)


def wrap_angle(angle: float) -> float:
    """The same direction in (-pi, pi]."""
    wrapped = math.remainder(angle, math.tau)
    return math.pi if wrapped == -math.pi else wrapped

"""The Robot contract (after Gymnasium's `core.py`): what the controller needs of a Freight,
whether it is the simulator in this process or the sim service over Zenoh."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from common.actions import Action
from common.records import ActResult, LaserGeometry, Pose, SensorState


class Robot(Protocol):
    """A robot to drive: reset it, act, sense, and ask what it would sense elsewhere."""

    @property
    def laser(self) -> LaserGeometry:
        """The geometry of its scans."""
        ...

    def reset(self, pose: Pose | None = None) -> SensorState:
        """Put it at `pose` (None: the world's start); what it senses there."""
        ...

    def act(self, action: Action, meanwhile: Callable[[], None] | None = None) -> ActResult:
        """Carry out one action; how it went and what it senses after. `meanwhile` is called
        once, when the action is under way (a remote robot: while it carries it out)."""
        ...

    def sense(self) -> SensorState:
        """What it senses now (the state after its last action or reset)."""
        ...

    def scan_at(self, pose: Pose) -> SensorState:
        """What it would sense at `pose`, without moving."""
        ...

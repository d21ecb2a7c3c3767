"""The wire records about people: what the robot's detector reports, the simulator's ground
truth (for metrics and the live view only), contacts, and the crowd model the learner keeps.

The controller and the learner only ever see `PeopleSeen`: people its laser could see, as a
real robot's detector reports them. `PeopleTruth` never reaches a decision.
"""

from __future__ import annotations

import math
from typing import Final

import msgspec

# The detector's report and a contact travel inside a SensorState, an ActResult and a
# DecisionRecord, so they are defined with those; they belong to this page all the same.
from common.records import (
    Contact,
    ContactKind,
    PeopleSeen,
    PersonSeen,
    Record,
    check_point,
)

__all__ = [
    "FLOW_DIRECTIONS",
    "FLOW_NAMES",
    "Contact",
    "ContactKind",
    "CrowdModel",
    "PeopleSeen",
    "PeopleTruth",
    "PersonSeen",
    "PersonTruth",
]

#: The eight flow directions of the crowd model, counter-clockwise from +x, pi/4 apart.
FLOW_DIRECTIONS: Final = 8
FLOW_NAMES: Final = (
    "east",
    "north-east",
    "north",
    "north-west",
    "west",
    "south-west",
    "south",
    "south-east",
)


class PersonTruth(msgspec.Struct, frozen=True, array_like=True):
    """One person as the simulator has them, written [id, x, y, heading, speed, radius]."""

    id: int
    x: float
    y: float
    heading: float
    speed: float
    radius: float


class PeopleTruth(Record, tag="people_truth"):
    """Every person on the floor at `time`: for metrics and the live view, never for deciding."""

    time: float
    people: list[PersonTruth] = msgspec.field(default_factory=list)


class CrowdModel(Record, tag="crowd_model"):
    """The crowd model learned from what the robot perceived: a grid of `width` x `height`
    cells of `cell` m from (origin_x, origin_y), row-major (cell (i, j) covers x from
    origin_x + j * cell). Per cell: density (people per exposure), risk (people within reach
    of the robot per visit), flow (people walking each of the 8 directions per exposure,
    `FLOW_DIRECTIONS` values a cell), and the evidence behind them: exposures (density's and
    flow's), visits (risk's) and the people seen walking (flow's): what the model-seeking
    Advisors read as certainty."""

    origin_x: float
    origin_y: float
    cell: float
    width: int
    height: int
    learner: str = "counts"
    density: list[float] = msgspec.field(default_factory=list)
    risk: list[float] = msgspec.field(default_factory=list)
    flow: list[float] = msgspec.field(default_factory=list)
    exposures: list[float] = msgspec.field(default_factory=list)
    visits: list[float] = msgspec.field(default_factory=list)
    seen: list[float] = msgspec.field(default_factory=list)
    #: Changes a change detector found per cell (CUSUM), else all zero.
    changes: list[int] = msgspec.field(default_factory=list)
    #: Observations learned from so far, and the simulated time of the last.
    observations: int = 0
    time: float = 0.0
    revision: int = 0

    def __post_init__(self) -> None:
        check_point("origin", self.origin_x, self.origin_y)
        if not (math.isfinite(self.cell) and self.cell > 0):
            raise ValueError(f"cell: {self.cell!r} is not a positive cell size")
        n = self.width * self.height
        if self.width < 0 or self.height < 0:
            raise ValueError(f"width, height: {self.width} x {self.height} is no grid")
        for name in ("density", "risk", "exposures", "visits", "seen", "changes"):
            got = len(getattr(self, name))
            if got not in (0, n):
                raise ValueError(f"{name}: {got} values for a grid of {n} cells")
        if len(self.flow) not in (0, n * FLOW_DIRECTIONS):
            raise ValueError(
                f"flow: {len(self.flow)} values; a grid of {n} cells needs {n * FLOW_DIRECTIONS}"
            )

    @property
    def learned(self) -> bool:
        """Whether anything has been observed yet (the model Advisors comment only then)."""
        return self.observations > 0

    def cell_index(self, x: float, y: float) -> int | None:
        """The row-major index of the cell holding (x, y), or None off the grid."""
        j = math.floor((x - self.origin_x) / self.cell)
        i = math.floor((y - self.origin_y) / self.cell)
        if 0 <= i < self.height and 0 <= j < self.width:
            return i * self.width + j
        return None

"""The spatial model as the Advisors query it (docs/semaforr.md §5.9), indexed once per revision
so that a decision's cost stays bounded as the model grows."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from common.records import SpatialModel
from services.spatial_model.skeleton import neighbours

FloatArray = npt.NDArray[np.float64]
TAU = 2 * math.pi
#: Points whose region a ModelIndex remembers at most.
REGIONS_AT_KEPT = 8


def smallest_arc(angles: list[float]) -> float:
    """The shortest arc of the circle that holds every angle (handles spans across 0)."""
    if len(angles) < 2:
        return 0.0
    ordered = sorted(a % TAU for a in angles)
    gaps = [b - a for a, b in itertools.pairwise(ordered)]
    gaps.append(TAU - (ordered[-1] - ordered[0]))
    return TAU - max(gaps)


@dataclass(frozen=True)
class DoorGeometry:
    region: int
    start_angle: float
    end_angle: float
    start: tuple[float, float]
    end: tuple[float, float]
    strength: int


@dataclass
class ModelIndex:
    """Arrays and adjacency derived from one model revision."""

    model: SpatialModel
    centres: FloatArray = field(init=False)
    radii: FloatArray = field(init=False)
    door_counts: FloatArray = field(init=False)
    exit_counts: npt.NDArray[np.int64] = field(init=False)
    nbrs: list[list[int]] = field(init=False)
    dead_end: list[bool] = field(init=False)
    doors: list[list[DoorGeometry]] = field(init=False)
    #: The last few points' regions: Enter, Exit and Unlikely each ask the robot's and the
    #: target's every decision (bounded by REGIONS_AT_KEPT).
    _regions_at: dict[tuple[float, float], int] = field(
        init=False, default_factory=dict, repr=False
    )

    def __post_init__(self) -> None:
        regions = self.model.regions
        self.centres = np.array([(r.x, r.y) for r in regions], dtype=np.float64).reshape(-1, 2)
        self.radii = np.array([r.r for r in regions], dtype=np.float64)
        self.door_counts = np.array([len(r.doors) for r in regions], dtype=np.float64)
        self.exit_counts = np.array([len(r.exits) for r in regions], dtype=np.int64)
        self.nbrs = neighbours(self.model.skeleton, len(regions))
        self.dead_end = []
        self.doors = []
        for i, r in enumerate(regions):
            angles = [math.atan2(e.y - r.y, e.x - r.x) for e in r.exits]
            # Based on exits and their spread, not on doors: a corridor crossed once has two
            # lone exits on opposite sides and is no dead end (docs/semaforr.md §9.8).
            self.dead_end.append(
                len(r.exits) <= 1 or smallest_arc(angles) < self.model.dead_end_spread
            )
            geometry = []
            for d in r.doors:
                s, e = r.exits[d.start], r.exits[d.end]
                start = math.atan2(s.y - r.y, s.x - r.x) % TAU
                end = math.atan2(e.y - r.y, e.x - r.x) % TAU
                geometry.append(DoorGeometry(i, start, end, (s.x, s.y), (e.x, e.y), d.strength))
            self.doors.append(geometry)

    @property
    def revision(self) -> int:
        return self.model.revision

    @property
    def total_doors(self) -> int:
        return int(self.door_counts.sum())

    def region_of(self, x: float, y: float) -> int:
        """The first region whose circle strictly holds (x, y), or -1."""
        found = self._regions_at.get((x, y))
        if found is not None:
            return found
        if not len(self.radii):
            return -1
        inside = np.hypot(self.centres[:, 0] - x, self.centres[:, 1] - y) < self.radii
        found = int(np.argmax(inside)) if inside.any() else -1
        if len(self._regions_at) >= REGIONS_AT_KEPT:
            self._regions_at.clear()
        self._regions_at[(x, y)] = found
        return found

    def contains(self, region: int, x: float, y: float) -> bool:
        """Whether (x, y) lies strictly inside the region's circle."""
        cx, cy = self.centres[region]
        return bool(np.hypot(x - cx, y - cy) < self.radii[region])

    def boundary_gap(self, px: FloatArray, py: FloatArray, region: int) -> FloatArray:
        """|p - C| - r for each point: negative inside the region."""
        cx, cy = self.centres[region]
        return np.asarray(np.hypot(px - cx, py - cy) - self.radii[region], dtype=np.float64)

    def door_distance(self, px: FloatArray, py: FloatArray, door: DoorGeometry) -> FloatArray:
        """dd(p, D): within the door's arc (taken circularly) the distance to the circle,
        else the distance to the nearer end exit."""
        cx, cy = self.centres[door.region]
        angle = np.arctan2(py - cy, px - cx) % TAU
        span = (door.end_angle - door.start_angle) % TAU
        within = ((angle - door.start_angle) % TAU) <= span
        radial = np.hypot(px - cx, py - cy) - self.radii[door.region]
        ends = np.minimum(
            np.hypot(px - door.start[0], py - door.start[1]),
            np.hypot(px - door.end[0], py - door.end[1]),
        )
        return np.asarray(np.where(within, radial, ends), dtype=np.float64)

    def conveyor_counts(self, px: FloatArray, py: FloatArray) -> FloatArray:
        cell = self.model.conveyor_cell
        counts = self.model.conveyors
        return np.array(
            [
                counts.get(f"{math.floor(x / cell)},{math.floor(y / cell)}", 0)
                for x, y in zip(px, py, strict=True)
            ],
            dtype=np.float64,
        )

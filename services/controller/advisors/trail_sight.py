"""What each trail marker's scan saw, kept between model revisions: the Trailer asks of
every marker whether it sees the new target, and a marker's beam endpoints are the same
for as long as its trail is (trails are only ever appended), so they are worked out once."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from common.records import LaserGeometry, Marker, Trail
from services.controller.advisors.base import FloatArray
from services.controller.perception import Scan

#: Markers judged at once: a trail that sees the target early stops after one block, and
#: no array grows past this many x the beams.
MARKERS_AT_ONCE = 16


def marker_scan(m: Marker, laser: LaserGeometry) -> Scan:
    """A marker's scan, as the controller reads its own."""
    return Scan(
        m.x,
        m.y,
        m.theta,
        np.asarray(m.ranges, dtype=np.float64),
        laser.angle_min,
        laser.angle_increment,
        laser.range_max,
    )


@dataclass(frozen=True)
class TrailSight:
    """One trail's markers as arrays: positions, every beam's endpoint and its length from
    the marker (one row per marker)."""

    xs: FloatArray
    ys: FloatArray
    ex: FloatArray
    ey: FloatArray
    reach: FloatArray

    @classmethod
    def of(cls, trail: Trail, laser: LaserGeometry) -> TrailSight:
        scans = [marker_scan(m, laser) for m in trail.markers]
        # Rows are as long as the longest scan; a shorter one (a model from elsewhere may
        # hold any) is padded with NaN, which no comparison counts as seen.
        beams = max((scan.n for scan in scans), default=0)
        ex, ey, reach = (np.full((len(scans), beams), np.nan) for _ in range(3))
        for k, scan in enumerate(scans):
            ends = scan.endpoints
            ex[k, : scan.n], ey[k, : scan.n] = ends
            reach[k, : scan.n] = np.hypot(ends[0] - scan.x, ends[1] - scan.y)
        xs = np.array([m.x for m in trail.markers], dtype=np.float64)
        ys = np.array([m.y for m in trail.markers], dtype=np.float64)
        return cls(xs, ys, ex, ey, reach)

    def first_seeing(self, bx: float, by: float, epsilon: float) -> int:
        """The first marker whose scan sees B (Scan.can_see_point, the same arithmetic
        element by element, so the same answer), or -1."""
        for lo in range(0, len(self.xs), MARKERS_AT_ONCE):
            hi = lo + MARKERS_AT_ONCE
            xs, ys = self.xs[lo:hi], self.ys[lo:hi]
            ab = np.array([math.hypot(bx - x, by - y) for x, y in zip(xs, ys, strict=True)])
            ab = ab.reshape(-1, 1)
            be = np.hypot(self.ex[lo:hi] - bx, self.ey[lo:hi] - by)
            hits = np.flatnonzero(((ab + be - self.reach[lo:hi]) < epsilon).any(axis=1))
            if len(hits):
                return lo + int(hits[0])
        return -1


@dataclass
class TrailSights:
    """The sights of the current model's trails, by trail: one a newer revision still holds
    (the very same Trail, under the same laser) is not worked out again. Bounded: one per
    trail of the latest model asked about."""

    _laser: LaserGeometry | None = None
    _kept: list[tuple[Trail, TrailSight]] = field(default_factory=list)

    def of(self, trails: list[Trail], laser: LaserGeometry) -> list[TrailSight]:
        kept = self._kept if laser == self._laser else []
        fresh = [
            (trail, kept[t][1] if t < len(kept) and kept[t][0] is trail else None)
            for t, trail in enumerate(trails)
        ]
        self._kept = [(trail, sight or TrailSight.of(trail, laser)) for trail, sight in fresh]
        self._laser = laser
        return [sight for _, sight in self._kept]

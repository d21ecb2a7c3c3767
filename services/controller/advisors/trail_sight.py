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

#: Markers judged at once: a trail that sees the target early stops after one block.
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
class _Block:
    """Consecutive markers with scans of one length (at most MARKERS_AT_ONCE): their
    positions, every beam's endpoint and its length from the marker, a row per marker."""

    first: int
    xs: FloatArray
    ys: FloatArray
    ex: FloatArray
    ey: FloatArray
    reach: FloatArray

    def first_seeing(self, bx: float, by: float, epsilon: float) -> int:
        ab = np.array([math.hypot(bx - x, by - y) for x, y in zip(self.xs, self.ys, strict=True)])
        be = np.hypot(self.ex - bx, self.ey - by)
        hits = np.flatnonzero(((ab.reshape(-1, 1) + be - self.reach) < epsilon).any(axis=1))
        return self.first + int(hits[0]) if len(hits) else -1


def _block(first: int, scans: list[Scan]) -> _Block:
    ends = [scan.endpoints for scan in scans]
    ex = np.array([e[0] for e in ends]).reshape(len(scans), -1)
    ey = np.array([e[1] for e in ends]).reshape(len(scans), -1)
    reach = np.array([np.hypot(e[0] - s.x, e[1] - s.y) for e, s in zip(ends, scans, strict=True)])
    xs = np.array([s.x for s in scans], dtype=np.float64)
    ys = np.array([s.y for s in scans], dtype=np.float64)
    return _Block(first, xs, ys, ex, ey, reach.reshape(len(scans), -1))


@dataclass(frozen=True)
class TrailSight:
    """One trail's markers in blocks. A model from elsewhere may hold scans of any length:
    a block holds scans of one length only, so nothing is padded and a sight is never
    larger than the scans it is made of."""

    xs: FloatArray
    ys: FloatArray
    blocks: tuple[_Block, ...]

    @classmethod
    def of(cls, trail: Trail, laser: LaserGeometry) -> TrailSight:
        scans = [marker_scan(m, laser) for m in trail.markers]
        blocks: list[_Block] = []
        lo = 0
        for k in range(1, len(scans) + 1):
            if k == len(scans) or k - lo == MARKERS_AT_ONCE or scans[k].n != scans[lo].n:
                blocks.append(_block(lo, scans[lo:k]))
                lo = k
        xs = np.array([m.x for m in trail.markers], dtype=np.float64)
        ys = np.array([m.y for m in trail.markers], dtype=np.float64)
        return cls(xs, ys, tuple(blocks))

    def first_seeing(self, bx: float, by: float, epsilon: float) -> int:
        """The first marker whose scan sees B (Scan.can_see_point, the same arithmetic
        element by element, so the same answer), or -1."""
        for block in self.blocks:
            j = block.first_seeing(bx, by, epsilon)
            if j >= 0:
                return j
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

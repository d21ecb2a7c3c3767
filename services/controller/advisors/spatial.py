"""The six spatial-model Advisors (docs/semaforr.md §4.3), over a ModelIndex. Each abstains
(returns None) while there is no model or its commenting condition fails."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from services.controller.advisors.base import Advisor, FloatArray
from services.controller.advisors.trail_sight import TrailSights
from services.controller.perception import Scan
from services.controller.situation import Situation
from services.spatial_model.queries import ModelIndex


def _index(s: Situation) -> ModelIndex | None:
    return s.model if s.model is not None and s.model.model.regions else None


def _away(s: Situation) -> tuple[ModelIndex, int, int] | None:
    """(model, the robot's region, the target's region) when the robot stands in a region
    that does not hold the target: the case Enter, Exit and Unlikely speak to."""
    index = _index(s)
    if index is None:
        return None
    here, goal = index.region_of(s.scan.x, s.scan.y), index.region_of(*s.target)
    if here < 0 or here == goal:
        return None
    return index, here, goal


@dataclass(frozen=True)
class Access:
    """Go to a region with many doors: sum of ndoors(R) / max(1, |p - C_R| - r_R)."""

    name: str = "Access"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        index = _index(s)
        if index is None or index.total_doors == 0:
            return None
        d = (
            np.hypot(
                s.px[:, None] - index.centres[None, :, 0], s.py[:, None] - index.centres[None, :, 1]
            )
            - index.radii[None, :]
        )
        return np.asarray((index.door_counts[None, :] / np.maximum(1.0, d)).sum(axis=1))


@dataclass(frozen=True)
class Convey:
    """Go to frequent, distant conveyors: |p - c| * G(p)."""

    name: str = "Convey"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        index = _index(s)
        if index is None or not index.model.conveyors:
            return None
        far = np.hypot(s.px - s.scan.x, s.py - s.scan.y)
        return np.asarray(far * index.conveyor_counts(s.px, s.py))


@dataclass(frozen=True)
class Enter:
    """Go into the target's region: toward the boundary of a neighbouring region holding T."""

    name: str = "Enter"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        away = _away(s)
        if away is None or away[2] < 0 or away[0].exit_counts[away[1]] == 0:
            return None
        index, here, _ = away
        v = np.zeros(len(s.candidates))
        tx, ty = s.target
        for n in index.nbrs[here]:
            if index.contains(n, tx, ty):
                v -= np.abs(index.boundary_gap(s.px, s.py, n))
        return v


@dataclass(frozen=True)
class Exit:
    """Leave a region without the target: str(D) / max(0.1, |dd(p, D)|) for the nearest door."""

    name: str = "Exit"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        away = _away(s)
        if away is None or not away[0].doors[away[1]]:
            return None
        index, here, _ = away
        distances = np.array(
            [np.abs(index.door_distance(s.px, s.py, d)) for d in index.doors[here]]
        )
        strengths = np.array([d.strength for d in index.doors[here]], dtype=np.float64)
        nearest = np.argmin(distances, axis=0)
        columns = np.arange(len(s.candidates))
        return np.asarray(strengths[nearest] / np.maximum(0.1, distances[nearest, columns]))


@dataclass(frozen=True)
class Unlikely:
    """Avoid dead-end regions: -sum over neighbouring dead ends without T of 1 / ||p-C| - r|."""

    name: str = "Unlikely"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        away = _away(s)
        if away is None or away[0].exit_counts[away[1]] == 0:
            return None
        index, here, _ = away
        v = np.zeros(len(s.candidates))
        tx, ty = s.target
        for n in index.nbrs[here]:
            if index.dead_end[n] and not index.contains(n, tx, ty):
                v -= 1.0 / np.maximum(0.1, np.abs(index.boundary_gap(s.px, s.py, n)))
        return v


def sees_segment(scan: Scan, a: tuple[float, float], b: tuple[float, float]) -> bool:
    """canSeeSegment: some beam, from the robot to its endpoint, crosses segment a-b."""
    ex, ey = scan.endpoints
    rx, ry = ex - scan.x, ey - scan.y
    sx, sy = b[0] - a[0], b[1] - a[1]
    denom = rx * sy - ry * sx
    qx, qy = a[0] - scan.x, a[1] - scan.y
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qx * sy - qy * sx) / denom
        u = (qx * ry - qy * rx) / denom
    return bool(((np.abs(denom) > 1e-12) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)).any())


#: Segments judged at once by `segments_seen` (bounds its arrays: this many x the beams).
_SEGMENTS_AT_ONCE = 256


def segments_seen(scan: Scan, points: FloatArray) -> npt.NDArray[np.bool_]:
    """`sees_segment` for every segment of a polyline (points: N x 2) in one pass over the
    beams: the same arithmetic element by element, so the same answers, without a Python
    loop over the segments (the Trailer asks it of every trail every decision until one
    qualifies)."""
    ex, ey = scan.endpoints
    rx, ry = (ex - scan.x)[None, :], (ey - scan.y)[None, :]
    seen = np.zeros(max(len(points) - 1, 0), dtype=bool)
    for lo in range(0, len(seen), _SEGMENTS_AT_ONCE):
        a = points[lo : lo + _SEGMENTS_AT_ONCE + 1]
        sx, sy = (a[1:, 0] - a[:-1, 0])[:, None], (a[1:, 1] - a[:-1, 1])[:, None]
        qx, qy = (a[:-1, 0] - scan.x)[:, None], (a[:-1, 1] - scan.y)[:, None]
        denom = rx * sy - ry * sx
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (qx * sy - qy * sx) / denom
            u = (qx * ry - qy * rx) / denom
        crossed = (np.abs(denom) > 1e-12) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
        seen[lo : lo + len(a) - 1] = crossed.any(axis=1)
    return seen


@dataclass(frozen=True)
class TrailsSeeing:
    """The trails of one model revision some marker of which sees one target: their indices
    in order, the first such marker of each, and all their markers' positions in one
    polyline (trail k's segments are `starts[k]` to `starts[k] + len - 2`; the segment
    joining one trail to the next is no segment of either)."""

    revision: int
    target: tuple[float, float]
    trails: tuple[int, ...] = ()
    first: tuple[int, ...] = ()
    starts: tuple[int, ...] = ()
    lengths: tuple[int, ...] = ()
    points: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))


def trails_seeing(
    index: ModelIndex, target: tuple[float, float], epsilon: float, sights: TrailSights
) -> TrailsSeeing:
    """Which trails see `target` from which marker first: asked once per revision and
    target, not of every trail every decision until one qualifies."""
    laser = index.model.laser
    if laser is None:  # a model without its scans' geometry cannot say what was seen
        return TrailsSeeing(index.revision, target)
    trails: list[int] = []
    first: list[int] = []
    polylines: list[FloatArray] = []
    for t, sight in enumerate(sights.of(index.model.trails, laser)):
        j = sight.first_seeing(*target, epsilon)
        if j >= 0:
            trails.append(t)
            first.append(j)
            polylines.append(np.stack([sight.xs, sight.ys], axis=1))
    lengths = [len(p) for p in polylines]
    starts = np.cumsum([0, *lengths[:-1]]).tolist() if lengths else []
    points = np.concatenate(polylines) if polylines else np.zeros((0, 2))
    return TrailsSeeing(
        index.revision, target, tuple(trails), tuple(first), tuple(starts), tuple(lengths), points
    )


@dataclass
class Trailer:
    """Follow a remembered trail toward the target: -|p - m*|, m* its furthest visible marker.
    The trail is chosen once per target, the first decision one qualifies
    (docs/semaforr.md §5.6)."""

    name: str = "Trailer"
    turns_only: bool = False
    #: How near its line of sight a point may pass a wall and still count as seen (m; the
    #: profile's `trailer.visible_epsilon`).
    visible_epsilon: float = 0.05
    _chosen: tuple[int, bool] | None = field(default=None, repr=False)
    #: The trails seeing the current target in the current model (one kept: bounded).
    _seeing: TrailsSeeing | None = field(default=None, repr=False)
    #: What each trail's markers saw, kept while the model holds the trail.
    _sights: TrailSights = field(default_factory=TrailSights, repr=False)

    def reset(self) -> None:
        """A new target: no trail chosen."""
        self._chosen = None

    def _choose(self, s: Situation, index: ModelIndex) -> None:
        seeing = self._seeing
        if seeing is None or seeing.revision != index.revision or seeing.target != s.target:
            seeing = self._seeing = trails_seeing(
                index, s.target, self.visible_epsilon, self._sights
            )
        if not seeing.trails:
            return
        seen = segments_seen(s.scan, seeing.points)
        for k in range(len(seeing.trails) - 1, -1, -1):  # the last qualifying trail wins
            start = seeing.starts[k]
            hits = np.flatnonzero(seen[start : start + max(seeing.lengths[k] - 1, 0)])
            if len(hits):  # and its last qualifying segment
                self._chosen = (seeing.trails[k], seeing.first[k] > int(hits[-1]))
                return

    def values(self, s: Situation) -> FloatArray | None:
        index = _index(s)
        if index is None or not index.model.trails:
            return None
        if self._chosen is None:
            self._choose(s, index)
            if self._chosen is None:
                return None
        trail, forward = self._chosen
        if trail >= len(index.model.trails):
            return None
        markers = index.model.trails[trail].markers
        order = range(len(markers) - 1, 0, -1) if forward else range(len(markers))
        for k in order:
            m = markers[k]
            if s.scan.can_see_point(m.x, m.y, self.visible_epsilon):
                return np.asarray(-np.hypot(s.px - m.x, s.py - m.y))
        return np.zeros(len(s.candidates))


def spatial_advisors(names: tuple[str, ...], trailer_epsilon: float = 0.05) -> list[Advisor]:
    """The named spatial Advisors in order; a name no Advisor has is refused."""
    known: dict[str, Callable[[], Advisor]] = {
        "Access": Access,
        "Convey": Convey,
        "Enter": Enter,
        "Exit": Exit,
        "Trailer": lambda: Trailer(visible_epsilon=trailer_epsilon),
        "Unlikely": Unlikely,
    }
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"advisors.spatial: no Advisor {unknown[0]!r}; known: {', '.join(known)}")
    return [known[n]() for n in names]

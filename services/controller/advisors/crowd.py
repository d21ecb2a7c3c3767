"""The crowd Advisors (tier 3), with the formulas of the original's Tier3Advisor.cpp
(docs: shared spec crowds.md §3). They read what the robot perceives of people (the
detector's PeopleSeen, never the ground truth) and the learned crowd model; each comments
only while someone is perceived (the model Advisors: once a model has been learned).

A Situation does not carry people yet, so they judge a `CrowdSituation`: anything with the
Situation's pose, candidates and expected positions, plus `people` and `crowd`. Once
Situation has those two fields it is one, and these are Advisors as they stand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
import numpy.typing as npt

from common.people import FLOW_DIRECTIONS, CrowdModel, PeopleSeen
from services.controller.crowd_params import AdvisorParams, people_control

FloatArray = npt.NDArray[np.float64]


class Pose2(Protocol):
    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def theta(self) -> float: ...


class _Judged(Protocol):
    @property
    def scan(self) -> Pose2: ...
    @property
    def candidates(self) -> tuple[str, ...]: ...
    @property
    def px(self) -> FloatArray: ...
    @property
    def py(self) -> FloatArray: ...


class CrowdSituation(Protocol):
    """What the crowd Advisors read: Situation's scan (the pose), candidates and expected
    positions, and the people perceived and the crowd model."""

    @property
    def scan(self) -> Pose2: ...
    @property
    def candidates(self) -> tuple[str, ...]: ...
    @property
    def px(self) -> FloatArray: ...
    @property
    def py(self) -> FloatArray: ...
    @property
    def people(self) -> PeopleSeen | None: ...
    @property
    def crowd(self) -> CrowdModel | None: ...


@dataclass(frozen=True)
class At:
    x: float
    y: float
    theta: float


@dataclass(frozen=True)
class CrowdScene:
    """A CrowdSituation made by hand (tests) or from a Situation and what it lacks."""

    scan: Pose2
    candidates: tuple[str, ...]
    px: FloatArray
    py: FloatArray
    people: PeopleSeen | None = None
    crowd: CrowdModel | None = None

    @classmethod
    def of(
        cls,
        situation: _Judged,
        people: PeopleSeen | None,
        crowd: CrowdModel | None,
    ) -> CrowdScene:
        """A Situation (or anything with its pose, candidates and expected positions) with
        the people and crowd model it does not carry yet."""
        return cls(situation.scan, situation.candidates, situation.px, situation.py, people, crowd)


def _people(s: CrowdSituation) -> tuple[FloatArray, FloatArray] | None:
    """Positions (m, 2) and headings (m,) of the people perceived, or None: nobody."""
    if s.people is None or not s.people.people:
        return None
    seen = s.people.people
    return (
        np.array([(p.x, p.y) for p in seen], dtype=np.float64),
        np.array([p.heading for p in seen], dtype=np.float64),
    )


def _wrap(a: FloatArray) -> FloatArray:
    return np.asarray(np.remainder(a + np.pi, 2 * np.pi) - np.pi)


def headings(s: CrowdSituation) -> FloatArray:
    """Each candidate's heading: toward its expected position (a turn's look-ahead lies
    along its new heading), the current heading where it does not move."""
    dx, dy = s.px - s.scan.x, s.py - s.scan.y
    return np.asarray(np.where(np.hypot(dx, dy) > 1e-9, np.arctan2(dy, dx), s.scan.theta))


def _distances(s: CrowdSituation, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(candidates, people) distances from the expected positions, and (people,) from now."""
    after = np.hypot(s.px[:, None] - xy[None, :, 0], s.py[:, None] - xy[None, :, 1])
    now = np.hypot(xy[:, 0] - s.scan.x, xy[:, 1] - s.scan.y)
    return after, now


def _facing(
    xy: FloatArray,
    heading: FloatArray,
    x: FloatArray | float,
    y: FloatArray | float,
) -> FloatArray:
    """Angle between each person's heading and the direction from them to (x, y)."""
    to = np.arctan2(np.asarray(y) - xy[:, 1], np.asarray(x) - xy[:, 0])
    return np.abs(_wrap(to - heading))


def _params() -> AdvisorParams:
    return people_control().advisors


@dataclass(frozen=True)
class Interpersonal:
    """Stay back from nearby people: sum of -ln(4.22 - d) + 0.44 within 3.6 m, else +1."""

    name: str = "Interpersonal"
    turns_only: bool = False
    p: AdvisorParams = field(default_factory=_params)

    def values(self, s: CrowdSituation) -> FloatArray | None:
        seen = _people(s)
        if seen is None:
            return None
        after, _ = _distances(s, seen[0])
        p = self.p
        near = after <= p.interpersonal_reach
        # Within reach d <= 3.6 < 4.22, so the logarithm is defined.
        term = np.where(
            near,
            -np.log(p.interpersonal_a - np.minimum(after, p.interpersonal_reach))
            + p.interpersonal_b,
            p.interpersonal_beyond,
        )
        return np.asarray(term.sum(axis=1))


def _closing(s: CrowdSituation, which: npt.NDArray[np.bool_], xy: FloatArray) -> FloatArray:
    """Sum over the chosen people of how much closer each candidate brings the robot."""
    after, now = _distances(s, xy)
    change = np.minimum(after - now[None, :], 0.0)
    return np.asarray(np.where(which[None, :], change, 0.0).sum(axis=1))


@dataclass(frozen=True)
class Front:
    """Stay back from someone coming towards me: sum of the (negative) changes in distance
    to the people heading within 45 degrees of straight at the robot."""

    name: str = "Front"
    turns_only: bool = False
    p: AdvisorParams = field(default_factory=_params)

    def values(self, s: CrowdSituation) -> FloatArray | None:
        seen = _people(s)
        if seen is None:
            return None
        xy, heading = seen
        coming = _facing(xy, heading, s.scan.x, s.scan.y) <= math.radians(self.p.front_cone)
        return _closing(s, coming, xy)


@dataclass(frozen=True)
class Rear:
    """Stay back from someone in front of me: the same for the people ahead of the robot
    walking within 45 degrees of its own heading."""

    name: str = "Rear"
    turns_only: bool = False
    p: AdvisorParams = field(default_factory=_params)

    def values(self, s: CrowdSituation) -> FloatArray | None:
        seen = _people(s)
        if seen is None:
            return None
        xy, heading = seen
        bearing = np.arctan2(xy[:, 1] - s.scan.y, xy[:, 0] - s.scan.x)
        ahead = np.abs(_wrap(bearing - s.scan.theta)) < math.pi / 2
        same_way = np.abs(_wrap(heading - s.scan.theta)) <= math.radians(self.p.rear_cone)
        return _closing(s, ahead & same_way, xy)


@dataclass(frozen=True)
class Side:
    """Stay back from someone crossing in front of me: for each person crossing the
    candidate's heading at 67.5-112.5 degrees whose 5 m ray meets the robot's 5 m ray,
    sqrt(d_person^2 + d_robot^2) to the meeting point (d_robot from the nearer of now and
    the expected position). Everyone else, for that candidate, counts as far as the rays
    reach (the original left them out, which made a heading that crosses nobody's path
    the worst of all)."""

    name: str = "Side"
    turns_only: bool = False
    p: AdvisorParams = field(default_factory=_params)

    def values(self, s: CrowdSituation) -> FloatArray | None:
        seen = _people(s)
        if seen is None:
            return None
        xy, heading = seen
        ray = self.p.side_ray
        h = headings(s)
        out = np.zeros(len(s.candidates))
        lo, hi = math.radians(self.p.side_min), math.radians(self.p.side_max)
        for a in range(len(s.candidates)):
            wx, wy = math.cos(h[a]), math.sin(h[a])
            for j in range(len(xy)):
                if not lo <= abs(_wrap(np.array([heading[j] - h[a]]))[0]) <= hi:
                    out[a] += math.hypot(ray, ray)
                    continue
                ux, uy = math.cos(heading[j]), math.sin(heading[j])
                denom = wx * uy - wy * ux
                qx, qy = xy[j, 0] - s.scan.x, xy[j, 1] - s.scan.y
                t = (qx * uy - qy * ux) / denom  # along the robot's ray
                u = (qx * wy - qy * wx) / denom  # along the person's ray
                if 0 <= t <= ray and 0 <= u <= ray:
                    mx, my = s.scan.x + t * wx, s.scan.y + t * wy
                    d_robot = min(t, math.hypot(mx - s.px[a], my - s.py[a]))
                    out[a] += math.hypot(u, d_robot)
                else:
                    out[a] += math.hypot(ray, ray)
        return out


@dataclass(frozen=True)
class Visible:
    """Stay visible to nearby people: how many people would have the robot within 60
    degrees of their heading at the expected position, less how many have now."""

    name: str = "Visible"
    turns_only: bool = False
    p: AdvisorParams = field(default_factory=_params)

    def values(self, s: CrowdSituation) -> FloatArray | None:
        seen = _people(s)
        if seen is None:
            return None
        xy, heading = seen
        cone = math.radians(self.p.visible_cone)
        before = float((_facing(xy, heading, s.scan.x, s.scan.y) <= cone).sum())
        after = np.array(
            [
                (_facing(xy, heading, float(x), float(y)) <= cone).sum()
                for x, y in zip(s.px, s.py, strict=True)
            ],
            dtype=np.float64,
        )
        return np.asarray(after - before)


def _cells(s: CrowdSituation, model: CrowdModel) -> npt.NDArray[np.int64]:
    """The model cell of each expected position (-1 off the grid)."""
    j = np.floor((s.px - model.origin_x) / model.cell).astype(np.int64)
    i = np.floor((s.py - model.origin_y) / model.cell).astype(np.int64)
    inside = (i >= 0) & (i < model.height) & (j >= 0) & (j < model.width)
    return np.asarray(np.where(inside, i * model.width + j, -1))


def _read(
    model: CrowdModel, values: list[float], cells: npt.NDArray[np.int64], default: float = 0.0
) -> FloatArray:
    table = np.asarray(values, dtype=np.float64)
    return np.where(cells >= 0, table[np.maximum(cells, 0)], default)


def _model(s: CrowdSituation) -> CrowdModel | None:
    return s.crowd if s.crowd is not None and s.crowd.learned else None


@dataclass(frozen=True)
class CrowdAvoid:
    """Avoid crowded areas: minus the learned density at the expected position."""

    name: str = "CrowdAvoid"
    turns_only: bool = False

    def values(self, s: CrowdSituation) -> FloatArray | None:
        model = _model(s)
        return None if model is None else -_read(model, model.density, _cells(s, model))


@dataclass(frozen=True)
class RiskAvoid:
    """Avoid risky areas: minus the learned risk at the expected position."""

    name: str = "RiskAvoid"
    turns_only: bool = False

    def values(self, s: CrowdSituation) -> FloatArray | None:
        model = _model(s)
        return None if model is None else -_read(model, model.risk, _cells(s, model))


@dataclass(frozen=True)
class FlowAvoid:
    """Avoid going against the crowd: minus the learned flow against the move at the
    expected position (each direction's flow times how much it opposes the heading)."""

    name: str = "FlowAvoid"
    turns_only: bool = False

    def values(self, s: CrowdSituation) -> FloatArray | None:
        model = _model(s)
        if model is None:
            return None
        cells = _cells(s, model)
        flow = np.asarray(model.flow, dtype=np.float64).reshape(-1, FLOW_DIRECTIONS)
        here = np.where(cells[:, None] >= 0, flow[np.maximum(cells, 0)], 0.0)
        directions = np.arange(FLOW_DIRECTIONS) * (2 * np.pi / FLOW_DIRECTIONS)
        against = np.maximum(0.0, -np.cos(directions[None, :] - headings(s)[:, None]))
        return np.asarray(-(here * against).sum(axis=1))


def _uncertain(evidence: FloatArray) -> FloatArray:
    return np.asarray(1.0 / np.sqrt(1.0 + evidence))


@dataclass(frozen=True)
class FindTheModel:
    """The model-seeking Advisors, one procedure over three of the model's per-cell counts:
    prefer the expected positions in cells whose count is lowest (1 / sqrt(1 + count), an
    unseen cell counting as 0). FindTheCrowd detects where the crowd is (cells seen least:
    `exposures`), FindTheRisk where it is risky (cells the robot has visited least:
    `visits`), FindTheFlow which direction the crowd is moving (cells where the fewest
    people have been seen walking: `seen`)."""

    name: str
    array: Literal["exposures", "visits", "seen"]
    turns_only: bool = False

    def values(self, s: CrowdSituation) -> FloatArray | None:
        model = _model(s)
        if model is None:
            return None
        counts: list[float] = getattr(model, self.array)
        return _uncertain(_read(model, counts, _cells(s, model), math.inf))


FindTheCrowd = FindTheModel("FindTheCrowd", "exposures")
FindTheRisk = FindTheModel("FindTheRisk", "visits")
FindTheFlow = FindTheModel("FindTheFlow", "seen")


CROWD = {
    a.name: a
    for a in (
        Interpersonal(),
        Front(),
        Rear(),
        Side(),
        Visible(),
        CrowdAvoid(),
        RiskAvoid(),
        FlowAvoid(),
        FindTheCrowd,
        FindTheRisk,
        FindTheFlow,
    )
}

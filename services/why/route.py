"""The answer to "Which way are we going?": the route from the robot through the plan's remaining
waypoints to the target, as a companion would say it ("We will go straight about 10 meters,
turn left through the doorway, then go about 4 meters to reach our target.").

Each corner's turn, from the heading the route comes in with to the one it leaves with, is binned
into eight 45-degree sectors (docs/why.md §13): within 22.5 degrees either way is straight on,
more than 22.5 up to 67.5 slightly, more than 67.5 up to 112.5 a turn, up to 157.5 sharply, and
beyond that around. Straight corners merge into one leg; gentle bends that add up to more than
22.5 degrees from the way the leg began are spoken as the turn they make together. Legs shorter
than the profile's `min_leg` fold into the next one.

Where the plan records a crowded stretch (Plan.crowded: what the crowd model held crowded
when the plan was made, the `social` profile) still ahead on a leg, that leg is said to go
through it, in the profile's `crowded` words ("then go about 4 meters through a crowded
stretch"); a profile without them, or a plan without crowded stretches, words the route as
if there were none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import msgspec

from common.records import CrowdedStretch, DecisionRecord, Plan, Waypoint
from common.validation import RecordError
from services.why.phrase_table import PhraseTable
from services.why.wording import join_list

Point = tuple[float, float]
_SECTOR = math.pi / 4
_AROUND = 4


class LandmarkPhrases(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A landmark as spoken where the route turns, turns around, or passes it straight on."""

    turn: str
    around: str
    passed: str


class RouteWording(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A profile's route grammar (the [route] table)."""

    ours: str
    ours_direct: str
    #: Turns by sector 1 ... 7 (counter-clockwise: 1 = slightly left ... 7 = slightly right).
    turns: tuple[str, ...]
    #: A first leg straight on ("go straight {distance}"), and a leg after a turn.
    straight_on: str
    after_turn: str
    #: Clauses joined: two as `join_two`, more with `join` and `join_last` before the last.
    join: str
    join_two: str
    join_last: str
    min_leg: float
    #: The first leg's turn is measured from the robot's heading (else it is straight on).
    first_leg_from_heading: bool
    other_landmark: LandmarkPhrases
    #: landmark (lower case) -> its phrases.
    landmarks: dict[str, LandmarkPhrases] = {}
    #: planner -> words after each of its turns when no landmark is there ("at an intersection").
    planner_turns: dict[str, str] = {}
    alternative: str | None = None
    alternative_direct: str | None = None
    #: A leg through a crowded stretch, said after the landmarks it passes ("through a crowded
    #: stretch"); empty: crowded stretches are not spoken.
    crowded: str = ""
    #: The direct way when it runs through a crowded stretch (None: as `ours_direct`, and
    #: `alternative_direct`).
    ours_direct_crowded: str | None = None
    alternative_direct_crowded: str | None = None

    def __post_init__(self) -> None:
        if len(self.turns) != 7:
            raise ValueError(f"turns: expected 7 phrases (sectors 1 ... 7), got {len(self.turns)}")
        upper = [name for name in self.landmarks if name != name.lower()]
        if upper:
            raise ValueError(f"landmarks: {upper[0]!r}: write landmark names in lower case")

    def landmark(self, name: str) -> LandmarkPhrases:
        found = self.landmarks.get(name.lower())
        if found is not None:
            return found
        other = self.other_landmark
        return LandmarkPhrases(
            turn=other.turn.format(landmark=name),
            around=other.around.format(landmark=name),
            passed=other.passed.format(landmark=name),
        )


@dataclass
class RouteLeg:
    """A stretch of the route: the turn before it (sector 0 = straight on), its length, the
    landmark where it turns, and landmarks it passes straight on."""

    sector: int
    length: float
    turn_landmark: str = ""
    passed: list[str] = field(default_factory=list)
    #: It runs through a stretch the plan records as crowded.
    crowded: bool = False


@dataclass
class _Node:
    x: float
    y: float
    landmark: str = ""
    #: Its place among the way's points (0 the robot, then the waypoints, the target last):
    #: the leg from node a to node b covers the way's segments a.index ... b.index - 1.
    index: int = 0
    #: Landmarks of folded-away waypoints, passed on the leg that leaves this node.
    passed: list[str] = field(default_factory=list)


def _distance(a: _Node, b: _Node) -> float:
    return math.hypot(b.x - a.x, b.y - a.y)


#: Turns this close to a sector's edge count as the smaller turn (floating-point headings).
_EDGE = 1e-9


def _sector(turn: float) -> int:
    """The turn (radians, counter-clockwise) as one of 8 sectors centred on 0, 45, ... degrees:
    0 straight on (up to 22.5 degrees either way), 1 ... 3 left, 4 around, 5 ... 7 right; an
    edge belongs to the smaller turn, the same to either side."""
    wrapped = math.atan2(math.sin(turn), math.cos(turn))
    size = max(0, math.ceil((abs(wrapped) - _SECTOR / 2) / _SECTOR - _EDGE))
    return size if wrapped >= 0 or size in (0, _AROUND) else 8 - size


def _nodes(start: Point, waypoints: list[Waypoint], target: Point, min_leg: float) -> list[_Node]:
    """The route's corners, with waypoints closer than `min_leg` to the previous corner (or a
    last corner closer than that to the target) folded away, their landmarks kept as passed."""
    nodes = [_Node(*start)]
    for index, point in enumerate(waypoints, start=1):
        node = _Node(point.x, point.y, point.landmark.strip(), index)
        if _distance(nodes[-1], node) < min_leg:
            nodes[-1].passed += [node.landmark] if node.landmark else []
            continue
        nodes.append(node)
    end = _Node(*target, index=len(waypoints) + 1)
    while len(nodes) > 1 and _distance(nodes[-1], end) < min_leg:
        last = nodes.pop()
        nodes[-1].passed += ([last.landmark] if last.landmark else []) + last.passed
    nodes.append(end)
    return nodes


def crowded_segments(
    pose: tuple[float, float, float],
    waypoints: list[Waypoint],
    target: Point,
    stretches: list[CrowdedStretch],
    first_leg: int,
) -> list[bool]:
    """Per segment of the way left (robot to the first waypoint, ..., last waypoint to the
    target), whether a crowded stretch lies on it ahead: segment k is the plan's leg
    `first_leg` + k, and on the first one, which the robot is on, a stretch counts only
    while its end is nearer the waypoint than the robot is (it is not yet behind)."""
    points = [(pose[0], pose[1]), *((p.x, p.y) for p in waypoints), target]
    out = [False] * (len(points) - 1)
    for stretch in stretches:
        k = stretch.leg - first_leg
        if not 0 <= k < len(out):
            continue
        if k == 0:
            end = points[1]
            ahead = math.dist((stretch.x1, stretch.y1), end) < math.dist(points[0], end) - 1e-9
            if not ahead:
                continue
        out[k] = True
    return out


def route_legs(
    pose: tuple[float, float, float],
    waypoints: list[Waypoint],
    target: Point,
    min_leg: float,
    from_heading: bool,
    crowded: list[bool] | None = None,
) -> list[RouteLeg]:
    """The legs from the robot through the waypoints to the target; empty when the way is
    direct (no waypoint is left once short legs are folded). `crowded`: per segment of the
    way (crowded_segments), whether it runs through a crowded stretch; a leg does where any
    segment it covers does."""
    nodes = _nodes((pose[0], pose[1]), waypoints, target, min_leg)
    if len(nodes) == 2:
        return []
    hot = crowded or []
    legs: list[RouteLeg] = []
    began = coming = pose[2]  # the way the current leg began, and the way the route comes in
    for a, b in pairwise(nodes):
        heading = math.atan2(b.y - a.y, b.x - a.x)
        length = _distance(a, b)
        if not legs:
            sector = _sector(heading - coming) if from_heading else 0
        else:
            # the corner's own turn; a straight corner may still end a run of gentle bends
            sector = _sector(heading - coming) or _sector(heading - began)
        coming = heading
        through = any(hot[a.index : b.index])
        if legs and sector == 0:
            leg = legs[-1]
            leg.length += length
            leg.passed += ([a.landmark] if a.landmark else []) + a.passed
            leg.crowded = leg.crowded or through
            continue
        turned_at = a.landmark if legs else ""
        legs.append(RouteLeg(sector, length, turned_at, list(a.passed), through))
        began = heading
    return legs


def _words(*parts: str) -> str:
    return " ".join(p for p in parts if p)


def _unique(items: list[str]) -> list[str]:
    return [x for i, x in enumerate(items) if x and x not in items[:i]]


def describe_legs(
    legs: list[RouteLeg], wording: RouteWording, distances: PhraseTable, planner: str
) -> str:
    """The legs as the clauses of a route sentence, joined ("go straight about 10 meters, turn
    left through the doorway, then go about 4 meters")."""
    clauses: list[str] = []
    for leg in legs:
        distance = distances.phrase(leg.length)
        said = _unique([wording.landmark(x).passed for x in leg.passed])
        said += [wording.crowded] if leg.crowded and wording.crowded else []
        passed = join_list(said, True)
        if leg.sector == 0:
            clauses.append(_words(wording.straight_on.format(distance=distance), passed))
            continue
        at = ""
        if leg.turn_landmark:
            phrases = wording.landmark(leg.turn_landmark)
            at = phrases.around if leg.sector == _AROUND else phrases.turn
        at = at or wording.planner_turns.get(planner, "")
        clauses.append(_words(wording.turns[leg.sector - 1], at))
        clauses.append(_words(wording.after_turn.format(distance=distance), passed))
    if len(clauses) == 1:
        return clauses[0]
    if len(clauses) == 2:
        return clauses[0] + wording.join_two + clauses[1]
    return wording.join.join(clauses[:-1]) + wording.join_last + clauses[-1]


def _sentence(
    legs: list[RouteLeg],
    wording: RouteWording,
    distances: PhraseTable,
    planner: str,
    alternative: bool,
    crowded: bool,
) -> str:
    """The route's sentence; `crowded`: the way (direct or not) runs through a crowded
    stretch."""
    template = wording.alternative if alternative else wording.ours
    direct = wording.alternative_direct if alternative else wording.ours_direct
    assert template is not None and direct is not None
    if not legs:
        direct_crowded = (
            wording.alternative_direct_crowded if alternative else wording.ours_direct_crowded
        )
        return direct_crowded if crowded and direct_crowded is not None else direct
    return template.format(steps=describe_legs(legs, wording, distances, planner))


def _leg_stats(legs: list[RouteLeg], crowd: bool) -> list[dict[str, Any]]:
    """The legs as numbers; with `crowd` (the plan records crowded stretches) each says
    whether it runs through one (a plan without them gets the statistics it always had)."""
    return [
        {
            "turn": leg.sector,
            "length": leg.length,
            "landmark": leg.turn_landmark,
            "passed": list(leg.passed),
        }
        | ({"crowded": leg.crowded} if crowd else {})
        for leg in legs
    ]


def _required(record: DecisionRecord) -> tuple[Plan, tuple[float, float, float], Point]:
    plan = record.plan
    if plan is None:
        raise RecordError(
            "no_plan",
            f"plan: decision {record.decision} follows no plan, so there is no route to describe",
            "plan",
        )
    if record.pose is None:
        raise RecordError(
            "no_pose",
            f"pose: decision {record.decision} has no pose, so the route has no starting point",
            "pose",
        )
    if record.target is None:
        raise RecordError(
            "no_target",
            f"target: decision {record.decision} has no target, so the route has no end",
            "target",
        )
    return plan, record.pose, record.target


def route_answer(
    record: DecisionRecord, wording: RouteWording, distances: PhraseTable
) -> tuple[str, str | None, dict[str, Any]]:
    """Our route (and, where the profile words it, the alternative's) with its legs as stats.

    Raises RecordError naming `plan`, `pose` or `target` when the record lacks one.
    """
    plan, pose, target = _required(record)
    remaining = plan.waypoints[plan.current :]
    hot = crowded_segments(pose, remaining, target, plan.crowded, plan.current)
    from_heading = wording.first_leg_from_heading
    legs = route_legs(pose, remaining, target, wording.min_leg, from_heading, hot)
    ours = _sentence(legs, wording, distances, plan.planner, False, any(hot))
    stats: dict[str, Any] = {"legs": _leg_stats(legs, bool(plan.crowded))}
    if plan.crowded:
        stats["crowded"] = any(hot)
    theirs = None
    if wording.alternative is not None and plan.alternative is not None:
        waypoints = plan.alternative_waypoints
        crowd = plan.alternative_crowded
        hot = crowded_segments(pose, waypoints, target, crowd, 0)
        other = route_legs(pose, waypoints, target, wording.min_leg, from_heading, hot)
        theirs = _sentence(other, wording, distances, plan.alternative, True, any(hot))
        stats["alternative_legs"] = _leg_stats(other, bool(crowd))
    return ours, theirs, stats

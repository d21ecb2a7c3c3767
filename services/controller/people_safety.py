"""Tier 1 among people: a veto that keeps the robot's body clear of everyone it perceives,
and a rule to give way. The original only voted (its crowd Advisors could be outvoted into
a person); these are rules, consulted before any vote.

AvoidPeople vetoes an action whose motion would bring the robot's body within the margin
of a perceived person: a move sweeps a segment at the robot's pace while each person walks
on at their perceived velocity, then the robot stands for a while deciding again (a person
walking on must not reach it then either). A turn in place does not move the body, but it
is vetoed when even the shortest move along its new heading would be. The pause is never
vetoed: standing still is always left. An action that keeps the robot as far as it is from
someone already too close is no worse than standing, so only getting closer is vetoed; and
so is one that, moment by moment, keeps someone walking up to the robot at least as far off
as standing there would (the robot may step out of their way: standing, they walk up to it).

GiveWay mandates a pause when someone's path crosses the robot's way ahead, and a step
aside (the smallest right turn: keep right) when someone comes head on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from common.actions import PAUSE, ActionSet, parse_action
from common.people import PeopleSeen
from services.controller.crowd_params import SafetyParams, people_control
from services.sim.world import ROBOT_RADIUS

FloatArray = npt.NDArray[np.float64]
AVOID_PEOPLE = "AvoidPeople"
GIVE_WAY = "give_way"


def closest(rel: FloatArray, vel: FloatArray, duration: float) -> FloatArray:
    """Least |rel + vel t| over t in [0, duration], per row of (m, 2) arrays."""
    speed2 = (vel * vel).sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(speed2 > 0, -(rel * vel).sum(axis=1) / speed2, 0.0)
    t = np.clip(t, 0.0, duration)
    return np.asarray(np.hypot(rel[:, 0] + vel[:, 0] * t, rel[:, 1] + vel[:, 1] * t))


def _people(people: PeopleSeen) -> tuple[FloatArray, FloatArray]:
    xy = np.array([(p.x, p.y) for p in people.people], dtype=np.float64).reshape(-1, 2)
    v = np.array(
        [(p.speed * math.cos(p.heading), p.speed * math.sin(p.heading)) for p in people.people],
        dtype=np.float64,
    ).reshape(-1, 2)
    return xy, v


def move_clearance(
    x: float,
    y: float,
    heading: float,
    distance: float,
    start: float,
    xy: FloatArray,
    v: FloatArray,
    p: SafetyParams,
) -> FloatArray:
    """Each person's least centre distance to the robot over a move of `distance` along
    `heading` beginning `start` s from now, and the dwell after it."""
    q = xy + v * start  # where they are when the move begins
    duration = distance / p.speed
    w = np.array([math.cos(heading), math.sin(heading)]) * p.speed
    moving = closest(np.array([x, y]) - q, w[None, :] - v, duration)
    end = np.array([x, y]) + w * duration
    standing = closest(end - (q + v * duration), -v, p.dwell)
    return np.asarray(np.minimum(moving, standing))


def _track(
    x: float,
    y: float,
    heading: float,
    distance: float,
    start: float,
    times: FloatArray,
    p: SafetyParams,
) -> FloatArray:
    """The robot's centre at `times` (k, 2): standing until `start`, then moving `distance`
    along `heading` at its pace, then standing."""
    travelled = np.clip((times - start) * p.speed, 0.0, distance)
    return np.stack([x + travelled * math.cos(heading), y + travelled * math.sin(heading)], 1)


def no_worse_than_standing(
    x: float,
    y: float,
    heading: float,
    distance: float,
    start: float,
    xy: FloatArray,
    v: FloatArray,
    p: SafetyParams,
    touch: float,
) -> npt.NDArray[np.bool_]:
    """Per person, whether the motion is no worse than standing still for them over it and
    the dwell after it (sampled every `p.escape_step` s): until they would come closest to a
    standing robot it keeps at least as far from them at every moment, it never comes
    closer than that closest, and it keeps the bodies apart (centres `touch` m). Beyond
    that moment a straight-line prediction walks them through the standing robot, which
    people do not do: only the closest counts there."""
    span = start + distance / p.speed + p.dwell
    times = np.linspace(0.0, span, max(2, math.ceil(span / p.escape_step) + 1))
    robot = _track(x, y, heading, distance, start, times, p)  # (k, 2)
    them = xy[:, None, :] + v[:, None, :] * times[None, :, None]  # (m, k, 2)
    moving = np.hypot(*(them - robot[None, :, :]).transpose(2, 0, 1))
    still = np.hypot(them[:, :, 0] - x, them[:, :, 1] - y)
    nearest = still.argmin(axis=1)
    until = np.arange(len(times))[None, :] <= nearest[:, None]
    ahead = np.all((moving >= still - 1e-9) | ~until, axis=1)
    # The least distances exactly (sampling would miss a touch between samples).
    here = np.array([x, y])
    turning = closest(here - xy, -v, start)  # it stands while it turns
    least = np.minimum(move_clearance(x, y, heading, distance, start, xy, v, p), turning)
    least_still = closest(here - xy, -v, span)
    return np.asarray(ahead & (least >= least_still - 1e-9) & (least > touch))


def people_vetoes(
    x: float,
    y: float,
    theta: float,
    candidates: tuple[str, ...],
    people: PeopleSeen | None,
    table: ActionSet,
    params: SafetyParams | None = None,
    robot_radius: float = ROBOT_RADIUS,
    still: bool = False,
) -> dict[str, str]:
    """The candidates AvoidPeople vetoes, each mapped to its name; `still`: take everyone
    as standing where they are (people pressed round a hemmed-in robot are stopped by it,
    whatever way they face)."""
    p = params or people_control().safety
    if people is None or not people.people:
        return {}
    xy, v = _people(people)
    if still:
        v = np.zeros_like(v)
    now = np.hypot(xy[:, 0] - x, xy[:, 1] - y)
    vetoes: dict[str, str] = {}
    for name in candidates:
        action = parse_action(name)
        if action.kind == "pause":
            continue
        if action.kind == "forward":
            heading, start, distance = theta, 0.0, table.magnitude(name)
        else:
            turn = table.magnitude(name) * (1 if action.kind == "left" else -1)
            heading, start, distance = theta + turn, abs(turn) / p.turn_rate, table.forward[0]
        gap = move_clearance(x, y, heading, distance, start, xy, v, p)
        # The longer the motion, the less its prediction of people holds: the margin grows.
        safe = robot_radius + p.person_radius + p.margin + p.growth * (start + distance / p.speed)
        closer = (gap < safe) & (gap < now - 1e-6)
        if np.any(closer) and p.escape:
            touch = robot_radius + p.person_radius
            escapes = no_worse_than_standing(x, y, heading, distance, start, xy, v, p, touch)
            closer &= ~escapes
        if np.any(closer):
            vetoes[name] = AVOID_PEOPLE
    return vetoes


@dataclass(frozen=True)
class Yielding:
    """What GiveWay mandates and why: `give_way` (a pause: someone crosses the robot's way)
    or `keep_right` (the smallest right turn: someone comes head on), and whom it yields to
    (the detector's ids). `can_wait`: whether, standing, the robot would keep everyone
    walking clear of it (a vetoed step aside falls back on a wait only then)."""

    action: str
    rule: Literal["give_way", "keep_right"]
    people: tuple[int, ...]
    can_wait: bool = True


def yielding(
    x: float,
    y: float,
    theta: float,
    people: PeopleSeen | None,
    table: ActionSet,
    params: SafetyParams | None = None,
    robot_radius: float = ROBOT_RADIUS,
) -> Yielding | None:
    """GiveWay's mandate with its reason and the people it yields to, or None."""
    p = params or people_control().safety
    if people is None or not people.people:
        return None
    xy, v = _people(people)
    safe = robot_radius + p.person_radius + p.margin
    walking = np.hypot(v[:, 0], v[:, 1]) >= p.walking
    bearing = np.arctan2(xy[:, 1] - y, xy[:, 0] - x)
    ahead = np.abs(np.remainder(bearing - theta + np.pi, 2 * np.pi) - np.pi) < math.pi / 2
    # Driving on at its pace for the horizon, would the robot meet them?
    meets = move_clearance(x, y, theta, p.speed * p.horizon, 0.0, xy, v, p) < safe
    conflict = walking & ahead & meets
    if not conflict.any():
        return None
    headings = np.arctan2(v[:, 1], v[:, 0])
    angle = np.degrees(np.abs(np.remainder(headings - theta + np.pi, 2 * np.pi) - np.pi))
    ids = np.array([q.id for q in people.people], dtype=np.int64)
    # Waiting helps only if, the robot standing, everyone walking keeps clear of it
    # meanwhile: someone who would walk up to a standing robot is no crossing to wait for,
    # and nor is one whose wait would leave another walking into it.
    standing = closest(np.array([x, y]) - xy, -v, p.horizon)
    clear = robot_radius + p.person_radius + p.wait_margin
    can_wait = bool(np.all(standing[walking] >= clear))
    head_on = conflict & (angle > p.head_on)
    if head_on.any() and "right:1" in table:
        return Yielding("right:1", "keep_right", tuple(int(i) for i in ids[head_on]), can_wait)
    crossing = conflict & (angle >= p.crossing)
    if crossing.any() and can_wait:
        return Yielding(PAUSE, "give_way", tuple(int(i) for i in ids[crossing]))
    return None


def give_way(
    x: float,
    y: float,
    theta: float,
    people: PeopleSeen | None,
    table: ActionSet,
    params: SafetyParams | None = None,
    robot_radius: float = ROBOT_RADIUS,
) -> str | None:
    """The action GiveWay mandates (a pause, or the smallest right turn), or None."""
    found = yielding(x, y, theta, people, table, params, robot_radius)
    return found.action if found is not None else None

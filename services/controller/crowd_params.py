"""The controller's people parameters: `crowd.toml`, decoded strictly into Structs."""

from __future__ import annotations

import tomllib
from functools import cache
from importlib import resources

import msgspec


class AdvisorParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    interpersonal_a: float
    interpersonal_b: float
    interpersonal_reach: float
    interpersonal_beyond: float
    front_cone: float
    rear_cone: float
    side_min: float
    side_max: float
    side_ray: float
    visible_cone: float


class SafetyParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    margin: float
    person_radius: float
    dwell: float
    speed: float
    turn_rate: float
    horizon: float
    crossing: float
    head_on: float
    walking: float
    growth: float
    wait_margin: float
    stuck_after: int
    stuck_margin: float
    #: Hemmed in, the people round the robot are taken as standing where they are.
    stuck_still: bool
    patience: int
    impatient_for: int
    #: A motion that keeps someone at least as far off, moment by moment, as standing would
    #: is not vetoed for them (stepping out of the way of someone walking up); checked every
    #: `escape_step` s of the motion.
    escape: bool
    escape_step: float


class CrowdPlannerParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    #: The multiplier is 1 + weight x the estimate (people per exposure; per visit for risk).
    density_weight: float
    risk_weight: float
    flow_weight: float
    #: The neighbourhood a node's cost is the largest estimate of (m).
    neighbourhood: float


class CrowdRouteParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """When tier 2 records a stretch of a plan's route as crowded (Plan.crowded)."""

    #: A point of the route is crowded where its cell's density estimate is at least this
    #: (people per exposure) ...
    crowded: float
    #: ... learned from at least this many exposures of the cell.
    evidence: float
    #: The route is read every `step` m along it.
    step: float
    #: Stretches shorter than this are not recorded (m).
    min_length: float


class PeopleControl(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    advisors: AdvisorParams
    safety: SafetyParams
    planners: CrowdPlannerParams
    route: CrowdRouteParams


@cache
def people_control() -> PeopleControl:
    text = resources.files("services.controller").joinpath("crowd.toml").read_text("utf-8")
    return msgspec.convert(tomllib.loads(text), PeopleControl)

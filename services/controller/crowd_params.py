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


class PeopleControl(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    advisors: AdvisorParams
    safety: SafetyParams


@cache
def people_control() -> PeopleControl:
    text = resources.files("services.controller").joinpath("crowd.toml").read_text("utf-8")
    return msgspec.convert(tomllib.loads(text), PeopleControl)

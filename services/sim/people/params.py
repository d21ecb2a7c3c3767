"""The people simulation's parameters: `people.toml` is their one source, decoded strictly
(a typo or a wrong type is an error naming it) into one Struct per concept."""

from __future__ import annotations

from functools import cache

import msgspec

from common.data_files import shipped_toml


class CrowdParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    dt: float
    behaviour_period: float
    wall_thickness: float
    floor_simplify: float
    robot_margin: float
    waypoint_reach: float
    corner_clearance: float
    time_gap: float
    strength_neighbor_repulsion: float
    range_neighbor_repulsion: float
    strength_geometry_repulsion: float
    range_geometry_repulsion: float
    goal_clearance: float


class DetectorParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    min_beams: int
    position_noise: float
    heading_noise: float
    speed_noise: float
    standing_speed: float


class ContactParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    tolerance: float


class WalkerParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    radius: tuple[float, float]
    pref_speed: tuple[float, float]
    max_speed_factor: float
    wall_clearance: float
    spacing: float
    robot_clearance: float
    goal_radius: float
    goal_reached: float
    linger: tuple[float, float]
    attempts: int


class MengeParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    max_shift: float
    shift_step: float


class MetricParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    intimate: float
    personal: float
    social: float
    not_moving_speed: float
    wall_tolerance: float
    goal_reach: float


class PeopleParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The layout of people.toml."""

    crowd: CrowdParams
    detector: DetectorParams
    contacts: ContactParams
    walkers: WalkerParams
    menge: MengeParams
    metrics: MetricParams


@cache
def people_params() -> PeopleParams:
    """The shipped parameters (read once)."""
    return shipped_toml("services.sim.people", "people.toml", PeopleParams)

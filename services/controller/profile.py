"""Controller profiles: action set and every parameter the paper leaves open, as data."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace
from functools import cache
from importlib import resources
from typing import Any, Literal

from common.actions import ActionTable, action_table
from services.controller.tier2.params import Tier2Params, parse_tier2

PROFILES = ("paper", "spec", "head", "plan")


@dataclass(frozen=True)
class AvoidWallsParams:
    epsilon: float
    sweep: float
    range: Literal["corridor", "free5"]
    side_guard: bool = False


@dataclass(frozen=True)
class VictoryParams:
    visibility: Literal["epsilon", "access"]
    visibility_epsilon: float
    access_limit: float
    rule: Literal["recommended", "paper_era"]
    corridor_check: bool
    undershoot: bool
    turn_first_when_blocked: bool
    #: Also abstain unless the corridor allows a move along the heading Victory's turns
    #: will actually reach (the target's bearing within the smallest turn): seen through a
    #: tight doorway, the bearing itself may be drivable while every reachable heading is
    #: not, and Victory would turn toward it for ever (the `plan` profile sets it, so that
    #: the Enforcer can thread the door instead).
    reachable_heading_check: bool = False


@dataclass(frozen=True)
class ControllerProfile:
    name: str
    actions: ActionTable
    decision_limit: int
    target_radius: float
    robot_radius: float
    buffer_for_robot: float
    max_laser_range: float
    avoid_walls: AvoidWallsParams
    victory: VictoryParams
    explorer_memory: Literal["pose_change", "decision", "unique"]
    commonsense: tuple[str, ...]
    spatial: tuple[str, ...]
    #: SemaFORR's deliberative tier 2 (the `plan` profile); None: the paper's two tiers.
    tier2: Tier2Params | None = None

    @property
    def corridor_half_width(self) -> float:
        return self.robot_radius + self.buffer_for_robot

    @property
    def move(self) -> tuple[float, ...]:
        """The params.conf list: 0 then the forward distances."""
        return (0.0, *self.actions.forward)

    @property
    def rotate(self) -> tuple[float, ...]:
        return (0.0, *self.actions.turn)

    @property
    def advisors(self) -> tuple[str, ...]:
        return self.commonsense + self.spatial


def parse_controller_profile(data: dict[str, Any]) -> ControllerProfile:
    return ControllerProfile(
        name=data["name"],
        actions=action_table(data["action_table"]),
        decision_limit=int(data["decision_limit"]),
        target_radius=float(data["target_radius"]),
        robot_radius=float(data["robot_radius"]),
        buffer_for_robot=float(data["buffer_for_robot"]),
        max_laser_range=float(data["max_laser_range"]),
        avoid_walls=AvoidWallsParams(**data["avoid_walls"]),
        victory=VictoryParams(**data["victory"]),
        explorer_memory=data["explorer"]["memory"],
        commonsense=tuple(data["advisors"]["commonsense"]),
        spatial=tuple(data["advisors"]["spatial"]),
        tier2=parse_tier2(data["tier2"]) if "tier2" in data else None,
    )


@cache
def load_controller_profile(name: str = "paper") -> ControllerProfile:
    if name not in PROFILES:
        raise KeyError(f"no controller profile {name!r}; known: {', '.join(PROFILES)}")
    text = resources.files("services.controller").joinpath(f"profiles/{name}.toml")
    return parse_controller_profile(tomllib.loads(text.read_text("utf-8")))


def tuned(profile: ControllerProfile, **changes: Any) -> ControllerProfile:
    """A copy with top-level fields changed (e.g. decision_limit=300)."""
    return replace(profile, **changes)

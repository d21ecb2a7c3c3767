"""Controller profiles: action set and every parameter the paper leaves open, as data."""

from __future__ import annotations

import tomllib
import typing
from dataclasses import dataclass, field, replace
from functools import cache
from importlib import resources
from typing import Annotated, Any, Literal

import msgspec

from common.actions import ActionSet, action_set
from common.validation import dotted, error_message, field_of
from services.controller.tier2.params import Tier2Error, Tier2Params, parse_tier2

PROFILES = ("paper", "spec", "head", "plan", "social")


CommonsenseName = Literal["BigStep", "ElbowRoom", "Explorer", "GoAround", "Greedy"]
SpatialName = Literal["Access", "Convey", "Enter", "Exit", "Trailer", "Unlikely"]
CrowdName = Literal[
    "Interpersonal",
    "Front",
    "Rear",
    "Side",
    "Visible",
    "CrowdAvoid",
    "RiskAvoid",
    "FlowAvoid",
    "FindTheCrowd",
    "FindTheRisk",
    "FindTheFlow",
]
CrowdLearnerName = Literal["counts", "discount", "cusum", "thompson"]


class ControllerProfileError(ValueError):
    """A controller profile that cannot be used; the message names the field."""


class _Table(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A profile table: a key it does not know is refused, never ignored."""


class AvoidWallsParams(_Table, frozen=True):
    epsilon: float
    sweep: float
    range: Literal["corridor", "free5"]
    side_guard: bool = False
    #: With the side guard, no move may bring the robot's body nearer than this (m) to an
    #: obstacle beside its path.
    side_margin: Annotated[float, msgspec.Meta(ge=0.0, le=0.5)] = 0.0


class VictoryParams(_Table, frozen=True):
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


class TrailerParams(_Table, frozen=True):
    #: How near a trail marker the robot's view must pass for Trailer to count it as
    #: visible (m): the original's canSeePoint epsilon.
    visible_epsilon: float = 0.05


class _ExplorerTable(_Table, frozen=True):
    memory: Literal["pose_change", "decision", "unique"]


class _AdvisorTable(_Table, frozen=True):
    commonsense: tuple[CommonsenseName, ...]
    spatial: tuple[SpatialName, ...]
    #: The crowd Advisors (advisors/crowd.py): only a profile that looks at people has them.
    crowd: tuple[CrowdName, ...] = ()


class PeopleRules(_Table, frozen=True):
    """How a profile treats the people its detector reports (the `social` profile's
    `[people]`); a profile without the table does not look at people at all."""

    #: AvoidPeople: veto a motion that would bring the body too near a perceived person.
    avoid: bool = True
    #: Give way: wait for someone crossing the robot's way, step right for someone head on.
    give_way: bool = True
    #: The crowd model the robot learns online from what it perceives, and its learner.
    learner: CrowdLearnerName = "cusum"
    #: Tier 2's occupancy grid leaves out the beams that end on a perceived person (people
    #: are no walls), beams ending within this of one (m, centre to beam end).
    grid_without_people: bool = True
    person_reach: float = 0.45


class _ProfileFile(_Table, frozen=True):
    """A profile file as written (`services/controller/profiles/*.toml`)."""

    name: str
    action_set: str
    decision_limit: int
    target_radius: float
    robot_radius: float
    buffer_for_robot: float
    max_laser_range: float
    avoid_walls: AvoidWallsParams
    victory: VictoryParams
    explorer: _ExplorerTable
    advisors: _AdvisorTable
    trailer: TrailerParams = TrailerParams()
    people: PeopleRules | None = None
    tier2: Any = None


@dataclass(frozen=True)
class ControllerProfile:
    name: str
    actions: ActionSet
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
    trailer: TrailerParams = field(default_factory=TrailerParams)
    #: SemaFORR's deliberative tier 2 (the `plan` profile); None: the paper's two tiers.
    tier2: Tier2Params | None = None
    #: The crowd Advisors, in consultation order after the others (the `social` profile).
    crowd: tuple[str, ...] = ()
    #: How the robot treats people (the `social` profile); None: it does not look at them.
    people: PeopleRules | None = None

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
        return self.commonsense + self.spatial + self.crowd


def parse_controller_profile(data: dict[str, Any]) -> ControllerProfile:
    """A profile from its parsed TOML; an unknown key, a missing one or a wrong type is
    refused with its dotted name (e.g. "explorer.memory: Expected one of ...")."""
    try:
        f = msgspec.convert(data, _ProfileFile)
    except msgspec.ValidationError as e:
        raise ControllerProfileError(_dotted(e)) from None
    if f.decision_limit < 1:
        raise ControllerProfileError(f"decision_limit: {f.decision_limit} must be 1 or more")
    for name in ("target_radius", "robot_radius", "max_laser_range"):
        if not getattr(f, name) > 0:
            raise ControllerProfileError(f"{name}: {getattr(f, name)} must be > 0")
    try:
        actions = action_set(f.action_set)
    except KeyError as e:
        raise ControllerProfileError(f"action_set: {e.args[0]}") from None
    if f.advisors.crowd and f.people is None:
        raise ControllerProfileError(
            "advisors.crowd: crowd Advisors need a [people] table (a profile that looks at people)"
        )
    if f.people is not None and not f.people.person_reach > 0:
        raise ControllerProfileError(f"people.person_reach: {f.people.person_reach} must be > 0")
    try:
        tier2 = parse_tier2(f.tier2) if f.tier2 is not None else None
    except Tier2Error as e:
        raise ControllerProfileError(str(e)) from None
    return ControllerProfile(
        name=f.name,
        actions=actions,
        decision_limit=f.decision_limit,
        target_radius=f.target_radius,
        robot_radius=f.robot_radius,
        buffer_for_robot=f.buffer_for_robot,
        max_laser_range=f.max_laser_range,
        avoid_walls=f.avoid_walls,
        victory=f.victory,
        explorer_memory=f.explorer.memory,
        commonsense=f.advisors.commonsense,
        spatial=f.advisors.spatial,
        trailer=f.trailer,
        tier2=tier2,
        crowd=f.advisors.crowd,
        people=f.people,
    )


def _dotted(error: msgspec.ValidationError) -> str:
    """msgspec's "... - at `$.victory.rule`" as "victory.rule: ...", with the choices of a
    field that takes one of several words."""
    text = error_message(error)
    if text.startswith("Invalid enum value "):
        path = (field_of(error) or "").replace("[", ".").replace("]", "")
        parts = path.split(".") if path else []
        choices = _choices(parts)
        known = f"; one of {', '.join(choices)}" if choices else ""
        prefix = f"{path}: " if path else ""
        return f"{prefix}{text.removeprefix('Invalid enum value ')} is not a choice{known}"
    return dotted(error)


def _choices(parts: list[str]) -> tuple[str, ...]:
    """The words a Literal field at this path of a profile file allows."""
    hint: Any = _ProfileFile
    for part in parts:
        if part.isdigit():
            args = typing.get_args(hint)
            hint = args[0] if args else hint
            continue
        if not (isinstance(hint, type) and issubclass(hint, msgspec.Struct)):
            return ()
        hint = typing.get_type_hints(hint).get(part)
    if typing.get_origin(hint) is Literal:
        return tuple(str(a) for a in typing.get_args(hint))
    return ()


@cache
def load_controller_profile(name: str = "paper") -> ControllerProfile:
    if name not in PROFILES:
        raise KeyError(f"no controller profile {name!r}; known: {', '.join(PROFILES)}")
    text = resources.files("services.controller").joinpath(f"profiles/{name}.toml")
    return parse_controller_profile(tomllib.loads(text.read_text("utf-8")))


def tuned(profile: ControllerProfile, **changes: Any) -> ControllerProfile:
    """A copy with top-level fields changed (e.g. decision_limit=300)."""
    return replace(profile, **changes)

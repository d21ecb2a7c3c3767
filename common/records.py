"""The wire records of `interfaces.md` as msgspec Structs.

Every record is tagged (field "type") and versioned (field "version") so that a reader
can tell what it holds; new fields always get defaults so that old readers keep working.
The JSON form of a DecisionRecord is exactly the one the interfaces page shows: the tag
and the version are optional on input.
"""

from __future__ import annotations

from typing import Any, Final, Literal

import msgspec

SCHEMA_VERSION: Final = 1

#: Tier names a record may carry. The original's numeric codes 1.1 ... 1.8 (and 1, 3)
#: are accepted too and normalised by `normalize_tier`.
TIER_NAMES: Final = ("victory", "enforcer", "tier3")
ORIGINAL_TIER1_CODES: Final = ("1.1", "1.2", "1.21", "1.3", "1.4", "1.5", "1.6", "1.7", "1.8")

#: Tier-1 advisors that veto: the paper's, and the original's names for its vetoers.
VETOERS: Final = ("AvoidWalls", "NotOpposite", "AvoidObstacles", "DontGoBack", "Situation")

Question = Literal["why", "why_not", "confidence", "what_if", "all"]
QUESTIONS: Final = ("why", "why_not", "confidence", "what_if", "all")


class Waypoint(msgspec.Struct, frozen=True, array_like=True):
    """A point of a plan, written [x, y, landmark]; `landmark` names what stands there
    ("doorway", "corner") so that routes can be described, or is empty."""

    x: float
    y: float
    landmark: str = ""


class PlanCandidate(msgspec.Struct, kw_only=True, omit_defaults=True):
    """One distinct route a replanning decision weighed, and how every planner rated it."""

    #: The planners that proposed this route (identical routes count once).
    planners: list[str]
    waypoints: list[Waypoint] = []
    length: float = 0.0
    #: Every voting planner's normalised score in [0, 10] (empty when not voted).
    scores: dict[str, float] = {}
    #: Every voting planner's raw objective of this route.
    costs: dict[str, float] = {}
    #: Why it was not put to the vote ("detour": far longer than the shortest), else "".
    excluded: str = ""


class Plan(msgspec.Struct, kw_only=True, omit_defaults=True):
    """The tier-2 plan a decision followed: the chosen route, how the planners scored it, and
    the strongest alternative, so that Why can say why this way and which way."""

    #: Counts the plans of a run, from 1.
    id: int
    #: The planner whose candidate won the vote ("distance", "regions", "trails", ...).
    planner: str
    #: The route after line-of-sight shortening: neither the robot's position nor the target.
    waypoints: list[Waypoint] = []
    #: Index into `waypoints` of the one being pursued; len(waypoints) = the target itself.
    current: int = 0
    #: Metres from the robot along the remaining waypoints to the target.
    length: float = 0.0
    #: Every voting planner's normalised score in [0, 10] of the chosen plan (lower is better).
    scores: dict[str, float] = {}
    #: Every voting planner's raw objective of the chosen plan (its own units).
    costs: dict[str, float] = {}
    #: The planner of the strongest alternative: the shortest plan when the chosen one is not
    #: it, else the runner-up of the vote; None when every candidate was the same route.
    alternative: str | None = None
    alternative_scores: dict[str, float] = {}
    alternative_costs: dict[str, float] = {}
    alternative_length: float | None = None
    alternative_waypoints: list[Waypoint] = []
    #: This decision made the plan (a tier-2 decision), and why: "new_target", "blocked",
    #: "no_progress" or "budget".
    replanned: bool = False
    reason: str = ""
    #: Time spent planning at this decision (0 when it only followed the plan).
    planning_ms: float = 0.0
    #: On a replanning decision, every candidate route put to (or kept from) the vote.
    candidates: list[PlanCandidate] = []


class DecisionRecord(
    msgspec.Struct, tag="decision_record", tag_field="type", kw_only=True, omit_defaults=True
):
    """One SemaFORR decision: what was chosen, among what, and every Advisor's comment."""

    decision: int
    tier: str | float
    chosen: str
    candidates: list[str]
    vetoes: dict[str, str] = {}
    comments: dict[str, dict[str, float]] = {}
    target: tuple[float, float] | None = None
    pose: tuple[float, float, float] | None = None
    #: The robot follows a plan with at least one waypoint (original tier-2 only).
    plan_active: bool = False
    #: 0-based index of the target this decision worked toward.
    task: int | None = None
    #: "move" or "turn": which half of the alternation tier 3 chose from.
    mode: str | None = None
    #: The largest forward move AVOIDWALLS allowed (0 = none).
    max_forward: int | None = None
    run: str = ""
    time: float | None = None
    scan: list[float] | None = None
    model_revision: int | None = None
    timings: dict[str, float] = {}
    #: The tier-2 plan this decision followed (the `plan` controller profile), else None.
    plan: Plan | None = None
    version: int = SCHEMA_VERSION


TaskEventKind = Literal["started", "reached", "abandoned", "mission_done"]


class TaskEvent(
    msgspec.Struct, tag="task_event", tag_field="type", kw_only=True, omit_defaults=True
):
    """A target's life: started, reached, abandoned (out of decisions), or the mission done."""

    kind: TaskEventKind
    task: int
    target: tuple[float, float] | None = None
    #: Decisions spent on this target so far.
    decisions: int = 0
    #: The id of the last decision made (0 before any).
    decision: int = 0
    time: float = 0.0
    run: str = ""
    #: Where the robot was when the event happened, and its scan there (the final state of
    #: a reached target: the spatial model's trails end with it).
    pose: tuple[float, float, float] | None = None
    scan: list[float] | None = None
    version: int = SCHEMA_VERSION


class ExplainRequest(
    msgspec.Struct, tag="explain_request", tag_field="type", kw_only=True, omit_defaults=True
):
    """A question about one decision (by id, `latest`, or an inline record)."""

    decision: int | str | None = None
    question: str = "all"
    alternative: str | None = None
    x: float | None = None
    y: float | None = None
    theta: float | None = None
    target: tuple[float, float] | None = None
    profile: str = "paper"
    format: str = "json"
    record: DecisionRecord | None = None
    version: int = SCHEMA_VERSION


class WhyNotAnswer(msgspec.Struct, frozen=True):
    """The answer to "Why not <action>?" for one alternative."""

    action: str
    text: str


class Answers(msgspec.Struct, kw_only=True, omit_defaults=True):
    """The three answers; a question that was not asked is left out."""

    why: str | None = None
    confidence: str | None = None
    why_not: list[WhyNotAnswer] | None = None
    what_if: str | None = None


class Explanation(
    msgspec.Struct, tag="explanation", tag_field="type", kw_only=True, omit_defaults=True
):
    """Answers to one question (or all) about one decision, with their statistics."""

    decision: int
    question: str
    profile: str
    tier: str
    text: str
    answers: Answers
    stats: dict[str, Any] = {}
    elapsed_ms: float | None = None
    version: int = SCHEMA_VERSION


class ErrorReply(msgspec.Struct, tag="error", tag_field="type", kw_only=True, omit_defaults=True):
    """The answer to a request that cannot be served: a code, and a message naming the field."""

    error: str
    message: str
    field: str | None = None
    version: int = SCHEMA_VERSION


def normalize_tier(value: str | float) -> str | None:
    """Canonical tier name: "victory", "enforcer", "tier3" or an original code "1.2" ... "1.8";
    None if unknown.

    The original logs VICTORY as 1 (paper era) or 1.1 (HEAD) and tier 3 as 3.
    """
    text = value.strip().lower() if isinstance(value, str) else repr(float(value))
    if text in TIER_NAMES:
        return text
    aliases = {"1": "victory", "1.0": "victory", "1.1": "victory", "3": "tier3", "3.0": "tier3"}
    if text in aliases:
        return aliases[text]
    return text if text in ORIGINAL_TIER1_CODES else None


# ----------------------------------------------------------------------------- the simulator


class Pose(msgspec.Struct, frozen=True, array_like=True):
    """x, y (m) and theta (rad, counter-clockwise from +x); written as [x, y, theta]."""

    x: float
    y: float
    theta: float


class SensorState(
    msgspec.Struct, tag="sensor_state", tag_field="type", kw_only=True, omit_defaults=True
):
    """What the robot senses after an action: its pose and one laser scan."""

    pose: Pose
    ranges: list[float]
    angle_min: float
    angle_increment: float
    range_max: float
    #: Simulated seconds since the last reset of the world.
    time: float
    #: Counts actions and resets, so a reader can tell states apart.
    seq: int
    world: str = ""
    version: int = SCHEMA_VERSION


class ActResult(msgspec.Struct, tag="act_result", tag_field="type", kw_only=True):
    """The outcome of one action: how far it really went, whether a wall stopped it."""

    action: str
    moved: float
    turned: float
    collided: bool
    time: float
    state: SensorState
    version: int = SCHEMA_VERSION


class ResetRequest(
    msgspec.Struct, tag="reset_request", tag_field="type", kw_only=True, omit_defaults=True
):
    """Put the robot at a pose (default: the world's start), optionally in a new world."""

    pose: Pose | None = None
    #: A whole `semaforr-world/1` object, or None to keep the current world.
    world: dict[str, Any] | None = None
    version: int = SCHEMA_VERSION


# ----------------------------------------------------------------------------- the spatial model


class Exit(msgspec.Struct, frozen=True, array_like=True):
    """A point on a region's circle where a path crossed into region `to`."""

    x: float
    y: float
    to: int


class Door(msgspec.Struct, frozen=True, array_like=True):
    """An arc of a region's circle from exit `start` to exit `end` (indices into its exits)."""

    start: int
    end: int
    strength: int


class Region(msgspec.Struct, kw_only=True):
    """A circle of free space: centre, radius (the clearance at the centre), exits, doors."""

    x: float
    y: float
    r: float
    exits: list[Exit] = []
    doors: list[Door] = []


class Marker(msgspec.Struct, frozen=True, kw_only=True):
    """A trail marker: a decision state, its pose and its scan."""

    x: float
    y: float
    theta: float
    ranges: list[float]


class Trail(msgspec.Struct, kw_only=True):
    markers: list[Marker]


class SpatialModel(
    msgspec.Struct, tag="spatial_model", tag_field="type", kw_only=True, omit_defaults=True
):
    """SemaFORR's learned model: regions with exits and doors, trails, conveyors, skeleton."""

    revision: int = 0
    regions: list[Region] = []
    trails: list[Trail] = []
    conveyor_cell: float = 2.0
    #: "ix,iy" -> how many trails entered that cell.
    conveyors: dict[str, int] = {}
    #: Region index pairs (a < b) joined by an exit.
    skeleton: list[tuple[int, int]] = []
    #: The tasks learned from, in order, as "run:task".
    learned: list[str] = []
    run: str = ""
    version: int = SCHEMA_VERSION

"""The wire records of docs/interfaces.md as msgspec Structs.

Every record is tagged (field "type") and versioned (field "version") so that a reader
can tell what it holds; new fields always get defaults so that old readers keep working.
The JSON form of a DecisionRecord is exactly the one the interfaces page shows: the tag
and the version are optional on input.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Final, Literal, get_args

import msgspec

#: 2: a decision carries its tier-2 `plan` (and `route_length`), the tier `enforcer`, the
#: OccupancyGrid record. 3: people: a sensor state carries the people detector's report, an
#: action's result its contacts with people, a decision the people it perceived, whom it gave
#: way to, and the tiers `give_way` and `keep_right`. Older records read the same (every new
#: field has a default).
SCHEMA_VERSION: Final = 3

#: The tier that decided: Victory, the Enforcer (tier 1, toward a visible waypoint of the plan)
#: and tier 3, or one of the original's other tier-1 rules by its code. The original writes
#: numbers (1, 1.1 for Victory, 3 for tier 3): a record read from JSON has them made names
#: (`decode_record_json`), so a record in memory always carries one of these.
#: Among people (the `social` controller profile), tier 1 also gives way: `give_way` waits for
#: someone crossing the robot's way, `keep_right` steps aside for someone coming head on.
Tier = Literal[
    "victory",
    "enforcer",
    "give_way",
    "keep_right",
    "tier3",
    "1.2",
    "1.21",
    "1.3",
    "1.4",
    "1.5",
    "1.6",
    "1.7",
    "1.8",
]
TIERS: Final = get_args(Tier)
TIER_NAMES: Final = ("victory", "enforcer", "give_way", "keep_right", "tier3")
#: The tier-1 rules that yield to people.
YIELDING_TIERS: Final = ("give_way", "keep_right")
ORIGINAL_TIER1_CODES: Final = tuple(t for t in TIERS if t not in TIER_NAMES)

#: Tier-1 advisors that veto: the paper's, and the original's names for its vetoers.
#: AvoidPeople (the `social` profile) vetoes a motion that would bring the robot's body too
#: near a person it perceives.
VETOERS: Final = (
    "AvoidWalls",
    "NotOpposite",
    "AvoidObstacles",
    "DontGoBack",
    "Situation",
    "AvoidPeople",
)

Question = Literal["why", "why_not", "confidence", "what_if", "all", "plan", "route"]
QUESTIONS: Final = get_args(Question)
#: Other spellings people use for the questions (hyphens, plain words).
QUESTION_ALIASES: Final = {
    "why-not": "why_not",
    "whynot": "why_not",
    "what-if": "what_if",
    "whatif": "what_if",
    "how-sure": "confidence",
    "how_sure": "confidence",
    "sure": "confidence",
    "why-this-way": "plan",
    "which-way": "route",
}


def canonical_question(text: str) -> str:
    """The question's own name for any accepted spelling ("why-not" -> "why_not")."""
    key = text.strip().lower()
    return QUESTION_ALIASES.get(key, key)


class Record(msgspec.Struct, tag_field="type", kw_only=True, omit_defaults=True):
    """What every record on the wire shares: a "type" tag naming it (each subclass gives its
    own) and a schema version. Fields a newer writer added are read past (interfaces: new
    fields get defaults, so old readers keep working)."""

    version: int = SCHEMA_VERSION


class RequestRecord(Record, forbid_unknown_fields=True):
    """A request someone may write by hand: an unknown field (a typo such as "alternatve")
    is an error naming it, never silently ignored."""


class Part(msgspec.Struct, kw_only=True, omit_defaults=True):
    """A piece of a record (untagged)."""


class LaserGeometry(msgspec.Struct, frozen=True, kw_only=True):
    """How a scan's ranges map to bearings: beam i points at angle_min + i * angle_increment
    (rad, relative to the heading); ranges are capped at range_max (m). It travels with the
    records, so no reader needs the simulator's own constants."""

    beams: int
    angle_min: float
    angle_increment: float
    range_max: float

    @property
    def angle_max(self) -> float:
        return self.angle_min + (self.beams - 1) * self.angle_increment


class Waypoint(msgspec.Struct, frozen=True, array_like=True):
    """A point of a plan, written [x, y, landmark]; `landmark` names what stands there
    ("doorway", "corner") so that routes can be described, or is empty."""

    x: float
    y: float
    landmark: str = ""


class CrowdedStretch(msgspec.Struct, frozen=True, array_like=True):
    """A stretch of a planned route the crowd model held crowded when the plan was made,
    written [leg, x0, y0, x1, y1, density]: on the leg that leads to waypoint `leg`
    (len(waypoints): the leg to the goal), from (x0, y0) to (x1, y1) in the way the route
    goes, and the highest density estimate along it (people per exposure). What Why may warn
    of a crowded stretch from."""

    leg: int
    x0: float
    y0: float
    x1: float
    y1: float
    density: float


class PlanCandidate(Part):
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


class Plan(Part):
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
    #: Metres of the chosen route when it was planned (from where the robot stood then):
    #: what `alternative_length`, measured then too, compares with. 0: not recorded (a
    #: record from before it was), when `length` stands in.
    route_length: float = 0.0
    #: Every voting planner's normalised score in [0, 10] of the chosen plan (lower is better).
    scores: dict[str, float] = {}
    #: Every voting planner's raw objective of the chosen plan (its own units).
    costs: dict[str, float] = {}
    #: Per planner with a part of the spatial model (regions, trails, conveyors, skeleton):
    #: the share of the chosen route's length on what that part holds, in [0, 1]. What Why
    #: may say the way "goes through places I know" from; absent: not recorded.
    known: dict[str, float] = {}
    #: The planner of the strongest alternative: the shortest plan when the chosen one is not
    #: it, else the runner-up of the vote; None when every candidate was the same route.
    alternative: str | None = None
    alternative_scores: dict[str, float] = {}
    alternative_costs: dict[str, float] = {}
    alternative_known: dict[str, float] = {}
    alternative_length: float | None = None
    alternative_waypoints: list[Waypoint] = []
    #: The stretches of the chosen route (and of the alternative's) where the crowd model
    #: said, when the plan was made, that it is crowded (crowd.toml [route]); empty without a
    #: crowd model (profiles without people) or when nowhere on the way is.
    crowded: list[CrowdedStretch] = []
    alternative_crowded: list[CrowdedStretch] = []
    #: This decision made the plan (a tier-2 decision), and why: "new_target", "blocked",
    #: "no_progress" or "budget".
    replanned: bool = False
    reason: str = ""
    #: Tier 2 holds this plan: it retraces one made earlier for this target with a different
    #: one between (the plans alternated), so until a seen wall blocks it (or a while passes)
    #: neither the budget nor a lack of progress replans. Carried by every decision following it.
    committed: bool = False
    #: Time spent planning at this decision (0 when it only followed the plan).
    planning_ms: float = 0.0
    #: On a replanning decision, every candidate route put to (or kept from) the vote.
    candidates: list[PlanCandidate] = []

    @property
    def planned_length(self) -> float:
        """The chosen route's length when it was planned (the alternative's comparison)."""
        return self.route_length or self.length


# ----------------------------------------------------------------------------- people

ContactKind = Literal["robot_on_person", "person_on_robot"]


class PersonSeen(msgspec.Struct, frozen=True, array_like=True):
    """One detected person, written [id, x, y, heading, speed]: a tracker's id, the centre
    (m), the walking direction (rad, counter-clockwise from +x) and speed (m/s)."""

    id: int
    x: float
    y: float
    heading: float
    speed: float


class PeopleSeen(Record, tag="people_seen"):
    """What the robot's people detector reports at `time` (simulated s). The records about
    people live in common/people.py; this one and Contact are here, since a SensorState, an
    ActResult and a DecisionRecord carry them."""

    time: float
    people: list[PersonSeen] = msgspec.field(default_factory=list)

    def __post_init__(self) -> None:
        for p in self.people:
            check_point("people", p.x, p.y)
            if not (math.isfinite(p.heading) and math.isfinite(p.speed) and p.speed >= 0):
                raise ValueError(f"people: person {p.id} has no finite heading and speed >= 0")


class Contact(msgspec.Struct, frozen=True, kw_only=True):
    """A contact between the robot's body and a person, and who moved into whom."""

    time: float
    person: int
    kind: ContactKind


class DecisionRecord(Record, tag="decision_record"):
    """One SemaFORR decision: what was chosen, among what, and every Advisor's comment."""

    decision: int
    tier: Tier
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
    #: The geometry of `scan`.
    laser: LaserGeometry | None = None
    model_revision: int | None = None
    timings: dict[str, float] = {}
    #: The tier-2 plan this decision followed (the `plan` controller profile), else None.
    plan: Plan | None = None
    #: A hypothetical decision (controller/evaluate): where its target came from, "asked"
    #: (the question gave it), "current" (the target under way) or "last" (the mission is
    #: over: its last target); None for the robot's own decisions.
    target_from: Literal["asked", "current", "last"] | None = None
    #: What the robot's people detector reported at this decision (the `social` profile
    #: only; None: no detector, or a profile that does not look at people). Why names the
    #: people who shaped a decision from it, and the learner learns the crowd model from it.
    people: PeopleSeen | None = None
    #: The people (ids of `people`) a `give_way` or `keep_right` decision yielded to.
    yielded_to: list[int] = []
    #: The revision of the crowd model the crowd Advisors read (None: no crowd model yet).
    crowd_revision: int | None = None


class DecisionPage(Record, tag="decision_page"):
    """One page of stored decisions (`controller/decisions?from=N;to=M`): replies are bounded
    in size, so a long range comes a page at a time; `next` is where the next page starts
    (None: the range is done)."""

    records: list[DecisionRecord] = []
    next: int | None = None


TaskEventKind = Literal["started", "reached", "abandoned", "mission_done"]


class TaskEvent(Record, tag="task_event"):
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
    laser: LaserGeometry | None = None
    #: Moves of this target stopped by a wall (reached and abandoned events).
    contacts: int = 0


#: Coordinates beyond this (m) are no place on any floor: refused, not computed with.
COORDINATE_LIMIT: Final = 1e5
#: Headings beyond this (rad) are refused rather than wrapped (a 1e308 is a mistake).
HEADING_LIMIT: Final = 1e3


def check_point(name: str, *values: float, limit: float = COORDINATE_LIMIT) -> None:
    """ValueError naming `name` unless every value is finite and within +-limit."""
    for value in values:
        if not math.isfinite(value) or abs(value) > limit:
            raise ValueError(f"{name}: {value!r} is not a finite number within +-{limit:g}")


#: Every spelling of a question a request may use (canonical_question maps it to its name).
QuestionSpelling = Literal[
    "why",
    "why_not",
    "confidence",
    "what_if",
    "all",
    "plan",
    "route",
    "why-not",
    "whynot",
    "what-if",
    "whatif",
    "how-sure",
    "how_sure",
    "sure",
    "why-this-way",
    "which-way",
]
WhyProfileName = Literal["paper", "semaforr-2021"]
ReplyFormat = Literal["json", "msgpack", "text"]
#: A question in free words is at most this long (a few sentences).
MAX_FREE_TEXT: Final = 500
FreeText = Annotated[str, msgspec.Meta(max_length=MAX_FREE_TEXT)]
#: A conversation's id: up to 64 letters, digits and `_ . : -`.
ConversationId = Annotated[str, msgspec.Meta(pattern=r"^[A-Za-z0-9_.:-]{1,64}$")]


class OccupancyGrid(Record, tag="occupancy_grid"):
    """What the robot has seen of the floor (tier 2), as a grid: row-major cells of one byte,
    0 unknown, 1 free, 2 occupied; cell (i, j) covers x from origin_x + j * resolution and y
    from origin_y + i * resolution. `revision` counts the updates it has had."""

    origin_x: float
    origin_y: float
    resolution: float
    width: int
    height: int
    cells: bytes = b""
    revision: int = 0

    def __post_init__(self) -> None:
        check_point("origin", self.origin_x, self.origin_y)
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution: {self.resolution!r} is not a positive cell size")
        if self.width < 0 or self.height < 0 or len(self.cells) != self.width * self.height:
            raise ValueError(
                f"cells: {len(self.cells)} bytes for a {self.width} x {self.height} grid"
            )


class TaskPage(Record, tag="task_page"):
    """One page of the run's task events (`controller/tasks?from=K`), in the order they
    happened; `next` is the index of the next page's first event (None: no more)."""

    events: list[TaskEvent] = []
    next: int | None = None


class RunInfo(Record, tag="run_info"):
    """What the controller is doing (`controller/run`): the run it makes decisions for."""

    run: str
    #: The id of the last decision made (0 before any).
    decisions: int = 0
    #: Task events so far.
    tasks: int = 0
    #: The 0-based index of the target under way (None: the mission is done).
    target: int | None = None
    targets: int = 0
    profile: str = ""


class ExplainRequest(RequestRecord, tag="explain_request"):
    """A question about one decision (by id, `latest`, or an inline record). Decoding checks
    it: the question's spelling, the profile, the format, finite numbers."""

    decision: int | str | None = None
    question: QuestionSpelling = "all"
    alternative: str | None = None
    x: float | None = None
    y: float | None = None
    theta: float | None = None
    target: tuple[float, float] | None = None
    profile: WhyProfileName = "paper"
    format: ReplyFormat = "json"
    record: DecisionRecord | None = None
    #: The question in free words, in place of `question` (docs/why.md §17): Why understands
    #: it and says in the reply's `understood` what it took it for.
    text: FreeText | None = None
    #: The conversation `text` belongs to (any id the asker picks): follow-ups ("and why not
    #: left?", "what about before that?") are read in its context, which Why keeps.
    conversation: ConversationId | None = None

    def __post_init__(self) -> None:
        self.question = canonical_question(self.question)  # type: ignore[assignment]
        if self.text is not None:
            if not self.text.strip():
                raise ValueError("text: empty; ask a question in words")
            if self.question != "all":
                raise ValueError(
                    f"text: give either text or question, not both (question={self.question})"
                )
        elif self.conversation is not None:
            raise ValueError("conversation: only a question in words (text) has one")
        for name in ("x", "y"):
            value = getattr(self, name)
            if value is not None:
                check_point(name, value)
        if self.theta is not None:
            check_point("theta", self.theta, limit=HEADING_LIMIT)
        if self.target is not None:
            check_point("target", *self.target)
        if isinstance(self.decision, str) and self.decision != "latest":
            if not self.decision.strip().isdigit() or len(self.decision.strip()) > 13:
                raise ValueError(f"decision: an id or 'latest', not {self.decision[:40]!r}")
            self.decision = int(self.decision)


class WhyNotAnswer(msgspec.Struct, frozen=True):
    """The answer to "Why not <action>?" for one alternative."""

    action: str
    text: str


class PlanAnswer(Part):
    """The answer to "Why are you going this way?": why this route rather than the strongest
    alternative, and how sure the robot is of it."""

    why: str
    confidence: str
    #: The original why_plan's two further lines (the semaforr-2021 profile): why the robot
    #: prefers its plan, and why not the user's (the alternative).
    preference: str | None = None
    why_not: str | None = None


class Answers(Part):
    """The answers; a question that was not asked is left out."""

    why: str | None = None
    confidence: str | None = None
    why_not: list[WhyNotAnswer] | None = None
    what_if: str | None = None
    #: question=plan: "Why are you going this way?"
    plan: PlanAnswer | None = None
    #: question=route: "Which way are we going?", and (semaforr-2021) the alternative's route.
    route: str | None = None
    route_alternative: str | None = None
    #: Asked in free words (text=): "Where are we going?", "How far is it?", "Where are
    #: we?", "How are we doing?", "What do you know about this floor?".
    target: str | None = None
    distance: str | None = None
    place: str | None = None
    progress: str | None = None
    learned: str | None = None
    #: A question read two ways, asked back ("Did you mean ...?"), and one the robot cannot
    #: answer, said so with what it can.
    clarify: str | None = None
    unknown: str | None = None


class Interpretation(Part):
    """One reading of a question asked back about: the question and how probable it is."""

    question: str
    probability: float
    alternative: str | None = None


class Understanding(Part):
    """What a question in free words was taken for (the reply's `understood`): the question
    (one of the explain query's, a situation question, `clarify` or `unknown`), its details,
    the decision it was about, how sure the reading is, and for `clarify` the two readings."""

    text: str
    question: str
    confidence: float
    alternative: str | None = None
    x: float | None = None
    y: float | None = None
    theta: float | None = None
    target: tuple[float, float] | None = None
    #: The decision the answer is about (None: none, e.g. a what-if or an unknown question).
    decision: int | None = None
    readings: list[Interpretation] = []
    conversation: str | None = None


class Explanation(Record, tag="explanation"):
    """Answers to one question (or all) about one decision, with their statistics."""

    decision: int
    question: str
    profile: str
    #: The tier that decided; None only in a reply about no decision (a question in free
    #: words the robot cannot answer, or asked back about, before any decision).
    tier: Tier | None
    text: str
    answers: Answers
    stats: dict[str, Any] = {}
    elapsed_ms: float | None = None
    #: Which rule decided, as a tag beside the decision ("tier 1: I could see our target").
    decided_by: str | None = None
    #: What the explained decision was about, so a reader can label it without the record:
    #: its run, the 0-based task (target) it worked toward, that target, the robot's pose and
    #: the chosen action ("forward:4").
    run: str = ""
    task: int | None = None
    target: tuple[float, float] | None = None
    pose: tuple[float, float, float] | None = None
    action: str | None = None
    #: For a question in free words (text=): what it was understood to ask.
    understood: Understanding | None = None


class ErrorReply(Record, tag="error"):
    """The answer to a request that cannot be served: a code, and a message naming the field."""

    error: str
    message: str
    field: str | None = None


def normalize_tier(value: object) -> Tier | None:
    """The tier a record's `tier` field means: "victory", "enforcer", "tier3" or an original
    code "1.2" ... "1.8"; None if unknown.

    The original logs VICTORY as 1 (paper era) or 1.1 (HEAD) and tier 3 as 3.
    """
    if isinstance(value, bool) or not isinstance(value, str | int | float):
        return None
    text = value.strip().lower() if isinstance(value, str) else repr(float(value))
    aliases: dict[str, Tier] = {
        "1": "victory",
        "1.0": "victory",
        "1.1": "victory",
        "3": "tier3",
        "3.0": "tier3",
    }
    if text in aliases:
        return aliases[text]
    return next((tier for tier in TIERS if tier == text), None)


# ----------------------------------------------------------------------------- the simulator


class Pose(msgspec.Struct, frozen=True, array_like=True):
    """x, y (m) and theta (rad, counter-clockwise from +x); written as [x, y, theta]."""

    x: float
    y: float
    theta: float


class SensorState(Record, tag="sensor_state"):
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
    #: What the robot's people detector reports in this state: the people its laser sees
    #: (within range and field of view, not hidden); None on a floor without people.
    people: PeopleSeen | None = None

    @property
    def laser(self) -> LaserGeometry:
        return LaserGeometry(
            beams=len(self.ranges),
            angle_min=self.angle_min,
            angle_increment=self.angle_increment,
            range_max=self.range_max,
        )


class ActResult(Record, tag="act_result"):
    """The outcome of one action: how far it really went, whether a wall stopped it."""

    action: str
    moved: float
    turned: float
    collided: bool
    time: float
    state: SensorState
    #: The robot's contacts with people during the action, each told robot-on-person or
    #: person-on-robot (a floor without people: none).
    contacts: list[Contact] = []


class EvaluateRequest(RequestRecord, tag="evaluate_request"):
    """A hypothetical decision state for `controller/evaluate`: a pose, optionally a target
    (default: the current one) and a scan (default: the simulator's scan from the pose)."""

    pose: Pose
    target: tuple[float, float] | None = None
    ranges: list[float] | None = None

    def __post_init__(self) -> None:
        check_point("pose", self.pose.x, self.pose.y)
        check_point("theta", self.pose.theta, limit=HEADING_LIMIT)
        if self.target is not None:
            check_point("target", *self.target)
        if self.ranges is not None and not all(math.isfinite(r) and r >= 0 for r in self.ranges):
            raise ValueError("ranges: every range must be a finite number of metres >= 0")


class ResetRequest(RequestRecord, tag="reset_request"):
    """Put the robot at a pose (default: the world's start), optionally in a new world."""

    pose: Pose | None = None
    #: A whole `semaforr-world/1` object, or None to keep the current world.
    world: dict[str, Any] | None = None
    #: The new world's people (a whole `whynav-people/1` object); a new world without them
    #: has nobody on it. Only with `world`.
    people: dict[str, Any] | None = None


# ----------------------------------------------------------------------------- the spatial model


class RegionExit(msgspec.Struct, frozen=True, array_like=True):
    """A point on a region's circle where a path crossed into region `to`."""

    x: float
    y: float
    to: int


class Door(msgspec.Struct, frozen=True, array_like=True):
    """An arc of a region's circle from exit `start` to exit `end` (indices into its exits)."""

    start: int
    end: int
    strength: int


class Region(Part):
    """A circle of free space: centre, radius (the clearance at the centre), exits, doors."""

    x: float
    y: float
    r: float
    exits: list[RegionExit] = []
    doors: list[Door] = []


class Marker(msgspec.Struct, frozen=True, kw_only=True):
    """A trail marker: a decision state, its pose and its scan."""

    x: float
    y: float
    theta: float
    ranges: list[float]


class Trail(Part):
    markers: list[Marker]


class SpatialModel(Record, tag="spatial_model"):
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
    #: The geometry of the trail markers' scans.
    laser: LaserGeometry | None = None
    #: The learner's dead-end test (docs/semaforr.md §9.8): exits spread less than this (rad).
    dead_end_spread: float = 1.5707963267948966

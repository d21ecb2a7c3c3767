"""The checks a record must pass before a profile can word it: its meaning against the
profile's action set (actions, vetoes, strengths, the plan), a tier the profile knows, an
Advisor it has a rationale for, and which branch of Why the decision belongs to (docs/why.md
§1.2, §3). A record is checked against the action set of the profile that will explain it,
because "forward:6" is an action in one profile and not in another."""

from __future__ import annotations

import math

from common.actions import PAUSE, ActionNameError, ActionSet, parse_action
from common.records import (
    VETOERS,
    YIELDING_TIERS,
    CrowdedStretch,
    DecisionRecord,
    Plan,
    Tier,
    Waypoint,
)
from common.validation import MAX_DECISION_ID, RecordError
from services.why.profile import WhyProfile


def _check_action(name: str, table: ActionSet, field: str) -> None:
    if name in table.name_set:
        return
    try:
        table.require(name)
    except ActionNameError as e:
        raise RecordError("unknown_action", f"{field}: {e}", field) from None


def validate_record(record: DecisionRecord, table: ActionSet) -> Tier:
    """Check a record's meaning against an action set; return its normalised tier.

    `candidates` are the actions tier 3 weighed; vetoed actions may be listed there too
    or only in `vetoes` (as docs/interfaces.md does). Raises RecordError naming the field for:
    an unknown tier or action, a chosen action that is not a candidate or was vetoed, a
    strength that is not finite or outside [0, 10], a comment on a vetoed or non-candidate
    action, an unknown vetoer, and a tier-3 record without comments (unless tier 1 left
    only the pause).
    """
    if not 0 <= record.decision <= MAX_DECISION_ID:
        raise RecordError(
            "bad_decision",
            f"decision: {record.decision!r} is not a decision id (0 to {MAX_DECISION_ID})",
            "decision",
        )
    tier = record.tier
    candidates = record.candidates
    if not candidates:
        raise RecordError("empty_candidates", "candidates: the list is empty", "candidates")
    seen: set[str] = set()
    for i, name in enumerate(candidates):
        _check_action(name, table, f"candidates[{i}]")
        if name in seen:
            raise RecordError(
                "duplicate_candidate", f"candidates[{i}]: {name!r} is listed twice", "candidates"
            )
        seen.add(name)
    _check_action(record.chosen, table, "chosen")
    if record.chosen not in seen:
        raise RecordError(
            "chosen_not_candidate",
            f"chosen: {record.chosen!r} is not among the candidates",
            "chosen",
        )
    for name, vetoer in record.vetoes.items():
        field = f"vetoes.{name}"
        _check_action(name, table, field)
        if vetoer not in VETOERS:
            raise RecordError(
                "unknown_vetoer",
                f"{field}: {vetoer!r} is not a vetoing advisor; expected one of "
                + ", ".join(VETOERS),
                field,
            )
    if record.chosen in record.vetoes:
        raise RecordError(
            "chosen_vetoed",
            f"chosen: {record.chosen!r} was vetoed by {record.vetoes[record.chosen]}",
            "chosen",
        )
    for advisor, row in record.comments.items():
        if not advisor:
            raise RecordError("invalid_record", "comments: an advisor name is empty", "comments")
        for name, strength in row.items():
            if name in seen and 0.0 <= strength <= 10.0 and name not in record.vetoes:
                continue  # the common case, checked without building messages
            field = f"comments.{advisor}.{name}"
            _check_action(name, table, field)
            if name in record.vetoes:
                raise RecordError(
                    "comment_on_vetoed",
                    f"{field}: {name!r} was vetoed by {record.vetoes[name]}, "
                    "so no advisor may comment on it",
                    field,
                )
            if name not in seen:
                raise RecordError(
                    "comment_not_candidate", f"{field}: {name!r} is not a candidate", field
                )
            if not math.isfinite(strength) or not 0.0 <= strength <= 10.0:
                raise RecordError(
                    "bad_strength",
                    f"{field}: strength {strength!r} is not a finite number in [0, 10]",
                    field,
                )
    if tier == "tier3":
        if not any(record.comments.values()):
            if not only_pause_left(record):
                raise RecordError(
                    "empty_comments",
                    "comments: a tier-3 record needs advisor comments",
                    "comments",
                )
        elif not any(record.chosen in row for row in record.comments.values()):
            raise RecordError(
                "chosen_uncommented",
                f"chosen: no advisor commented on {record.chosen!r} in a tier-3 record",
                "chosen",
            )
    if record.plan is not None:
        validate_plan(record.plan)
    _check_people(record, tier)
    return tier


def _check_people(record: DecisionRecord, tier: Tier) -> None:
    """Whom a decision yielded to must be people it perceived, and a rule that yields names
    them (what Why says of them is what the record holds)."""
    seen = {p.id for p in record.people.people} if record.people is not None else set()
    for i, ident in enumerate(record.yielded_to):
        if ident not in seen:
            raise RecordError(
                "unknown_person",
                f"yielded_to[{i}]: person {ident} is not among the people the decision "
                "perceived (people)",
                "yielded_to",
            )
    if tier in YIELDING_TIERS and not record.yielded_to:
        raise RecordError(
            "no_one_yielded_to",
            f"yielded_to: a {tier} decision names the people it yielded to",
            "yielded_to",
        )


def _bad_plan(field: str, problem: str) -> RecordError:
    return RecordError("bad_plan", f"{field}: {problem}", field)


def _check_length(value: float, field: str) -> None:
    if not math.isfinite(value) or value < 0.0:
        raise _bad_plan(field, f"{value!r} is not a finite length >= 0")


def _check_waypoints(waypoints: list[Waypoint], field: str) -> None:
    for i, point in enumerate(waypoints):
        for axis, value in (("x", point.x), ("y", point.y)):
            if not math.isfinite(value):
                raise _bad_plan(f"{field}[{i}].{axis}", f"{value!r} is not a finite coordinate")


def _check_crowded(stretches: list[CrowdedStretch], legs: int, field: str) -> None:
    for i, stretch in enumerate(stretches):
        if not 0 <= stretch.leg <= legs:
            raise _bad_plan(
                f"{field}[{i}].leg",
                f"{stretch.leg} is not a leg of the route in 0 ... {legs} "
                "(the leg to waypoint `leg`; len(waypoints) = the leg to the goal)",
            )
        for name in ("x0", "y0", "x1", "y1"):
            value = getattr(stretch, name)
            if not math.isfinite(value):
                raise _bad_plan(f"{field}[{i}].{name}", f"{value!r} is not a finite coordinate")
        if not math.isfinite(stretch.density) or stretch.density < 0.0:
            raise _bad_plan(f"{field}[{i}].density", f"{stretch.density!r} is not a density >= 0")


def _check_planner_numbers(values: dict[str, float], field: str, scores: bool) -> None:
    for planner, value in values.items():
        if not planner:
            raise _bad_plan(field, "a planner name is empty")
        if not math.isfinite(value) or (scores and not 0.0 <= value <= 10.0):
            wanted = "a finite score in [0, 10]" if scores else "a finite cost"
            raise _bad_plan(f"{field}.{planner}", f"{value!r} is not {wanted}")


def validate_plan(plan: Plan) -> None:
    """Check the tier-2 plan a decision followed, naming the field (`plan.scores.distance`):
    finite coordinates, lengths and costs, scores in [0, 10] (they are normalised), `current`
    within 0 ... len(waypoints), crowded stretches on legs of their route, and non-empty planner
    names."""
    if plan.id < 1:
        raise _bad_plan("plan.id", f"{plan.id} is not a plan number (they count from 1)")
    if not plan.planner:
        raise _bad_plan("plan.planner", "the planner of the chosen plan is empty")
    _check_waypoints(plan.waypoints, "plan.waypoints")
    if not 0 <= plan.current <= len(plan.waypoints):
        raise _bad_plan(
            "plan.current",
            f"{plan.current} is not a waypoint index in 0 ... {len(plan.waypoints)} "
            "(len(waypoints) = heading for the target itself)",
        )
    _check_length(plan.length, "plan.length")
    _check_planner_numbers(plan.scores, "plan.scores", scores=True)
    _check_planner_numbers(plan.costs, "plan.costs", scores=False)
    if plan.alternative is not None and not plan.alternative:
        raise _bad_plan("plan.alternative", "the alternative's planner is empty (use null)")
    _check_planner_numbers(plan.alternative_scores, "plan.alternative_scores", scores=True)
    _check_planner_numbers(plan.alternative_costs, "plan.alternative_costs", scores=False)
    if plan.alternative_length is not None:
        _check_length(plan.alternative_length, "plan.alternative_length")
    _check_waypoints(plan.alternative_waypoints, "plan.alternative_waypoints")
    _check_crowded(plan.crowded, len(plan.waypoints), "plan.crowded")
    _check_crowded(
        plan.alternative_crowded, len(plan.alternative_waypoints), "plan.alternative_crowded"
    )
    if not math.isfinite(plan.planning_ms) or plan.planning_ms < 0.0:
        raise _bad_plan("plan.planning_ms", f"{plan.planning_ms!r} is not a finite time >= 0")


def only_pause_left(record: DecisionRecord) -> bool:
    """Tier 1 vetoed every action but the pause, and the pause was taken."""
    return (
        record.chosen == PAUSE
        and bool(record.vetoes)
        and all(name == PAUSE or name in record.vetoes for name in record.candidates)
    )


def offered_actions(record: DecisionRecord) -> list[str]:
    """The decision's whole action set: the candidates tier 3 weighed and the vetoed ones."""
    return [*record.candidates, *(name for name in record.vetoes if name not in record.candidates)]


def check_advisors(record: DecisionRecord, profile: WhyProfile) -> None:
    if profile.switches.empty_rationale_for_unknown:
        return
    for advisor in record.comments:
        if profile.rationale(advisor) is None:
            known = sorted(profile.rationales)
            raise RecordError(
                "unknown_advisor",
                f"comments.{advisor}: the {profile.name} profile has no rationale for "
                f"{advisor!r}; known advisors: {', '.join(known)} (and their aliases)",
                f"comments.{advisor}",
            )


def check_tier(tier: str, profile: WhyProfile) -> None:
    if tier in YIELDING_TIERS:
        if tier not in profile.tier1:
            raise RecordError(
                "unknown_tier", f"tier: the {profile.name} profile cannot explain {tier}", "tier"
            )
        return
    if tier not in ("victory", "enforcer", "tier3") and not profile.switches.original_tier_codes:
        raise RecordError(
            "unknown_tier",
            f"tier: {tier} is a tier of the original SemaFORR, not of the {profile.name} "
            "profile; use the semaforr-2021 profile",
            "tier",
        )


def is_only_pause(record: DecisionRecord, tier: str, profile: WhyProfile) -> bool:
    if tier != "tier3" or record.chosen != PAUSE:
        return False
    if not any(record.comments.values()):
        return True
    if profile.switches.only_pause == "all_but_pause_vetoed":
        return only_pause_left(record)
    moves = turns = 0
    for name in record.vetoes:
        kind = parse_action(name).kind
        moves += kind == "forward"
        turns += kind in ("left", "right")
    table = profile.actions
    return moves == len(table.forward) and turns == 2 * len(table.turn)

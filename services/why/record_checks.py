"""The checks a record must pass before a profile can word it, beyond the record's own
validation: a tier the profile knows, an Advisor it has a rationale for, and which branch of
Why the decision belongs to (docs/why.md §3)."""

from __future__ import annotations

from common.actions import PAUSE, parse_action
from common.records import DecisionRecord
from common.validation import RecordError, only_pause_left
from services.why.profile import WhyProfile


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

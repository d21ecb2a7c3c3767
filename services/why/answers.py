"""The three answers to one decision: "Why did you do that?", "How sure are you?" and
"Why not <alternative>?": which branch words it (the vote, a tier-1 mandate, or only the
pause), and the what-if form. Pure functions of a DecisionRecord and a profile
(docs/why.md §3-§10)."""

from __future__ import annotations

from dataclasses import replace

from common.records import DecisionRecord
from common.validation import validate_record
from services.why.alternatives import resolve_alternative, why_not_one
from services.why.explained import Explained
from services.why.only_pause import only_pause
from services.why.profile import WhyProfile
from services.why.record_checks import check_advisors, check_tier, is_only_pause
from services.why.tier_one import tier_one
from services.why.tier_three import tier_three

__all__ = ["Explained", "explain", "resolve_alternative", "why_not_one"]


def explain(
    record: DecisionRecord, profile: WhyProfile, *, hypothetical: bool = False
) -> Explained:
    """Every answer to one decision. Raises RecordError (naming the field) for a bad record.

    `hypothetical` words a tier-3 answer as "I would ..." (the what-if question).
    """
    tier = validate_record(record, profile.actions)
    check_tier(tier, profile)
    check_advisors(record, profile)
    if tier == "tier3" and not is_only_pause(record, tier, profile):
        return tier_three(record, profile, hypothetical)
    explained = tier_one(record, tier, profile) if tier != "tier3" else only_pause(record, profile)
    if hypothetical:
        explained = replace(explained, why=_would(explained.why, profile.base(record.chosen)))
    return explained


def _would(why: str, action: str) -> str:
    """A tier-1 or only-pause answer as what the robot would do ("I would ...")."""
    if why.startswith("I decided to "):
        return "I would " + why[len("I decided to ") :]
    reason = why if why.startswith("I ") else why[0].lower() + why[1:]
    return f"I would {action} because {reason}"

"""Tier-1 answers: a mandate (Victory, the Enforcer, the original's tier-1 codes) explained
as the rule that made it (docs/why.md §8)."""

from __future__ import annotations

from common.actions import PAUSE
from common.records import DecisionRecord, Tier, WhyNotAnswer
from common.validation import RecordError
from services.why.explained import Explained, action_order, vetoed_line
from services.why.profile import WhyProfile
from services.why.record_checks import offered_actions
from services.why.waypoints import goal_name

#: Tiers whose why-not answers ignore vetoes: the mandate came before any veto.
_VETOES_IGNORED = frozenset({"victory", "1.7", "1.8"})


def _tier_one_alternatives(record: DecisionRecord, profile: WhyProfile) -> list[str]:
    if profile.switches.tier1_alternatives == "candidates":
        names = sorted(offered_actions(record), key=action_order)
    else:
        names = list(profile.actions.names)
        if profile.switches.list_phrase_key_00 and "forward:0" in profile.phrases:
            names = ["forward:0", *(n for n in names if n != PAUSE)]
    return [n for n in names if n != record.chosen]


def tier_one(record: DecisionRecord, tier: Tier, profile: WhyProfile) -> Explained:
    texts = profile.tier1.get(tier)
    if texts is None:
        raise RecordError(
            "unknown_tier", f"tier: the {profile.name} profile cannot explain tier {tier}", "tier"
        )
    template = texts.why
    if profile.switches.tier_1_8_typo and texts.why_with_typo:
        template = texts.why_with_typo
    suffix_template = texts.why_not_suffix
    # A rule that yielded to people speaks of as many as it yielded to (the record says).
    count = len(record.yielded_to)
    if count > 1:
        template = texts.why_many or template
        suffix_template = texts.why_not_suffix_many or suffix_template
    # The Enforcer's texts name the waypoint it heads for; the others have no {waypoint}.
    waypoint = goal_name(record, profile.waypoints)
    why = template.format(action=profile.ing(record.chosen), waypoint=waypoint, count=count)
    suffix = suffix_template.format(waypoint=waypoint, count=count)
    lines: list[WhyNotAnswer] = []
    honour_vetoes = tier not in _VETOES_IGNORED
    for name in _tier_one_alternatives(record, profile):
        if honour_vetoes and name in record.vetoes:
            line = vetoed_line(profile, name, record.vetoes[name])
            if line is not None:
                lines.append(line)
            continue
        text = profile.templates["tier1_why_not"].format(
            alternative=profile.base(name), suffix=suffix
        )
        lines.append(WhyNotAnswer(name, text))
    return Explained(
        decision=record.decision,
        profile=profile.name,
        branch=tier,
        tier=tier,
        why=why,
        confidence=texts.confidence.format(waypoint=waypoint),
        why_not=lines,
    )

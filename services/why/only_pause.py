"""The answer when tier 1 left only the pause (docs/why.md §9)."""

from __future__ import annotations

from common.actions import parse_action
from common.records import DecisionRecord
from services.why.explained import Explained, action_order, vetoed_line
from services.why.profile import WhyProfile

_AVOID_WALLS = frozenset({"AvoidWalls", "AvoidObstacles"})


def only_pause(record: DecisionRecord, profile: WhyProfile) -> Explained:
    walls_only = all(
        parse_action(name).kind == "forward" and vetoer in _AVOID_WALLS
        for name, vetoer in record.vetoes.items()
    )
    variant = "moves" if walls_only and record.vetoes else "other"
    lines = [
        line
        for name in sorted(record.vetoes, key=action_order)
        if (line := vetoed_line(profile, name, record.vetoes[name])) is not None
    ]
    return Explained(
        decision=record.decision,
        profile=profile.name,
        branch="only_pause",
        tier="tier3",
        why=profile.only_pause[f"{variant}_why"],
        confidence=profile.only_pause[f"{variant}_confidence"],
        why_not=lines,
    )

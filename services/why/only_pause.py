"""The answer when tier 1 left only the pause (docs/why.md §9)."""

from __future__ import annotations

from common.actions import parse_action
from common.records import DecisionRecord
from services.why.explained import Explained, action_order, vetoed_line
from services.why.profile import WhyProfile

_AVOID_WALLS = frozenset({"AvoidWalls", "AvoidObstacles"})
_AVOID_PEOPLE = "AvoidPeople"


def only_pause(record: DecisionRecord, profile: WhyProfile) -> Explained:
    def walls(name: str, vetoer: str) -> bool:
        return parse_action(name).kind == "forward" and vetoer in _AVOID_WALLS

    walls_only = all(walls(name, vetoer) for name, vetoer in record.vetoes.items())
    # People too close (and walls at most besides): moving would bring the robot to someone.
    people = _AVOID_PEOPLE in record.vetoes.values() and all(
        vetoer == _AVOID_PEOPLE or walls(name, vetoer) for name, vetoer in record.vetoes.items()
    )
    variant = "moves" if walls_only and record.vetoes else "people" if people else "other"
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

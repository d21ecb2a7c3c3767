"""The three answers to one decision: "Why did you do that?", "How sure are you?" and
"Why not <alternative>?", for tier-3 votes, tier-1 mandates and the only-pause case.

Pure functions of a validated DecisionRecord and a Profile (docs/why.md §3-§10).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cache
from typing import Any

from common.actions import PAUSE, parse_action
from common.records import DecisionRecord, WhyNotAnswer
from common.validation import RecordError, offered_actions, only_pause_left, validate_record
from services.why.profile import Profile
from services.why.stats import TierThreeStats, tier_three_stats
from services.why.wording import join_list, join_list_dropping_second_to_last

#: Tiers whose why-not answers ignore vetoes: the mandate came before any veto.
_VETOES_IGNORED = frozenset({"victory", "1.7", "1.8"})
_AVOID_WALLS = frozenset({"AvoidWalls", "AvoidObstacles"})


@dataclass(frozen=True)
class Explained:
    """All answers to one decision, with the statistics they were computed from."""

    decision: int
    profile: str
    #: "tier3", "victory", an original code "1.2" ... "1.8", or "only_pause".
    branch: str
    tier: str
    why: str
    confidence: str
    why_not: list[WhyNotAnswer]
    stats: dict[str, Any] = field(default_factory=dict)

    def why_not_text(self, action: str) -> str | None:
        for line in self.why_not:
            if line.action == action:
                return line.text
        return None


@cache
def _order(name: str) -> tuple[int, int]:
    return parse_action(name).order


def _check_advisors(record: DecisionRecord, profile: Profile) -> None:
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


def _check_tier(tier: str, profile: Profile) -> None:
    if tier not in ("victory", "tier3") and not profile.switches.original_tier_codes:
        raise RecordError(
            "unknown_tier",
            f"tier: {tier} is a tier of the original SemaFORR, not of the {profile.name} "
            "profile; use the semaforr-2021 profile",
            "tier",
        )


def _is_only_pause(record: DecisionRecord, tier: str, profile: Profile) -> bool:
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


def explain(record: DecisionRecord, profile: Profile, *, hypothetical: bool = False) -> Explained:
    """Every answer to one decision. Raises RecordError (naming the field) for a bad record.

    `hypothetical` words a tier-3 answer as "I would ..." (the what-if question).
    """
    tier = validate_record(record, profile.actions)
    _check_tier(tier, profile)
    _check_advisors(record, profile)
    if tier == "tier3" and not _is_only_pause(record, tier, profile):
        return _tier_three(record, profile, hypothetical)
    explained = (
        _tier_one(record, tier, profile) if tier != "tier3" else _only_pause(record, profile)
    )
    if hypothetical:
        explained = replace(explained, why=_would(explained.why, profile.base(record.chosen)))
    return explained


def _would(why: str, action: str) -> str:
    """A tier-1 or only-pause answer as what the robot would do ("I would ...")."""
    if why.startswith("I decided to "):
        return "I would " + why[len("I decided to ") :]
    reason = why if why.startswith("I ") else why[0].lower() + why[1:]
    return f"I would {action} because {reason}"


# ----------------------------------------------------------------------------- tier 3


def _rationale_texts(profile: Profile, advisor: str) -> tuple[str, str, str]:
    r = profile.rationale(advisor)
    return ("", "", "") if r is None else (r.support, r.opposition, r.why_not)


def _why_sentence(stats: TierThreeStats, profile: Profile, action: str, hypothetical: bool) -> str:
    low, high = profile.mention_band
    table = profile.t_support
    clause = profile.templates["clause"]
    # (phrase index, phrase, rationale) per side, advisors in name order.
    support: list[tuple[int, str, str]] = []
    opposition: list[tuple[int, str, str]] = []
    t_support = stats.t_support
    for advisor in sorted(t_support):
        t = t_support[advisor]
        if low < t <= high:
            continue
        sup, opp, _ = _rationale_texts(profile, advisor)
        index = table.index(t)
        phrase = table.phrase(t)
        if t > high:
            support.append((index, phrase, sup))
        else:
            opposition.append((index, phrase, opp))
    sw = profile.switches
    if sw.mention == "every":
        sup_text = join_list(
            [clause.format(phrase=p, rationale=r) for _, p, r in support], sw.serial_comma_why
        )
        opp_text = join_list(
            [clause.format(phrase=p, rationale=r) for _, p, r in opposition], sw.serial_comma_why
        )
    else:
        sup_text = _strongest_side(support, strongest=max, profile=profile, opposing=False)
        opp_text = _strongest_side(opposition, strongest=min, profile=profile, opposing=True)
    templates = profile.templates
    prefix = "what_if" if hypothetical else "why"
    if not sup_text:
        return templates[f"{prefix}_without_support"].format(action=action)
    if opp_text:
        return templates[f"{prefix}_with_opposition"].format(
            opposition=opp_text, action=action, support=sup_text
        )
    return templates[prefix].format(action=action, support=sup_text)


def _strongest_side(
    members: list[tuple[int, str, str]],
    strongest: Any,
    profile: Profile,
    opposing: bool,
) -> str:
    """The original's side: only the strongest bucket; its first member says the phrase,
    later members give their bare rationale (docs/why.md §5)."""
    if not members:
        return ""
    bucket = strongest(index for index, _, _ in members)
    chosen = [(p, r) for index, p, r in members if index == bucket]
    items = [profile.templates["clause"].format(phrase=chosen[0][0], rationale=chosen[0][1])]
    items += [r for _, r in chosen[1:]]
    mild = bucket != (0 if opposing else len(profile.t_support.bounds) - 1)
    if opposing and mild and profile.switches.mild_opposition_join_defect:
        return join_list_dropping_second_to_last(items)
    return join_list(items, profile.switches.serial_comma_why)


def _confidence_sentence(stats: TierThreeStats, profile: Profile) -> str:
    n_g = len(profile.agreement.bounds)
    g = (n_g - 1) - profile.agreement.index(stats.agreement)
    o = profile.overall_support.index(stats.overall_support)
    c = profile.confidence.index(stats.confidence)
    words = {
        "c": profile.confidence.phrase(stats.confidence),
        "g": profile.agreement.phrase(stats.agreement),
        "r": profile.templates["support_sentence"].format(
            phrase=profile.overall_support.phrase(stats.overall_support)
        ),
    }
    t = profile.templates
    if g == c and o == c:
        key = "confidence_both"
    elif g == c:
        key = "confidence_agreement"
    elif o == c:
        key = "confidence_support"
    elif o > c > g:
        key = "confidence_concede_agreement"
    elif g > c > o:
        key = "confidence_concede_support"
    else:
        key = "confidence_both"
    return t[key].format(**words)


def _vetoed_line(profile: Profile, action: str, vetoer: str) -> WhyNotAnswer | None:
    reason = profile.veto_reasons.get(vetoer)
    if reason is None:
        return None
    text = profile.templates["vetoed"].format(alternative=profile.base(action), reason=reason)
    return WhyNotAnswer(action, text)


def _why_not_lines(
    record: DecisionRecord, stats: TierThreeStats, profile: Profile
) -> tuple[list[WhyNotAnswer], dict[str, float], dict[str, dict[str, float]]]:
    lines: list[WhyNotAnswer] = []
    for action in sorted(record.vetoes, key=_order):
        line = _vetoed_line(profile, action, record.vetoes[action])
        if line is not None:
            lines.append(line)
    k = stats.chosen
    t_k = stats.t_support
    advisors = sorted(t_k)
    rationales = {a: _rationale_texts(profile, a)[2] for a in advisors}
    threshold = profile.clear_preference
    t = profile.templates
    serial = profile.switches.serial_comma_why_not
    chosen_ing = profile.ing(k)
    t_chosen = stats.overall[k]
    differences: dict[str, float] = {}
    deltas: dict[str, dict[str, float]] = {}
    for j, t_j in stats.overall.items():
        if j == k:
            continue
        diff = t_chosen - t_j
        favour_k: list[str] = []
        favour_j: list[str] = []
        per_advisor: dict[str, float] = {}
        for advisor in advisors:
            delta = t_k[advisor] - stats.t_of(advisor, j)
            per_advisor[advisor] = delta
            if delta > threshold:
                favour_k.append(rationales[advisor])
            elif delta < -threshold:
                favour_j.append(rationales[advisor])
        differences[j] = diff
        deltas[j] = per_advisor
        words = {
            "alternative": profile.ing(j),
            "chosen": chosen_ing,
            "difference": profile.support_difference.phrase(diff),
            "for": join_list(favour_k, serial),
            "against": join_list(favour_j, serial),
        }
        if favour_k and favour_j:
            key = "why_not_both"
        elif favour_k:
            key = "why_not_for"
        elif favour_j:
            key = "why_not_against"
        else:
            key = "why_not_neither"
        lines.append(WhyNotAnswer(j, t[key].format(**words)))
    return lines, differences, deltas


def _substitute_plan(text: str, record: DecisionRecord, profile: Profile) -> str:
    if record.plan_active and profile.switches.plan_substitution:
        return text.replace("target", "waypoint")
    return text


def _tier_three(record: DecisionRecord, profile: Profile, hypothetical: bool) -> Explained:
    stats = tier_three_stats(record.comments, record.chosen, _order, profile.switches.spread)
    why = _why_sentence(stats, profile, profile.base(record.chosen), hypothetical)
    confidence = _confidence_sentence(stats, profile)
    lines, differences, deltas = _why_not_lines(record, stats, profile)
    if record.plan_active and profile.switches.plan_substitution:
        why = _substitute_plan(why, record, profile)
        confidence = _substitute_plan(confidence, record, profile)
        lines = [WhyNotAnswer(x.action, _substitute_plan(x.text, record, profile)) for x in lines]
    return Explained(
        decision=record.decision,
        profile=profile.name,
        branch="tier3",
        tier="tier3",
        why=why,
        confidence=confidence,
        why_not=lines,
        stats={
            "t_support": stats.t_support,
            "agreement": stats.agreement,
            "overall_support": stats.overall_support,
            "confidence": stats.confidence,
            "overall_support_diff": differences,
            "t_support_diff": deltas,
        },
    )


# ----------------------------------------------------------------------------- tier 1


def _tier_one_alternatives(record: DecisionRecord, profile: Profile) -> list[str]:
    if profile.switches.tier1_alternatives == "candidates":
        names = sorted(offered_actions(record), key=_order)
    else:
        names = list(profile.actions.names)
        if profile.switches.list_phrase_key_00 and "forward:0" in profile.phrases:
            names = ["forward:0", *(n for n in names if n != PAUSE)]
    return [n for n in names if n != record.chosen]


def _tier_one(record: DecisionRecord, tier: str, profile: Profile) -> Explained:
    texts = profile.tier1.get(tier)
    if texts is None:
        raise RecordError(
            "unknown_tier", f"tier: the {profile.name} profile cannot explain tier {tier}", "tier"
        )
    template = texts.why
    if profile.switches.tier_1_8_typo and texts.why_with_typo:
        template = texts.why_with_typo
    why = template.format(action=profile.ing(record.chosen))
    lines: list[WhyNotAnswer] = []
    honour_vetoes = tier not in _VETOES_IGNORED
    for name in _tier_one_alternatives(record, profile):
        if honour_vetoes and name in record.vetoes:
            line = _vetoed_line(profile, name, record.vetoes[name])
            if line is not None:
                lines.append(line)
            continue
        text = profile.templates["tier1_why_not"].format(
            alternative=profile.base(name), suffix=texts.why_not_suffix
        )
        lines.append(WhyNotAnswer(name, text))
    return Explained(
        decision=record.decision,
        profile=profile.name,
        branch=tier,
        tier=tier,
        why=why,
        confidence=texts.confidence,
        why_not=lines,
    )


# ----------------------------------------------------------------------------- only the pause


def _only_pause(record: DecisionRecord, profile: Profile) -> Explained:
    walls_only = all(
        parse_action(name).kind == "forward" and vetoer in _AVOID_WALLS
        for name, vetoer in record.vetoes.items()
    )
    variant = "moves" if walls_only and record.vetoes else "other"
    lines = [
        line
        for name in sorted(record.vetoes, key=_order)
        if (line := _vetoed_line(profile, name, record.vetoes[name])) is not None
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


# ----------------------------------------------------------------------------- one alternative


def resolve_alternative(text: str, profile: Profile) -> str:
    """An alternative named by action ("left:2") or phrase ("bear left", "bearing left")."""
    name = profile.resolve_action(text)
    if name is None:
        close = profile.suggestions(text)
        guess = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
        shown = text if len(text) <= 60 else text[:60] + "..."
        raise RecordError(
            "unknown_action",
            f"alternative: {shown!r} is not an action I know; {guess}I can be asked about: "
            f"{', '.join(profile.action_phrases)} (or an action name such as left:2)",
            "alternative",
        )
    return name


def why_not_one(
    record: DecisionRecord, explained: Explained, profile: Profile, alternative: str
) -> WhyNotAnswer:
    """The answer to "Why not <alternative>?", also for an action this decision did not offer."""
    name = resolve_alternative(alternative, profile)
    if name == record.chosen:
        raise RecordError(
            "alternative_is_chosen",
            f"alternative: {name!r} is the action I chose, not an alternative",
            "alternative",
        )
    text = explained.why_not_text(name)
    if text is not None:
        return WhyNotAnswer(name, text)
    if explained.branch not in ("tier3", "only_pause"):
        texts = profile.tier1[explained.branch]
        line = profile.templates["tier1_why_not"].format(
            alternative=profile.base(name), suffix=texts.why_not_suffix
        )
        return WhyNotAnswer(name, line)
    offered = {parse_action(c).kind for c in offered_actions(record)}
    kind = parse_action(name).kind
    turning = kind in ("left", "right")
    if turning and not offered & {"left", "right"}:
        key = "not_offered_turn"
    elif not turning and offered <= {"left", "right"}:
        key = "not_offered_move"
    else:
        key = "not_offered"
    return WhyNotAnswer(name, profile.templates[key].format(alternative=profile.base(name)))

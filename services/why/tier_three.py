"""Tier-3 answers: why the vote chose the action, how sure the robot is, and why not each
alternative, from the Advisors' t-support (docs/why.md §4-§7)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from common.records import DecisionRecord, WhyNotAnswer
from services.why.explained import Explained, action_order, vetoed_line
from services.why.profile import WhyProfile
from services.why.stats import TierThreeStats, tier_three_stats
from services.why.waypoints import current_waypoint
from services.why.wording import join_list, join_list_dropping_second_to_last


@dataclass(frozen=True)
class Comparison:
    """The chosen action against one alternative: the why-not line and its numbers."""

    line: WhyNotAnswer
    #: The chosen action's overall support minus the alternative's.
    difference: float
    #: Per Advisor: its t-support for the chosen action minus that for the alternative.
    deltas: dict[str, float]


def _rationale_texts(
    profile: WhyProfile, advisor: str, waypoint: str | None
) -> tuple[str, str, str]:
    """The advisor's support, opposition and why-not texts; `waypoint` names the waypoint the
    decision heads for (None: the target), which the texts that speak of the target take."""
    r = profile.rationale(advisor)
    if r is None:
        return ("", "", "")
    r = r.heading_for(waypoint)
    return (r.support, r.opposition, r.why_not)


def _heading_for(record: DecisionRecord, profile: WhyProfile) -> str | None:
    """The name of the waypoint a tier-3 decision steers toward, None when it is the target."""
    waypoint = current_waypoint(record)
    return None if waypoint is None else profile.waypoints.name(waypoint)


def _why_sentence(
    stats: TierThreeStats,
    profile: WhyProfile,
    action: str,
    hypothetical: bool,
    waypoint: str | None,
) -> str:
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
        sup, opp, _ = _rationale_texts(profile, advisor, waypoint)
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
    strongest: Callable[..., int],
    profile: WhyProfile,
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


def _confidence_sentence(stats: TierThreeStats, profile: WhyProfile) -> str:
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


def _vetoed_lines(record: DecisionRecord, profile: WhyProfile) -> list[WhyNotAnswer]:
    lines = []
    for action in sorted(record.vetoes, key=action_order):
        line = vetoed_line(profile, action, record.vetoes[action])
        if line is not None:
            lines.append(line)
    return lines


def _comparisons(
    stats: TierThreeStats, profile: WhyProfile, waypoint: str | None
) -> list[Comparison]:
    """The chosen action against every other candidate, in listing order."""
    k = stats.chosen
    t_k = stats.t_support
    advisors = sorted(t_k)
    rationales = {a: _rationale_texts(profile, a, waypoint)[2] for a in advisors}
    threshold = profile.clear_preference
    t = profile.templates
    serial = profile.switches.serial_comma_why_not
    chosen_ing = profile.ing(k)
    t_chosen = stats.overall[k]
    out: list[Comparison] = []
    for j, t_j in stats.overall.items():
        if j == k:
            continue
        diff = t_chosen - t_j
        favour_k: list[str] = []
        favour_j: list[str] = []
        deltas: dict[str, float] = {}
        for advisor in advisors:
            delta = t_k[advisor] - stats.t_of(advisor, j)
            deltas[advisor] = delta
            if delta > threshold:
                favour_k.append(rationales[advisor])
            elif delta < -threshold:
                favour_j.append(rationales[advisor])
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
        out.append(Comparison(WhyNotAnswer(j, t[key].format(**words)), diff, deltas))
    return out


def _substitute_plan(text: str, record: DecisionRecord, profile: WhyProfile) -> str:
    if record.plan_active and profile.switches.plan_substitution:
        return text.replace("target", "waypoint")
    return text


def tier_three(record: DecisionRecord, profile: WhyProfile, hypothetical: bool) -> Explained:
    """The answers to a decision of the vote (`hypothetical`: what the robot would do)."""
    stats = tier_three_stats(record.comments, record.chosen, action_order, profile.switches.spread)
    waypoint = _heading_for(record, profile)
    why = _why_sentence(stats, profile, profile.base(record.chosen), hypothetical, waypoint)
    confidence = _confidence_sentence(stats, profile)
    comparisons = _comparisons(stats, profile, waypoint)
    lines = _vetoed_lines(record, profile) + [c.line for c in comparisons]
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
            "overall_support_diff": {c.line.action: c.difference for c in comparisons},
            "t_support_diff": {c.line.action: c.deltas for c in comparisons},
        },
    )

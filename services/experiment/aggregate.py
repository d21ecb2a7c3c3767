"""What a run's explanations add up to, counted as they stream in (nothing is kept whole):
decisions by tier, explanation time, unique phrasings, readability and the distributions of
the paper's Table 5."""

from __future__ import annotations

import statistics
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Any

from common.records import Explanation
from services.experiment.readability import coleman_liau
from services.why.profile import WhyProfile, load_profile

QUESTIONS = ("why", "confidence", "why_not")
TIERS = ("tier1", "tier3")
LEVELS = ("low", "medium", "high")


def tier_of(e: Explanation) -> str:
    """The paper's tiers: tier 1 decided (Victory, or AvoidWalls left only the pause), or tier 3."""
    return "tier3" if e.tier == "tier3" and e.stats else "tier1"


def _level(profile: WhyProfile, name: str, value: float) -> str:
    """low / medium / high by the paper's intervals (Table 3); for G, low is disagreement."""
    if name == "G":
        return LEVELS[len(LEVELS) - 1 - min(profile.agreement.index(value), 2)]
    if name == "dt":
        limit = profile.clear_preference
        return "low" if value < -limit else "high" if value > limit else "medium"
    table = {
        "T": profile.overall_support,
        "L": profile.confidence,
        "dT": profile.support_difference,
    }[name]
    return LEVELS[min(table.index(value), 2)]


#: Texts whose grades an Aggregate remembers at most.
GRADES_KEPT = 20_000


@dataclass
class Aggregate:
    profile: WhyProfile = field(default_factory=load_profile)
    decisions: Counter[str] = field(default_factory=Counter)
    explain_ms: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    phrasings: dict[tuple[str, str], set[str]] = field(default_factory=lambda: defaultdict(set))
    grades: dict[tuple[str, str], list[float]] = field(default_factory=lambda: defaultdict(list))
    levels: dict[str, Counter[str]] = field(default_factory=lambda: defaultdict(Counter))
    #: Raw values for the histograms.
    values: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    #: Texts graded already (most sentences recur); bounded by GRADES_KEPT.
    _grade_cache: dict[str, float] = field(default_factory=dict)

    def _grade(self, text: str) -> float:
        grade = self._grade_cache.get(text)
        if grade is None:
            if len(self._grade_cache) >= GRADES_KEPT:
                self._grade_cache.clear()  # start afresh: the grades are the same
            grade = self._grade_cache[text] = coleman_liau(text)
        return grade

    def add(self, e: Explanation) -> None:
        tier = tier_of(e)
        self.decisions[tier] += 1
        if e.elapsed_ms is not None:
            self.explain_ms[tier].append(e.elapsed_ms)
        texts = {
            "why": [e.answers.why or ""],
            "confidence": [e.answers.confidence or ""],
            "why_not": [x.text for x in e.answers.why_not or ()],
        }
        for question, items in texts.items():
            for text in items:
                if text:
                    self.phrasings[(question, tier)].add(text)
                    self.grades[(question, tier)].append(self._grade(text))
        if tier == "tier3":
            stats = e.stats
            singles = {
                "G": stats.get("agreement"),
                "T": stats.get("overall_support"),
                "L": stats.get("confidence"),
            }
            for name, value in singles.items():
                if value is not None:
                    self.levels[name][_level(self.profile, name, value)] += 1
                    self.values[name].append(value)
            for value in stats.get("overall_support_diff", {}).values():
                self.levels["dT"][_level(self.profile, "dT", value)] += 1
                self.values["dT"].append(value)
            for row in stats.get("t_support_diff", {}).values():
                for value in row.values():
                    self.levels["dt"][_level(self.profile, "dt", value)] += 1
                    self.values["dt"].append(value)

    def report(self) -> dict[str, Any]:
        def mean(values: list[float]) -> float:
            return statistics.fmean(values) if values else 0.0

        every = [v for t in TIERS for v in self.explain_ms[t]]
        unique = {q: {t: len(self.phrasings[(q, t)]) for t in TIERS} for q in QUESTIONS}
        for q in QUESTIONS:
            unique[q]["all"] = len(self.phrasings[(q, "tier1")] | self.phrasings[(q, "tier3")])
        readability: dict[str, dict[str, float]] = {}
        for q in QUESTIONS:
            readability[q] = {t: mean(self.grades[(q, t)]) for t in TIERS}
            readability[q]["all"] = mean(self.grades[(q, "tier1")] + self.grades[(q, "tier3")])
        overall = {t: mean([g for q in QUESTIONS for g in self.grades[(q, t)]]) for t in TIERS}
        overall["all"] = mean([g for key, grades in self.grades.items() for g in grades])
        readability["overall"] = overall
        distributions = {}
        for name in ("G", "T", "L", "dt", "dT"):
            total = sum(self.levels[name].values())
            distributions[name] = {
                lv: (self.levels[name][lv] / total if total else 0.0) for lv in LEVELS
            }
        return {
            "decisions": {
                "tier1": self.decisions["tier1"],
                "tier3": self.decisions["tier3"],
                "total": self.decisions["tier1"] + self.decisions["tier3"],
            },
            "explain_ms": {
                "tier1": mean(self.explain_ms["tier1"]),
                "tier3": mean(self.explain_ms["tier3"]),
                "all": mean(every),
            },
            "unique_phrasings": unique,
            "readability": readability,
            "distributions": distributions,
        }

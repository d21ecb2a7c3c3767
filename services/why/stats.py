"""Tier-3 statistics of one decision: t-support, agreement G, overall support T, confidence L.

Follows docs/why.md §4: sums in the order the comments were given (advisors) and in action
order (column totals), a two-pass mean-then-squares spread, and exact zero tests on the
spread. `sample` divides by n - 1 as the paper's numbers require; `population` by n as
the original code does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

Spread = Literal["sample", "population"]


@dataclass(frozen=True)
class TierThreeStats:
    """Everything the three tier-3 answers are computed from."""

    chosen: str
    #: advisor -> action -> t-support, for every advisor that commented on the chosen action.
    t: dict[str, dict[str, float]]
    #: action -> column total C_j, in action order, for every commented action.
    totals: dict[str, float]
    #: action -> overall support T_j.
    overall: dict[str, float]
    agreement: float
    confidence: float

    @property
    def t_support(self) -> dict[str, float]:
        """advisor -> t_ik for the chosen action."""
        k = self.chosen
        return {advisor: row[k] for advisor, row in self.t.items()}

    @property
    def overall_support(self) -> float:
        return self.overall[self.chosen]

    def t_of(self, advisor: str, action: str) -> float:
        """t_ij, taken as 0 where the advisor did not comment on the action."""
        return self.t[advisor].get(action, 0.0)


def _spread(values: list[float], mean: float, spread: Spread) -> float:
    n = len(values)
    denominator = n - 1 if spread == "sample" else n
    if denominator <= 0:
        return 0.0
    return math.sqrt(sum((v - mean) * (v - mean) for v in values) / denominator)


def tier_three_stats(
    comments: dict[str, dict[str, float]],
    chosen: str,
    action_order: Callable[[str], Any],
    spread: Spread,
) -> TierThreeStats:
    """Compute the statistics; `action_order` is the sort key of action names."""
    t: dict[str, dict[str, float]] = {}
    sums: dict[str, float] = {}
    counts: dict[str, int] = {}
    for advisor, row in comments.items():
        if not row:
            continue
        values = list(row.values())
        mean = sum(values) / len(values)
        sd = _spread(values, mean, spread)
        if chosen in row:
            if sd == 0.0:
                t[advisor] = dict.fromkeys(row, 0.0)
            else:
                t[advisor] = {a: (c - mean) / sd for a, c in row.items()}
        for action, strength in row.items():
            sums[action] = sums.get(action, 0.0) + strength
            counts[action] = counts.get(action, 0) + 1
    totals = {a: sums[a] for a in sorted(sums, key=action_order)}
    column = list(totals.values())
    mean_c = sum(column) / len(column)
    sd_c = _spread(column, mean_c, spread)
    if sd_c == 0.0:
        overall = dict.fromkeys(totals, 0.0)
    else:
        overall = {a: (c - mean_c) / sd_c for a, c in totals.items()}
    p = totals[chosen] / (10.0 * counts[chosen])
    agreement = 2.0 * p * (1.0 - p)
    return TierThreeStats(
        chosen=chosen,
        t=t,
        totals=totals,
        overall=overall,
        agreement=agreement,
        confidence=(0.5 - agreement) * overall[chosen],
    )

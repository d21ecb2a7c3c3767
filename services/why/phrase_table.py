"""The profiles' one lookup: a value takes the phrase of its interval (docs/why.md §2.2)."""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class PhraseTable:
    """Ascending (upper bound, phrase) pairs: a value gets the first phrase whose bound >= it."""

    bounds: tuple[float, ...]
    phrases: tuple[str, ...]

    @classmethod
    def from_pairs(cls, pairs: list[list[Any]]) -> PhraseTable:
        bounds = tuple(float(b) for b, _ in pairs)
        if list(bounds) != sorted(bounds):
            raise ValueError(f"phrase table bounds are not ascending: {bounds}")
        return cls(bounds, tuple(str(p) for _, p in pairs))

    def index(self, value: float) -> int:
        """Position of the value's interval; len(self.bounds) above the last bound (or NaN)."""
        if value != value:  # NaN lies in no interval
            return len(self.bounds)
        return bisect.bisect_left(self.bounds, value)

    def phrase(self, value: float) -> str:
        i = self.index(value)
        return self.phrases[i] if i < len(self.phrases) else ""

    def clamped_index(self, value: float) -> int:
        """The interval's position, a value above the last bound taking the last interval."""
        return min(self.index(value), len(self.bounds) - 1)

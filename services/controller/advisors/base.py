"""The one small interface every tier-3 Advisor implements."""

from __future__ import annotations

from typing import Protocol

import numpy as np
import numpy.typing as npt

from services.controller.situation import Situation

FloatArray = npt.NDArray[np.float64]


class Advisor(Protocol):
    """A good reason, as a procedure: raw values over the candidates (higher is better)."""

    @property
    def name(self) -> str: ...

    @property
    def turns_only(self) -> bool:
        """GoAround only judges turns."""
        ...

    def values(self, situation: Situation) -> FloatArray | None:
        """Raw values aligned with `situation.candidates`, or None if it does not comment."""
        ...

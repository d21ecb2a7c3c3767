"""The five commonsense Advisors (docs/semaforr.md §4.3), which comment in every decision."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from services.controller.advisors.base import FloatArray
from services.controller.situation import Situation


@dataclass(frozen=True)
class Greedy:
    """Get close to the target: v = -dist(p, T)."""

    name: str = "Greedy"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        return -np.hypot(s.px - s.target[0], s.py - s.target[1])


@dataclass(frozen=True)
class ElbowRoom:
    """Get far away from obstacles: v = distance from p to the nearest scan endpoint."""

    name: str = "ElbowRoom"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        return s.scan.clearance(s.px, s.py)


@dataclass(frozen=True)
class BigStep:
    """Take a long step: v = dist(p, c)."""

    name: str = "BigStep"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        return np.hypot(s.px - s.scan.x, s.py - s.scan.y)


@dataclass(frozen=True)
class Explorer:
    """Go to unfamiliar locations: v = -sum over visited h of 1 / max(1, dist(p, h))."""

    name: str = "Explorer"
    turns_only: bool = False

    def values(self, s: Situation) -> FloatArray | None:
        if s.visited.shape[0] == 0:
            return np.zeros(len(s.candidates))
        dx = s.px[:, None] - s.visited[None, :, 0]
        dy = s.py[:, None] - s.visited[None, :, 1]
        return np.asarray(-(1.0 / np.maximum(1.0, np.hypot(dx, dy))).sum(axis=1), dtype=np.float64)


@dataclass(frozen=True)
class GoAround:
    """Turn away from nearby obstacles: +-k / dF toward or away from the more open side."""

    name: str = "GoAround"
    turns_only: bool = True

    def values(self, s: Situation) -> FloatArray | None:
        rho = s.scan.ranges
        half = rho.shape[0] // 2
        ahead = max(0.1, (rho[half - 1] + rho[half]) / 2)
        right = float(rho[:half].mean())
        left = float(rho[half:-1].sum()) / half
        k = s.turn_intensity.astype(np.float64)
        if right == left:
            return np.asarray(np.abs(k) / ahead, dtype=np.float64)
        open_sign = 1.0 if left > right else -1.0  # left turns carry +k
        return np.asarray(np.sign(k) * open_sign * np.abs(k) / ahead, dtype=np.float64)


COMMONSENSE = {a.name: a for a in (BigStep(), ElbowRoom(), Explorer(), GoAround(), Greedy())}

"""Plans that alternate: the same few routes proposed in turn for one target.

Each replan sees a little more of the floor, and two ways whose guessed costs are close can
win in turn, so the robot turns back and forth between them and follows neither. When a new
plan is essentially one made before for this target (two or more plans back) while the plan
just before it was not, the plans alternate: tier 2 then commits to the new plan for a while,
replanning only when a seen wall blocks it.
"""

from __future__ import annotations

import itertools
import math
from collections import deque

import numpy as np
import numpy.typing as npt

from services.controller.tier2.params import OscillationParams

FloatArray = npt.NDArray[np.float64]


class Oscillation:
    """The target's last plans, and how many more decisions tier 2 stays committed."""

    def __init__(self, params: OscillationParams) -> None:
        self.params = params
        self._recent: deque[FloatArray] = deque(maxlen=max(params.memory, 1))
        self._hold = 0

    def new_target(self) -> None:
        """A new target: its plans are new, and nothing is held."""
        self._recent.clear()
        self._hold = 0

    @property
    def holding(self) -> bool:
        """Whether the current plan is held (no budget or no-progress replans)."""
        return self._hold > 0

    def tick(self) -> None:
        """One decision passed."""
        self._hold = max(self._hold - 1, 0)

    def release(self) -> None:
        """The held plan was blocked by a seen wall: the hold ends."""
        self._hold = 0

    def planned(self, route: FloatArray) -> bool:
        """A new plan's route (its points, n x 2): True when it makes the plans alternate,
        and tier 2 is from now on committed to it."""
        p = self.params
        if p.memory == 0:
            return False
        samples = resample(route, p.step)
        earlier = list(self._recent)
        self._recent.append(samples)
        if len(earlier) < 2 or same_route(samples, earlier[-1], p.same_within):
            return False
        if any(same_route(samples, old, p.same_within) for old in earlier[:-1]):
            self._hold = p.commit_for
            return True
        return False


def resample(route: FloatArray, step: float) -> FloatArray:
    """Points along the polyline every `step` m (its ends included)."""
    pts = np.asarray(route, dtype=np.float64).reshape(-1, 2)
    if pts.shape[0] < 2:
        return pts.copy()
    out = [pts[:1]]
    for a, b in itertools.pairwise(pts):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        t = (np.arange(1, n + 1) / n)[:, None]
        out.append(a + t * (b - a))
    return np.concatenate(out)


def same_route(new: FloatArray, old: FloatArray, within: float) -> bool:
    """Whether `new` essentially retraces `old`: every sample of `new` past its first
    `within` m lies within `within` of a sample of `old`, and `old`'s end is `new`'s. The
    start is left out: the robot has moved since the old plan."""
    if new.shape[0] == 0 or old.shape[0] == 0:
        return False
    if float(np.hypot(*(new[-1] - old[-1]))) > within:
        return False
    away = np.hypot(new[:, 0] - new[0, 0], new[:, 1] - new[0, 1]) > within
    tail = new[away]
    if tail.shape[0] == 0:
        return True
    d = np.hypot(tail[:, None, 0] - old[None, :, 0], tail[:, None, 1] - old[None, :, 1])
    return bool((d.min(axis=1) <= within).all())

"""What tier 3 judges: the candidates and the pose each is expected to produce
(docs/semaforr.md §2.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from common.actions import ActionSet, parse_action
from common.people import CrowdModel, PeopleSeen
from services.controller.perception import Scan
from services.spatial_model.queries import ModelIndex

FloatArray = npt.NDArray[np.float64]
Mode = Literal["move", "turn"]


@dataclass(frozen=True)
class Situation:
    """One decision state as the Advisors see it."""

    scan: Scan
    target: tuple[float, float]
    mode: Mode
    candidates: tuple[str, ...]
    #: Expected positions p(a), aligned with `candidates`.
    px: FloatArray
    py: FloatArray
    #: Signed turn intensity per candidate: +k left, -k right, 0 for moves and the pause.
    turn_intensity: npt.NDArray[np.int64]
    #: Positions recorded for the current target so far (Explorer's memory), shape (n, 2).
    visited: FloatArray
    #: The learned spatial model, for the spatial Advisors (None before any learning).
    model: ModelIndex | None = None
    #: The people the detector reports and the crowd model learned from what the robot
    #: perceived, for the crowd Advisors (None: a profile that does not look at people).
    people: PeopleSeen | None = None
    crowd: CrowdModel | None = None


def expected_positions(
    scan: Scan, candidates: tuple[str, ...], table: ActionSet
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.int64]]:
    """p(a) for each candidate: a move stops at the obstacle ahead; a turn looks ahead
    along its new heading by the free range there, at most the second-longest move."""
    look_limit = table.forward[-2] if len(table.forward) >= 2 else table.forward[0]
    rho_c = scan.centre_range
    px = np.empty(len(candidates))
    py = np.empty(len(candidates))
    turns = np.zeros(len(candidates), dtype=np.int64)
    for i, name in enumerate(candidates):
        action = parse_action(name)
        if action.kind == "pause":
            px[i], py[i] = scan.x, scan.y
            continue
        if action.kind == "forward":
            d = min(table.forward[action.index - 1], rho_c)
            heading = scan.theta
        else:
            delta = table.turn[action.index - 1] * (1 if action.kind == "left" else -1)
            turns[i] = action.index if action.kind == "left" else -action.index
            # A 2.0 rad turn looks beyond the +-1.92 rad laser: free5 reads the edge beam.
            d = min(scan.free5(delta), look_limit)
            heading = scan.theta + delta
        px[i] = scan.x + d * math.cos(heading)
        py[i] = scan.y + d * math.sin(heading)
    return px, py, turns

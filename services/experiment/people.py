"""The social measures of a whole-system run among people: the legs cut from the task events
(in simulated time), measured over the simulator's track log (services/sim/people)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from common.records import TaskEvent
from services.sim.people.social_runs import LegSpan, heat, legs_social, social
from services.sim.people.track_log import read_tracks
from services.sim.world import World

#: The heat map's cells (m).
HEAT_CELL = 0.5


@dataclass(frozen=True)
class PeopleMeasures:
    #: The whole run's measures, and each finished leg's (in task order).
    run: dict[str, Any]
    legs: list[dict[str, Any] | None]
    heat: npt.NDArray[np.float64]
    cell: float
    #: The most people on the floor at once.
    count: int


def leg_spans(events: list[TaskEvent]) -> list[LegSpan]:
    """Each finished leg, from its "started" event to its end, in task order."""
    began: dict[int, float] = {}
    out = []
    for e in events:
        if e.kind == "started":
            began[e.task] = e.time
        elif e.kind in ("reached", "abandoned") and e.task in began and e.target is not None:
            out.append(LegSpan(e.task, e.target, began.pop(e.task), e.time, e.kind))
    return sorted(out, key=lambda leg: leg.task)


def people_measures(world: World, events: list[TaskEvent], tracks: Path) -> PeopleMeasures | None:
    """None when the run had no people (the simulator kept no track log)."""
    if not tracks.is_file():
        return None
    samples = list(read_tracks(tracks))
    whole = social(samples, world.walls)
    if whole is None:
        return None
    legs = legs_social(samples, leg_spans(events), world.walls)
    count = max((len(s.people) for s in samples if s.people is not None), default=0)
    return PeopleMeasures(whole, legs, heat(samples, world.bounds, HEAT_CELL), HEAT_CELL, count)

"""The social navigation measures of a run (HuNavSim's and SocNavBench's, crowds.md §7), per
run and per leg, from the simulator's track samples: the names every experiment and
bench/social.py report under "social". Contacts with people are the simulator's own (every
one it counted, told robot-on-person and person-on-robot); everything else is measured from
the sampled trajectories (services/sim/people/metrics.py)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import msgspec
import numpy as np
import numpy.typing as npt

from common.people import PeopleTruth
from services.sim.people.metrics import social_metrics
from services.sim.people.track_log import TrackSample
from services.sim.people.tracks import TrackRecorder
from services.sim.world import ROBOT_RADIUS

FloatArray = npt.NDArray[np.float64]
#: The names of the measures, in the order reports list them.
SOCIAL_NAMES = (
    "collisions_robot_on_person",
    "collisions_person_on_robot",
    "collisions_wall",
    "min_distance_to_person_m",
    "avg_distance_to_closest_person_m",
    "intimate_space_time_pct",
    "personal_space_time_pct",
    "social_space_time_pct",
    "time_not_moving_pct",
    "path_length_m",
    "time_to_goal_s",
    "path_irregularity_rad_per_m",
    "path_efficiency",
)


@dataclass(frozen=True)
class LegSpan:
    """One leg of a run in simulated time: from its start to its end (reached or not)."""

    task: int
    target: tuple[float, float]
    start: float
    end: float
    outcome: str


def social(
    samples: Sequence[TrackSample],
    walls: FloatArray,
    goal: tuple[float, float] | None = None,
    robot_radius: float = ROBOT_RADIUS,
) -> dict[str, Any] | None:
    """The measures over `samples` (None: no sample carries the people). Time to goal is
    measured to within the goal's reach when `goal` is given."""
    recorder = TrackRecorder(robot_radius)
    kept = 0
    for s in samples:
        if s.people is not None:
            recorder.add(s.time, s.pose, PeopleTruth(time=s.time, people=s.people))
            kept += 1
    if kept == 0:
        return None
    m = social_metrics(recorder.tracks(), goal=goal, walls=walls)
    out: dict[str, Any] = msgspec.structs.asdict(m)
    contacts = [c for s in samples for c in s.contacts]
    out["collisions_robot_on_person"] = sum(c.kind == "robot_on_person" for c in contacts)
    out["collisions_person_on_robot"] = sum(c.kind == "person_on_robot" for c in contacts)
    return {name: out[name] for name in SOCIAL_NAMES}


def legs_social(
    samples: Sequence[TrackSample], legs: Sequence[LegSpan], walls: FloatArray
) -> list[dict[str, Any] | None]:
    """Each leg's measures: the samples from its start to its end (goal: its target)."""
    times = np.array([s.time for s in samples], dtype=np.float64)
    out = []
    for leg in legs:
        lo = int(np.searchsorted(times, leg.start - 1e-9, side="left"))
        hi = int(np.searchsorted(times, leg.end + 1e-9, side="right"))
        out.append(social(samples[lo:hi], walls, leg.target))
    return out


def heat(
    samples: Sequence[TrackSample],
    bounds: tuple[float, float, float, float],
    cell: float = 0.5,
) -> FloatArray:
    """Where people walked: person-seconds spent in each `cell` m cell of the floor (rows
    are y), from the sampled positions weighted by the time until the next sample."""
    x0, y0, x1, y1 = bounds
    nx, ny = max(1, math.ceil((x1 - x0) / cell)), max(1, math.ceil((y1 - y0) / cell))
    grid = np.zeros((ny, nx))
    withp = [s for s in samples if s.people is not None]
    for k, s in enumerate(withp):
        dt = withp[k + 1].time - s.time if k + 1 < len(withp) else 0.0
        if dt <= 0 or not s.people:
            continue
        xy = np.array([(p.x, p.y) for p in s.people], dtype=np.float64)
        j = np.clip(((xy[:, 0] - x0) / cell).astype(np.int64), 0, nx - 1)
        i = np.clip(((xy[:, 1] - y0) / cell).astype(np.int64), 0, ny - 1)
        np.add.at(grid, (i, j), dt)
    return grid


def summary(rows: Sequence[dict[str, Any] | None]) -> dict[str, Any]:
    """Several runs' or legs' measures in one: counts and lengths summed, least distances
    the least, percentages and the rest averaged (None where none had a value)."""
    present = [r for r in rows if r is not None]
    out: dict[str, Any] = {}
    for name in SOCIAL_NAMES:
        values = [r[name] for r in present if r[name] is not None]
        if name.startswith("collisions") or name == "path_length_m":
            out[name] = sum(values) if values else 0
        elif name == "min_distance_to_person_m":
            out[name] = min(values) if values else None
        else:
            out[name] = float(np.mean(values)) if values else None
    return out

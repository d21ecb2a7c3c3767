"""The crowd planners of tier 2 (the `social` profile): `density`, `risk` and `flow` vote with
the others (planners.py), each over a field that multiplies the distance planner's cost per
metre by how crowded, risky or against the crowd's flow the floor is by the crowd model the
robot learned (crowds.md §5: the original adds 500 x the node's cost to each edge; here the
same idea as a per-metre multiplier, 1 + weight x the cost, so that every planner's objective
stays an integral along a route and any planner can score any candidate).

A node's cost is the largest estimate in its crowd cell and in the cells 0.3 m away in the
four directions (the original's neighbourhood). Flow charges only the flow against the way
the robot travels; a field holds no direction, so the way is the straight line from where
the plan starts to its goal (a route doubling back against a flow is not charged for it).
A planner whose part of the crowd model is still empty (nothing learned) abstains.

The hook into tier 2 is one call: Planner.plan adds `fields(...)` to its objective fields
when the cycle has set a crowd model on it (TierTwo.crowd). With the model it also records
where the chosen route (and the alternative) runs through a crowded stretch
(`crowded_stretches`, crowd.toml [route]), which Why warns of when it describes the route.
"""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import numpy.typing as npt

from common.people import FLOW_DIRECTIONS, CrowdModel
from common.records import CrowdedStretch
from services.controller.crowd_params import CrowdPlannerParams, CrowdRouteParams, people_control
from services.controller.tier2.grid import GridMap

CostArray = npt.NDArray[np.float32]
FloatArray = npt.NDArray[np.float64]
CROWD_PLANNERS = ("density", "risk", "flow")


def _sample(model: CrowdModel, values: FloatArray, xs: FloatArray, ys: FloatArray) -> FloatArray:
    """Each point's cell value (0 off the model's grid)."""
    j = np.floor((xs - model.origin_x) / model.cell).astype(np.int64)
    i = np.floor((ys - model.origin_y) / model.cell).astype(np.int64)
    inside = (i >= 0) & (i < model.height) & (j >= 0) & (j < model.width)
    flat = np.where(inside, i * model.width + j, 0)
    return np.asarray(np.where(inside, values[flat], 0.0))


def _node_costs(model: CrowdModel, values: FloatArray, grid: GridMap, reach: float) -> FloatArray:
    """Per grid cell, the largest estimate at its centre and `reach` m away in 4 directions."""
    xs, ys = grid.centre(np.arange(grid.nx * grid.ny))
    out = _sample(model, values, xs, ys)
    for dx, dy in ((reach, 0.0), (-reach, 0.0), (0.0, reach), (0.0, -reach)):
        out = np.maximum(out, _sample(model, values, xs + dx, ys + dy))
    return out


def against(model: CrowdModel, heading: float) -> FloatArray:
    """Per crowd cell, the flow against travelling along `heading`: each direction's flow
    times how much it opposes the heading (0 for a flow across or along it)."""
    flow = np.asarray(model.flow, dtype=np.float64).reshape(-1, FLOW_DIRECTIONS)
    directions = np.arange(FLOW_DIRECTIONS) * (2 * math.pi / FLOW_DIRECTIONS)
    opposing = np.maximum(0.0, -np.cos(directions - heading))
    return np.asarray(flow @ opposing)


def fields(
    model: CrowdModel | None,
    grid: GridMap,
    planners: tuple[str, ...],
    start: tuple[float, float],
    goal: tuple[float, float],
    params: CrowdPlannerParams | None = None,
) -> dict[str, CostArray]:
    """The multipliers of the crowd planners among `planners` (none before a model)."""
    wanted = [n for n in planners if n in CROWD_PLANNERS]
    if model is None or not model.learned or not wanted:
        return {}
    p = params or people_control().planners
    out: dict[str, CostArray] = {}
    for name in wanted:
        if name == "density":
            values, weight = np.asarray(model.density, dtype=np.float64), p.density_weight
        elif name == "risk":
            values, weight = np.asarray(model.risk, dtype=np.float64), p.risk_weight
        else:
            heading = math.atan2(goal[1] - start[1], goal[0] - start[0])
            values, weight = against(model, heading), p.flow_weight
        if not len(values):
            continue
        cost = _node_costs(model, values, grid, p.neighbourhood)
        out[name] = np.asarray(1.0 + weight * cost, dtype=np.float32)
    return out


def crowded_stretches(
    model: CrowdModel | None, points: FloatArray, params: CrowdRouteParams | None = None
) -> list[CrowdedStretch]:
    """Where the route through `points` (start, waypoints, goal) runs through what the crowd
    model holds crowded: runs of points read every `step` whose cell's density is at least
    `crowded` on `evidence` exposures or more, `min_length` long or longer, each split at the
    waypoints into one stretch per leg (none before a model has learned anything)."""
    if model is None or not model.learned or not model.density or len(points) < 2:
        return []
    p = params or people_control().route
    density = np.asarray(model.density, dtype=np.float64)
    exposures = np.asarray(model.exposures or [0.0] * len(density), dtype=np.float64)
    #: Per point read: its leg, the piece [lo, hi] of the leg it stands for (fractions of
    #: the leg), that piece's length, whether it is crowded, and its density.
    pieces: list[FloatArray] = []
    for k, (a, b) in enumerate(pairwise(np.asarray(points, dtype=np.float64))):
        length = float(np.hypot(*(b - a)))
        n = max(1, math.ceil(length / p.step))
        lo = np.arange(n) / n
        mid = lo + 0.5 / n
        xs, ys = a[0] + mid * (b[0] - a[0]), a[1] + mid * (b[1] - a[1])
        value = _sample(model, density, xs, ys)
        hot = (value >= p.crowded) & (_sample(model, exposures, xs, ys) >= p.evidence)
        piece = np.full(n, length / n)
        pieces.append(np.column_stack([np.full(n, k), lo, lo + 1.0 / n, piece, hot, value]))
    rows = np.concatenate(pieces)
    out: list[CrowdedStretch] = []
    edged = np.concatenate([[False], rows[:, 4] > 0, [False]])
    starts = np.flatnonzero(~edged[:-1] & edged[1:])
    ends = np.flatnonzero(edged[:-1] & ~edged[1:])
    for first, stop in zip(starts, ends, strict=True):
        run = rows[first:stop]
        if float(run[:, 3].sum()) < p.min_length - 1e-9:
            continue
        for leg in np.unique(run[:, 0]).astype(np.int64):
            part = run[run[:, 0] == leg]
            a, b = points[leg], points[leg + 1]
            t0, t1 = float(part[0, 1]), float(part[-1, 2])
            out.append(
                CrowdedStretch(
                    leg=int(leg),
                    x0=float(a[0] + t0 * (b[0] - a[0])),
                    y0=float(a[1] + t0 * (b[1] - a[1])),
                    x1=float(a[0] + t1 * (b[0] - a[0])),
                    y1=float(a[1] + t1 * (b[1] - a[1])),
                    density=float(part[:, 5].max()),
                )
            )
    return out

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
when the cycle has set a crowd model on it (TierTwo.crowd).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from common.people import FLOW_DIRECTIONS, CrowdModel
from services.controller.crowd_params import CrowdPlannerParams, people_control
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

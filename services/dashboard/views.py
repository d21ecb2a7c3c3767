"""What the page is sent, made from the wire records: small JSON-ready dicts with rounded
numbers (centimetres, milliradians), never the records' scans or trail markers' ranges.

The `*View` Structs decode only the fields the page uses, so a DecisionRecord's 660-beam
scan or a spatial model's trail scans are skipped by the decoder instead of built."""

from __future__ import annotations

import base64
from typing import Any

import msgspec

from common.actions import ActionSet
from common.people import FLOW_DIRECTIONS, CrowdModel, PeopleTruth
from common.records import (
    Explanation,
    OccupancyGrid,
    Plan,
    Region,
    RunInfo,
    SensorState,
    TaskEvent,
)
from services.sim.world import World

#: An occupancy grid of more cells than this is not sent (a 200 m x 200 m floor at 10 cm).
MAX_GRID_CELLS = 4_000_000


class DecisionView(msgspec.Struct):
    """The parts of a DecisionRecord the page draws: where, what, and the plan (tier 2)."""

    decision: int
    chosen: str = ""
    run: str = ""
    task: int | None = None
    pose: tuple[float, float, float] | None = None
    target: tuple[float, float] | None = None
    plan: Plan | None = None
    #: The simulated time of the state it was decided at.
    time: float | None = None


class MarkerXY(msgspec.Struct):
    x: float
    y: float


class TrailView(msgspec.Struct):
    markers: list[MarkerXY] = []


class ModelView(msgspec.Struct):
    """A SpatialModel without its trail markers' scans."""

    revision: int = 0
    regions: list[Region] = []
    trails: list[TrailView] = []
    conveyor_cell: float = 2.0
    conveyors: dict[str, int] = {}
    skeleton: list[tuple[int, int]] = []
    run: str = ""


def _r(value: float, digits: int = 2) -> float:
    return round(float(value), digits)


def _pose(pose: tuple[float, float, float] | None) -> list[float] | None:
    if pose is None:
        return None
    return [_r(pose[0]), _r(pose[1]), _r(pose[2], 3)]


def world_view(world: World) -> dict[str, Any]:
    return {
        "name": world.name,
        "bounds": [_r(v) for v in world.bounds],
        "walls": [[_r(v) for v in wall] for wall in world.walls.tolist()],
        "start": [_r(world.start.x), _r(world.start.y), _r(world.start.theta, 3)],
    }


def state_view(state: SensorState) -> dict[str, Any]:
    """The robot's pose and laser scan (ranges to the centimetre)."""
    return {
        "seq": state.seq,
        "time": _r(state.time),
        "pose": [_r(state.pose.x), _r(state.pose.y), _r(state.pose.theta, 3)],
        "angle_min": _r(state.angle_min, 5),
        "angle_increment": _r(state.angle_increment, 7),
        "range_max": _r(state.range_max),
        "ranges": [_r(r) for r in state.ranges],
    }


def feed_item(explanation: Explanation, words: dict[str, str]) -> dict[str, Any]:
    """One line of the live feed: the decision, what it did in words, why and how sure."""
    action = explanation.action or ""
    return {
        "n": explanation.decision,
        "task": explanation.task,
        "tier": explanation.tier,
        "voted": bool(explanation.stats),
        "decided_by": explanation.decided_by or "",
        "action": action,
        "doing": words.get(action, action),
        "why": explanation.answers.why or "",
        "sure": explanation.answers.confidence or "",
        "pose": _pose(explanation.pose),
    }


def task_view(event: TaskEvent) -> dict[str, Any]:
    return {
        "kind": event.kind,
        "task": event.task,
        "target": None if event.target is None else [_r(v) for v in event.target],
        "decisions": event.decisions,
        "decision": event.decision,
        "pose": _pose(event.pose),
    }


def run_view(info: RunInfo) -> dict[str, Any]:
    return {
        "run": info.run,
        "decisions": info.decisions,
        "target": info.target,
        "targets": info.targets,
        "profile": info.profile,
    }


def plan_view(plan: Plan) -> dict[str, Any]:
    """The route a decision followed and its strongest alternative."""
    return {
        "id": plan.id,
        "planner": plan.planner,
        "waypoints": [[_r(w.x), _r(w.y), w.landmark] for w in plan.waypoints],
        "current": plan.current,
        "length": _r(plan.length),
        "alternative": plan.alternative,
        "alternative_waypoints": [
            [_r(w.x), _r(w.y), w.landmark] for w in plan.alternative_waypoints
        ],
        "replanned": plan.replanned,
        "reason": plan.reason,
    }


def model_view(model: ModelView) -> dict[str, Any]:
    """Regions with exits and doors, trails as polylines, conveyor cells, the skeleton."""
    conveyors = []
    for cell, count in model.conveyors.items():
        ix, _, iy = cell.partition(",")
        try:
            conveyors.append([int(ix), int(iy), int(count)])
        except ValueError:
            continue  # a cell name that is no "ix,iy" is drawn nowhere
    return {
        "revision": model.revision,
        "regions": [
            {
                "x": _r(r.x),
                "y": _r(r.y),
                "r": _r(r.r),
                "exits": [[_r(e.x), _r(e.y), e.to] for e in r.exits],
                "doors": [[d.start, d.end, d.strength] for d in r.doors],
            }
            for r in model.regions
        ],
        "trails": [[[_r(m.x), _r(m.y)] for m in trail.markers] for trail in model.trails],
        "conveyor_cell": _r(model.conveyor_cell, 3),
        "conveyors": conveyors,
        "skeleton": [list(pair) for pair in model.skeleton],
    }


def occupancy_view(grid: OccupancyGrid) -> dict[str, Any] | None:
    """The grid with its cells as base64 (one byte each); None if it is inconsistent or too
    large to send."""
    cells = grid.width * grid.height
    if grid.width <= 0 or grid.height <= 0 or cells > MAX_GRID_CELLS or len(grid.cells) != cells:
        return None
    return {
        "revision": grid.revision,
        "origin": [grid.origin_x, grid.origin_y],
        "resolution": grid.resolution,
        "width": grid.width,
        "height": grid.height,
        "cells": base64.b64encode(grid.cells).decode("ascii"),
    }


def action_words(table: ActionSet, ing: dict[str, str], base: dict[str, str]) -> dict[str, Any]:
    """Every action of a table with its kind, magnitude and words, so the page can draw an
    action and name it."""
    out: dict[str, Any] = {}
    for name in table.names:
        kind = name.partition(":")[0]
        out[name] = {
            "kind": kind,
            "magnitude": table.magnitude(name),
            "ing": ing.get(name, name),
            "base": base.get(name, name),
        }
    return out


def people_view(truth: PeopleTruth) -> dict[str, Any]:
    """Everyone on the floor (the simulator's truth: the live view is no decision), each
    [id, x, y, heading, speed, radius] to the centimetre."""
    return {
        "time": _r(truth.time),
        "people": [
            [p.id, _r(p.x), _r(p.y), _r(p.heading, 2), _r(p.speed), _r(p.radius)]
            for p in truth.people
        ],
    }


#: The crowd model's grids bigger than this (cells) are not sent to a page.
MAX_CROWD_CELLS = 250_000


def crowd_view(model: CrowdModel) -> dict[str, Any] | None:
    """The crowd model's layers: density, risk, and per cell the flow's strongest direction
    and its share (0 east, 1 north-east, ...), values to the hundredth; None if too large or
    inconsistent."""
    n = model.width * model.height
    if n <= 0 or n > MAX_CROWD_CELLS or len(model.density) != n:
        return None
    flow: list[list[float]] = []
    if len(model.flow) == n * FLOW_DIRECTIONS:
        for k in range(n):
            row = model.flow[k * FLOW_DIRECTIONS : (k + 1) * FLOW_DIRECTIONS]
            best = max(range(FLOW_DIRECTIONS), key=row.__getitem__)
            if row[best] > 0:
                flow.append([k, best, _r(row[best])])
    return {
        "revision": model.revision,
        "learner": model.learner,
        "origin": [_r(model.origin_x), _r(model.origin_y)],
        "cell": model.cell,
        "width": model.width,
        "height": model.height,
        "density": [_r(v) for v in model.density],
        "risk": [_r(v) for v in model.risk] if len(model.risk) == n else [],
        "flow": flow,
        "observations": model.observations,
    }

"""Learning after a reached target, in the spec's order: trail, conveyors, regions, exits,
doors, skeleton (docs/semaforr.md §5.2). Pure: a model and a task's states in, a new model out."""

from __future__ import annotations

import numpy as np

from common.records import SpatialModel
from services.spatial_model.conveyors import add_trail
from services.spatial_model.doors import learn_doors
from services.spatial_model.exits import Crossings, learn_exits
from services.spatial_model.experience import States
from services.spatial_model.params import LearningParams
from services.spatial_model.regions import learn_regions
from services.spatial_model.skeleton import learn_skeleton
from services.spatial_model.trails import learn_trail


def learn(
    model: SpatialModel,
    traces: list[np.ndarray],
    states: States,
    task: str,
    params: LearningParams,
    crossings: Crossings | None = None,
) -> tuple[SpatialModel, list[np.ndarray]]:
    """The model after task `task` ("run:index") reached its target along `states`, and
    the traces so far (`crossings`: the exits' crossings remembered from the last time)."""
    trail = learn_trail(states, params.trail_sense_limit, params.trail_sense_beams)
    trails = [*model.trails, trail]
    conveyors = add_trail(model.conveyors, trail, params.conveyor_cell)
    regions = learn_regions(model.regions, states)
    traces = [*traces, states.positions.copy()]
    marker_traces = [np.array([(m.x, m.y) for m in t.markers]).reshape(-1, 2) for t in trails]
    learn_exits(regions, traces + marker_traces, params.exit_merge_distance, crossings)
    learn_doors(regions, params.door_a, params.door_b)
    return (
        SpatialModel(
            revision=model.revision + 1,
            regions=regions,
            trails=trails,
            conveyor_cell=params.conveyor_cell,
            conveyors=conveyors,
            skeleton=learn_skeleton(regions),
            learned=[*model.learned, task],
            run=model.run,
            laser=states.laser,
            dead_end_spread=params.dead_end_spread,
        ),
        traces,
    )

"""The learner's state between targets: the model, every task's trace, the states of the
task under way. Pure; the service shell and in-process runs both drive it."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from common.records import DecisionRecord, SpatialModel, TaskEvent
from services.spatial_model.exits import Crossings
from services.spatial_model.learner import learn
from services.spatial_model.params import LearningParams, load_params
from services.spatial_model.queries import ModelIndex
from services.spatial_model.recorder import TaskRecorder

log = logging.getLogger("whynav.spatial_model")


@dataclass
class ModelKeeper:
    params: LearningParams = field(default_factory=load_params)
    model: SpatialModel = field(default_factory=SpatialModel)
    traces: list[np.ndarray] = field(default_factory=list)
    recorder: TaskRecorder = field(default_factory=TaskRecorder)
    #: Relearning the exits after each target asks mostly the crossings it asked before.
    crossings: Crossings = field(default_factory=Crossings, repr=False)
    _index: ModelIndex | None = field(default=None, repr=False)

    def observe_record(self, record: DecisionRecord) -> None:
        self.recorder.add(record)

    def observe_event(self, event: TaskEvent) -> bool:
        """Learn when a target is reached; True if the model changed."""
        if event.kind not in ("reached", "abandoned"):
            return False
        key = f"{event.run}:{event.task}"
        if key in self.model.learned:
            self.recorder.finish(event)
            return False  # already learned (a replayed event)
        states = self.recorder.finish(event)
        if states is None or len(states) == 0:
            return False
        self.model, self.traces = learn(
            self.model, self.traces, states, key, self.params, self.crossings
        )
        self._index = None
        log.info(
            "learned from target %d: revision %d, %d regions, %d trails",
            event.task + 1,
            self.model.revision,
            len(self.model.regions),
            len(self.model.trails),
        )
        return True

    @property
    def index(self) -> ModelIndex | None:
        """The model indexed for the Advisors (None before anything was learned)."""
        if self.model.revision == 0:
            return None
        if self._index is None or self._index.revision != self.model.revision:
            self._index = ModelIndex(self.model)
        return self._index

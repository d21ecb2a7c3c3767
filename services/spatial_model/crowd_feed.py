"""The learner service's crowd model: learned from the decision log's records, in decision
order, as the controller learned its own (services/spatial_model/crowd.py, CrowdKeeper): the
people each decision perceived, with its pose and scan. Records may be kept out of order (a
gap is filled after newer records arrived), so they wait, bounded, until their turn.
Thread-safe: the learner's worker adds, query threads read."""

from __future__ import annotations

import logging
import pickle
import threading
from pathlib import Path

import msgspec
import numpy as np

from common.files import write_atomically
from common.people import CrowdModel
from common.records import DecisionRecord, Pose
from services.spatial_model.crowd import CrowdKeeper

log = logging.getLogger("whynav.spatial_model")
#: Records held for their turn at most; past it the oldest gap is given up on (skipped).
PENDING_KEPT = 5_000
CROWD_FILE = "crowd_model.msgpack"
#: The learner's own state (its counts and change detectors), so that a restarted service
#: carries on as the controller does; written and read only by this service, in its folder.
LEARNER_FILE = "crowd_learner.pickle"


class CrowdFeed:
    def __init__(self, learner: str = "cusum", seed: int = 0) -> None:
        self.keeper = CrowdKeeper(learner, seed)
        self.changed = threading.Condition()
        self._run: str | None = None
        #: The next decision id to learn from (None: from the first one kept).
        self._next: int | None = None
        self._pending: dict[int, DecisionRecord] = {}
        self.skipped = 0

    @property
    def model(self) -> CrowdModel | None:
        with self.changed:
            return self.keeper.model if self.keeper.model is not None else None

    @property
    def revision(self) -> int:
        model = self.keeper.model
        return model.revision if model is not None else 0

    def add(self, record: DecisionRecord) -> bool:
        """Keep a record of the log; learn from it and from those it lets through in order.
        Whether the model changed."""
        with self.changed:
            if record.run != self._run:
                self._run, self._next = record.run, None
                self._pending.clear()
            if self._next is not None and record.decision < self._next:
                return False  # learned already (a record settled again by the log)
            self._pending[record.decision] = record
            if self._next is None:
                self._next = record.decision
            before = self.revision
            self._drain()
            if len(self._pending) > PENDING_KEPT:
                first = min(self._pending)
                self.skipped += first - self._next
                log.warning(
                    "crowd model: decisions %d to %d never came; learning on without them",
                    self._next,
                    first - 1,
                )
                self._next = first
                self._drain()
            changed = self.revision != before
            if changed:
                self.changed.notify_all()
            return changed

    def _drain(self) -> None:
        assert self._next is not None
        while self._next in self._pending:
            self._learn(self._pending.pop(self._next))
            self._next += 1

    def _learn(self, record: DecisionRecord) -> None:
        if record.people is None or record.pose is None or not record.scan:
            return
        if record.laser is None:
            return
        x, y, theta = record.pose
        ranges = np.asarray(record.scan, dtype=np.float64)
        self.keeper.observe(record.people, Pose(x, y, theta), ranges, record.laser)

    # ----------------------------------------------------------------- the run folder

    def save(self, folder: str | Path) -> bool:
        """Write the model (and the learner's state) to the folder; False: nothing learned."""
        with self.changed:
            model = self.keeper.model
            if model is None:
                return False
            folder = Path(folder)
            state = pickle.dumps((self.keeper, self._run, self._next), protocol=5)
            write_atomically(folder / LEARNER_FILE, state)
            write_atomically(folder / CROWD_FILE, msgspec.msgpack.encode(model))  # commits
            return True

    @classmethod
    def load(cls, folder: str | Path, learner: str = "cusum", seed: int = 0) -> CrowdFeed:
        """The feed as it was saved in the folder, or a new one."""
        feed = cls(learner, seed)
        path = Path(folder) / LEARNER_FILE
        if path.is_file() and (Path(folder) / CROWD_FILE).is_file():
            keeper, run, ident = pickle.loads(path.read_bytes())  # our own file
            if isinstance(keeper, CrowdKeeper) and keeper.learner_name == learner:
                feed.keeper, feed._run, feed._next = keeper, run, ident
        return feed


def load_crowd_model(folder: str | Path) -> CrowdModel | None:
    """The crowd model saved in a learner's folder, or None."""
    path = Path(folder) / CROWD_FILE
    if not path.is_file():
        return None
    return msgspec.msgpack.decode(path.read_bytes(), type=CrowdModel)

"""What the learner keeps of the run it follows (a `common.log_follow.Ledger`): the decision
states of the targets under way, each id's fingerprint beside it, until the target's end is
learned; ids up to the last target learned are done and never fetched again."""

from __future__ import annotations

import threading
from collections.abc import Callable

import msgspec

from common.log_follow import fingerprint
from common.records import DecisionRecord, TaskEvent
from services.spatial_model.recorder import STATES_KEPT, TASKS_KEPT, TaskRecorder

#: Fingerprints kept at most (the ids of the targets under way).
DIGESTS_KEPT = STATES_KEPT * TASKS_KEPT

_encoder = msgspec.msgpack.Encoder()


class StateLedger:
    """The recorder of the states of the targets under way, kept through the log follower;
    thread-safe."""

    def __init__(
        self, recorder: TaskRecorder, kept: Callable[[DecisionRecord], object] | None = None
    ) -> None:
        """`kept`: also told of every record kept (the crowd model learns from them)."""
        self.recorder = recorder
        self._kept = kept
        self._run: str | None = None
        self._latest = 0
        #: Decisions up to this id belong to targets whose end has been learned.
        self._done = 0
        self._digests: dict[int, int] = {}
        self._doubted: set[int] = set()
        self.lock = threading.RLock()

    @property
    def run(self) -> str | None:
        return self._run

    def begin(self, run: str) -> None:
        with self.lock:
            if run == self._run:
                return
            self._run, self._latest, self._done = run, 0, 0
            self._digests.clear()
            self._doubted.clear()
            self.recorder.forget_runs_but(run)

    def latest(self) -> int:
        return self._latest

    def digest(self, record: DecisionRecord) -> int:
        return fingerprint(_encoder.encode(record))

    def held(self, ident: int) -> int | None:
        with self.lock:
            return self._digests.get(ident)

    def keep(self, record: DecisionRecord, replace: bool) -> bool:
        with self.lock:
            ident = record.decision
            if record.run != self._run or ident <= self._done:
                return False
            digest = self.digest(record)
            known = self._digests.get(ident)
            if known == digest and replace:
                self._doubted.discard(ident)  # the log's copy is the one kept
            if known == digest or (known is not None and not replace):
                return False
            self._digests[ident] = digest
            self._doubted.discard(ident)
            self.recorder.add(record)
            if self._kept is not None:
                self._kept(record)
            self._latest = max(self._latest, ident)
            while len(self._digests) > DIGESTS_KEPT:
                del self._digests[next(iter(self._digests))]
            return True

    def doubt(self, ident: int) -> None:
        with self.lock:
            self._doubted.add(ident)

    def missing(self, first: int, last: int) -> list[int]:
        with self.lock:
            return [
                i
                for i in range(max(first, self._done + 1), last + 1)
                if i not in self._digests or i in self._doubted
            ]

    def done(self, event: TaskEvent) -> None:
        """A target of the run ended (learned, or found learned already): its ids are done."""
        with self.lock:
            if event.run != self._run or event.decision <= self._done:
                return
            self._done = event.decision
            self._latest = max(self._latest, event.decision)
            for ident in [i for i in self._digests if i <= self._done]:
                del self._digests[ident]
            self._doubted = {i for i in self._doubted if i > self._done}

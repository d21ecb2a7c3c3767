"""The decisions the Why service holds: every decision of the current run is explained once on
arrival (all questions, the service's profile) and kept as the bytes it sends, in memory for
a bounded window of the newest and in the service's own store on disk for all of them; the
records of older ones are asked of the controller's log when a question needs them. Memory
stays flat however long the robot travels."""

from __future__ import annotations

import heapq
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import msgspec

from common.records import Answers, DecisionRecord, Explanation
from common.validation import RecordError
from services.why.answers import Explained, explain
from services.why.explainer import explanation_of
from services.why.profile import DEFAULT_PROFILE, load_profile
from services.why.store import ExplanationStore

#: Decisions held in memory by default (the newest of the current run).
WINDOW = 5_000

_record_encoder = msgspec.msgpack.Encoder()
_record_decoder = msgspec.msgpack.Decoder(DecisionRecord)
_json = msgspec.json.Encoder()
_explanation = msgspec.json.Decoder(Explanation)


def full_explanation(
    record: DecisionRecord, explained: Explained, elapsed_ms: float
) -> Explanation:
    answers = Answers(why=explained.why, confidence=explained.confidence,
                      why_not=list(explained.why_not))  # fmt: skip
    return explanation_of(record, "all", explained.profile, explained.tier, answers,
                          explained.stats, elapsed_ms=elapsed_ms)  # fmt: skip


@dataclass(frozen=True)
class Held:
    """One decision as the index keeps it: the record (scan left out; None when only the store
    still has the decision) and its explanation, both encoded, the explanation as the JSON
    reply to `question=all`."""

    record: bytes | None
    explanation: bytes | None
    run: str = ""
    ident: int = 0

    @property
    def decision(self) -> DecisionRecord:
        assert self.record is not None, "only the explanation is held"
        return _record_decoder.decode(self.record)

    @property
    def explained(self) -> Explanation | None:
        return None if self.explanation is None else _explanation.decode(self.explanation)


class NotHeld(Exception):
    """A decision of the current run that is no longer (or not yet) in the window: ask the
    controller's log for it."""

    def __init__(self, run: str, decision: int) -> None:
        super().__init__(f"decision {decision} of run {run}")
        self.run = run
        self.decision = decision


@dataclass
class DecisionIndex:
    """The current run's newest decisions and their explanations; thread-safe."""

    #: The profile every arriving decision is explained with.
    profile: str = DEFAULT_PROFILE
    #: How many decisions are held at most.
    capacity: int = WINDOW
    run: str | None = None
    #: decision id -> what is held
    held: dict[int, Held] = field(default_factory=dict)
    #: The held ids as a heap, to let the oldest go first.
    _ids: list[int] = field(default_factory=list)
    #: The highest id of the run heard of (the run's decisions are 1..latest).
    latest: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock)
    #: Where each run's explanations are stored (None: in memory only, the window).
    folder: Path | None = None
    store: ExplanationStore | None = None

    def explain(self, record: DecisionRecord) -> tuple[Held, Explanation | None]:
        """Explain a record (without its scan) the way the index keeps it."""
        slim = msgspec.structs.replace(record, scan=None)
        began = time.perf_counter()
        try:
            explained = explain(slim, load_profile(self.profile))
            result: Explanation | None = full_explanation(
                slim, explained, (time.perf_counter() - began) * 1e3
            )
        except RecordError:
            result = None  # an unexplainable record is still kept; asking names the field
        body = None if result is None else _json.encode(result)
        return Held(_record_encoder.encode(slim), body, record.run, record.decision), result

    def add(self, record: DecisionRecord, live: bool = True) -> Explanation | None:
        """Keep and explain a record; None if it was held already (or is of another run than
        the current one and not live). A live record of a new run begins that run."""
        with self.lock:
            if record.run != self.run:
                if not live and self.run is not None:
                    return None
                self.run, self.latest = record.run, 0
                self.held.clear()
                self._ids.clear()
                self._open_store(record.run)
            if record.decision in self.held or (self.store and record.decision in self.store):
                return None
        held, result = self.explain(record)
        with self.lock:
            if record.run != self.run or record.decision in self.held:
                return None  # the run changed meanwhile, or the other worker got there first
            self.held[record.decision] = held
            if self.store is not None and held.explanation is not None:
                self.store.add(record.decision, held.explanation)
            heapq.heappush(self._ids, record.decision)
            self.latest = max(self.latest, record.decision)
            while len(self.held) > self.capacity:
                del self.held[heapq.heappop(self._ids)]
        return result

    def adopt(self, run: str) -> None:
        """The controller says `run` is its current one: make it the index's run."""
        with self.lock:
            if run != self.run:
                self.run, self.latest = run, 0
                self.held.clear()
                self._ids.clear()
                self._open_store(run)

    def _open_store(self, run: str) -> None:
        if self.store is not None:
            self.store.close()
            self.store = None
        if self.folder is not None:
            self.store = ExplanationStore(self.folder, run)
            self.latest = max(self.store.held(), default=0)

    def find(self, decision: int | str | None) -> Held:
        """A decision of the current run by id, or `latest`; NotHeld when it is older than the
        window (ask the controller's log), RecordError for an id the run never had."""
        with self.lock:
            if self.run is None or not self.held:
                raise RecordError("no_decisions", "decision: no decision has been made yet",
                                  "decision")  # fmt: skip
            if decision is None or decision == "latest":
                return self.held.get(self.latest) or self.held[max(self.held)]
            if isinstance(decision, str) and not decision.isdigit():
                raise RecordError("bad_decision", f"decision: {decision[:40]!r} is not an id or "
                                  "'latest'", "decision")  # fmt: skip
            ident = int(decision)
            found = self.held.get(ident)
            run, latest, store = self.run, self.latest, self.store
        if found is not None:
            return found
        stored = store.get(ident) if store is not None else None
        if stored is not None:
            return Held(None, stored, run or "", ident)
        if 1 <= ident <= latest:
            raise NotHeld(run, ident)
        raise RecordError(
            "unknown_decision",
            f"decision: there is no decision {ident}; run {run} has decisions 1 to {latest}",
            "decision",
        )

    def missing(self, run: str, first: int, last: int) -> list[int]:
        """Ids first..last of `run` not explained yet (with a store: all of them; without,
        only those the window can still take)."""
        with self.lock:
            if run != self.run:
                return []
            store = self.store
            lowest = max(first, 1) if store is not None else max(first, last - self.capacity + 1, 1)
            return [i for i in range(lowest, last + 1)
                    if i not in self.held and (store is None or i not in store)]  # fmt: skip

    def close(self) -> None:
        with self.lock:
            if self.store is not None:
                self.store.close()
                self.store = None

    def __len__(self) -> int:
        return len(self.held)

"""The decisions the Why service can explain: every record it has heard or fetched, by run
and id, each explained once on arrival (all questions, default profile) with the time it took."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import msgspec

from common.records import Answers, DecisionRecord, Explanation
from common.validation import RecordError
from services.why.answers import Explained, explain
from services.why.explainer import explanation_of
from services.why.profile import DEFAULT_PROFILE, load_profile


def full_explanation(
    record: DecisionRecord, explained: Explained, elapsed_ms: float
) -> Explanation:
    answers = Answers(why=explained.why, confidence=explained.confidence,
                      why_not=list(explained.why_not))  # fmt: skip
    return explanation_of(record, "all", explained.profile, explained.tier, answers,
                          explained.stats, elapsed_ms=elapsed_ms)  # fmt: skip


@dataclass
class DecisionIndex:
    """Records (without their scans) and their explanations; thread-safe."""

    records: dict[tuple[str, int], DecisionRecord] = field(default_factory=dict)
    explained: dict[tuple[str, int], Explanation] = field(default_factory=dict)
    latest: tuple[str, int] | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)
    #: The profile every arriving decision is explained with.
    profile: str = DEFAULT_PROFILE

    def add(self, record: DecisionRecord, live: bool = True) -> Explanation | None:
        """Store and explain a record; None if it was already there. A live record of a
        new run makes that run the newest; fetched ones only fill in."""
        key = (record.run, record.decision)
        with self.lock:
            if key in self.records:
                return None
        slim = msgspec.structs.replace(record, scan=None)
        began = time.perf_counter()
        try:
            explained = explain(slim, load_profile(self.profile))
            result: Explanation | None = full_explanation(
                slim, explained, (time.perf_counter() - began) * 1e3
            )
        except RecordError:
            result = None  # an unexplainable record is still stored; asking names the field
        with self.lock:
            if key in self.records:  # the other worker got there first
                return None
            self.records[key] = slim
            if result is not None:
                self.explained[key] = result
            newer_run = live and self.latest is not None and key[0] != self.latest[0]
            if (
                self.latest is None
                or newer_run
                or (key[0] == self.latest[0] and key[1] > self.latest[1])
            ):
                self.latest = key
        return result

    def find(self, decision: int | str | None) -> DecisionRecord:
        """A decision of the newest run by id, or `latest`."""
        with self.lock:
            if self.latest is None:
                raise RecordError("no_decisions", "decision: no decision has been made yet",
                                  "decision")  # fmt: skip
            if decision is None or decision == "latest":
                return self.records[self.latest]
            try:
                ident = int(decision)
            except (TypeError, ValueError):
                raise RecordError("bad_decision", f"decision: {decision!r} is not an id or "
                                  "'latest'", "decision") from None  # fmt: skip
            run = self.latest[0]
            record = self.records.get((run, ident))
            held = [i for r, i in self.records if r == run] if record is None else []
        if record is None:
            span = f"decisions {min(held)} to {max(held)}" if held else "no decisions"
            raise RecordError(
                "unknown_decision",
                f"decision: there is no decision {ident}; I hold {span} of run {run}",
                "decision",
            )
        return record

    def explanation(self, record: DecisionRecord) -> Explanation | None:
        with self.lock:
            return self.explained.get((record.run, record.decision))

    def missing(self, run: str, upto: int) -> list[int]:
        """Ids 1..upto of `run` never seen."""
        with self.lock:
            return [i for i in range(1, upto + 1) if (run, i) not in self.records]

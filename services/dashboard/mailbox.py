"""The hand-over from Zenoh's callback threads to the web side's event loop, which never
blocks a callback: a callback only stores the sample's bytes and, if no wake-up is pending
yet, schedules one (`loop.call_soon_threadsafe`, a write to the loop's self-pipe).

Two kinds of slot: a *latest* slot per kind keeps only the newest sample (the robot's pose
and scan, the learned model: only the newest matters), and one bounded *queue* keeps the
samples whose every one counts (decisions, explanations, task events) up to its capacity,
dropping the oldest and counting them when the loop falls that far behind."""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from contextlib import suppress


class Mailbox:
    def __init__(self, capacity: int = 5_000) -> None:
        self._lock = threading.Lock()
        self._latest: dict[str, bytes] = {}
        self._queue: deque[tuple[str, bytes]] = deque(maxlen=capacity)
        self._wake: Callable[[], None] | None = None
        self._pending = False
        #: Queued samples dropped because the loop fell behind by more than the capacity.
        self.dropped = 0

    def bind(self, wake: Callable[[], None]) -> None:
        """`wake()` is called (from a callback thread) when samples wait and none was
        signalled yet; it must not block (loop.call_soon_threadsafe)."""
        with self._lock:
            self._wake = wake
            waiting = bool(self._latest or self._queue)
            self._pending = waiting
        if waiting:
            wake()

    def put_latest(self, kind: str, payload: bytes) -> None:
        with self._lock:
            self._latest[kind] = payload
            wake = self._signal()
        if wake is not None:
            with suppress(RuntimeError):  # the loop is closing
                wake()

    def put(self, kind: str, payload: bytes) -> None:
        with self._lock:
            if len(self._queue) == self._queue.maxlen:
                self.dropped += 1
            self._queue.append((kind, payload))
            wake = self._signal()
        if wake is not None:
            with suppress(RuntimeError):
                wake()

    def _signal(self) -> Callable[[], None] | None:
        if self._pending or self._wake is None:
            return None
        self._pending = True
        return self._wake

    def take(self) -> tuple[dict[str, bytes], list[tuple[str, bytes]]]:
        """Everything waiting: the latest samples by kind and the queued ones in order."""
        with self._lock:
            latest, self._latest = self._latest, {}
            queued = list(self._queue)
            self._queue.clear()
            self._pending = False
        return latest, queued

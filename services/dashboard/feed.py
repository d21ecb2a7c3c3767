"""The recent decisions, kept in the order of their ids and not of their arrival.

Explanations do not always arrive in order: the Why service publishes what it explains while
catching up on decisions made before it started beside what it explains live, and a page
opened meanwhile hears both. Each line therefore goes where its id says, a line heard twice
is kept once, and when the feed is full its oldest decision is the one that goes."""

from __future__ import annotations

import bisect
from collections.abc import Iterator
from typing import Any


class Feed:
    """At most `limit` feed lines (dicts with an int `n`), ascending by `n`."""

    def __init__(self, limit: int) -> None:
        if limit < 1:
            raise ValueError(f"a feed holds at least one line, not {limit}")
        self.limit = limit
        self._lines: list[dict[str, Any]] = []
        self._ids: list[int] = []

    def add(self, line: dict[str, Any]) -> int:
        """Put `line` in its place (a line of the same id is replaced); how many lines the
        feed lost to make room: 1 when it was full (its oldest, or `line` itself if older
        still), else 0."""
        n = int(line["n"])
        at = bisect.bisect_left(self._ids, n)
        if at < len(self._ids) and self._ids[at] == n:
            self._lines[at] = line
            return 0
        if len(self._ids) < self.limit:
            self._ids.insert(at, n)
            self._lines.insert(at, line)
            return 0
        if at > 0:
            del self._ids[0], self._lines[0]
            self._ids.insert(at - 1, n)
            self._lines.insert(at - 1, line)
        return 1

    def clear(self) -> None:
        self._lines.clear()
        self._ids.clear()

    def __len__(self) -> int:
        return len(self._ids)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self._lines)

    def __reversed__(self) -> Iterator[dict[str, Any]]:
        return reversed(self._lines)

"""The feed keeps decisions in id order whatever order they arrive in, each once, and when
full lets the oldest go."""

from __future__ import annotations

import random

import pytest

from services.dashboard.feed import Feed


def line(n: int, why: str = "") -> dict[str, object]:
    return {"n": n, "why": why or f"why {n}"}


def ids(feed: Feed) -> list[int]:
    return [int(item["n"]) for item in feed]


def test_lines_arriving_out_of_order_are_kept_in_id_order() -> None:
    feed = Feed(10)
    for n in (7, 8, 1, 9, 2, 3):
        assert feed.add(line(n)) == 0
    assert ids(feed) == [1, 2, 3, 7, 8, 9]
    assert [item["n"] for item in reversed(feed)] == [9, 8, 7, 3, 2, 1]


def test_a_line_heard_twice_is_kept_once_and_the_later_copy_wins() -> None:
    feed = Feed(3)
    feed.add(line(1))
    feed.add(line(2))
    assert feed.add(line(1, "again")) == 0
    assert ids(feed) == [1, 2] and next(iter(feed))["why"] == "again"


def test_a_full_feed_lets_its_oldest_go_or_refuses_an_older_one() -> None:
    feed = Feed(3)
    for n in (4, 5, 6):
        feed.add(line(n))
    assert feed.add(line(2)) == 1 and ids(feed) == [4, 5, 6]
    assert feed.add(line(5, "again")) == 0 and ids(feed) == [4, 5, 6]
    assert feed.add(line(7)) == 1 and ids(feed) == [5, 6, 7]
    assert feed.add(line(5)) == 0
    assert feed.add(line(6)) == 0
    assert feed.add(line(3)) == 1 and ids(feed) == [5, 6, 7]


def test_any_arrival_order_keeps_the_newest_limit_ids() -> None:
    rng = random.Random(3)
    for _ in range(200):
        limit = rng.randint(1, 12)
        arrivals = [rng.randint(1, 40) for _ in range(rng.randint(0, 60))]
        feed = Feed(limit)
        for n in arrivals:
            feed.add(line(n))
        assert ids(feed) == sorted(set(arrivals))[-limit:]


def test_a_feed_holds_at_least_one_line() -> None:
    with pytest.raises(ValueError, match="at least one"):
        Feed(0)

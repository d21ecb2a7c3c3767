"""DecisionIndex: decisions by run and id, each explained once, the newest run first."""

from __future__ import annotations

import msgspec
import pytest

from common.records import DecisionRecord
from common.validation import RecordError
from services.why.index import DecisionIndex


def record(n: int, run: str = "r") -> DecisionRecord:
    return DecisionRecord(decision=n, tier="tier3", chosen="forward:1",
                          candidates=["pause", "forward:1"],
                          comments={"Greedy": {"pause": 0.0, "forward:1": 10.0}}, run=run,
                          scan=[1.0] * 10, task=0)  # fmt: skip


def test_a_decision_is_explained_once_and_kept_without_its_scan() -> None:
    index = DecisionIndex()
    explanation = index.add(record(1))
    assert explanation is not None and explanation.answers.why and explanation.task == 0
    assert explanation.action == "forward:1" and explanation.run == "r"
    assert index.add(record(1)) is None  # already there
    assert index.find(1).scan is None
    assert index.explanation(record(1)) == explanation


def test_latest_follows_the_newest_live_run_and_fetched_ones_only_fill_in() -> None:
    index = DecisionIndex()
    index.add(record(1, "old"))
    index.add(record(2, "old"))
    index.add(record(1, "new"))
    assert index.find("latest").run == "new"
    index.add(record(7, "old"), live=False)  # history fetched later does not take over
    assert index.find("latest").run == "new"
    index.add(record(2, "new"))
    assert index.find(None).decision == 2


def test_unknown_ids_name_the_range_held() -> None:
    index = DecisionIndex()
    with pytest.raises(RecordError) as caught:
        index.find("latest")
    assert caught.value.code == "no_decisions"
    for n in (3, 4, 5):
        index.add(record(n))
    with pytest.raises(RecordError) as caught:
        index.find(99)
    assert caught.value.code == "unknown_decision"
    assert "I hold decisions 3 to 5 of run r" in caught.value.message
    with pytest.raises(RecordError) as caught:
        index.find("soon")
    assert caught.value.code == "bad_decision"


def test_missing_ids_are_listed_for_the_catch_up() -> None:
    index = DecisionIndex()
    for n in (1, 2, 5):
        index.add(record(n))
    assert index.missing("r", 6) == [3, 4, 6]


def test_an_unexplainable_record_is_kept_and_explains_nothing() -> None:
    index = DecisionIndex()
    bad = msgspec.structs.replace(record(1), chosen="left:1")  # not a candidate
    assert index.add(bad) is None
    assert index.find(1).chosen == "left:1"

"""The experiment's aggregate of explanations: grades per sentence, remembered within bounds."""

from __future__ import annotations

import pytest

from common.records import Answers, Explanation
from services.experiment import aggregate
from services.experiment.aggregate import Aggregate
from services.experiment.readability import coleman_liau


def said(why: str) -> Explanation:
    return Explanation(
        decision=1,
        question="all",
        profile="paper",
        tier="victory",
        text=why,
        answers=Answers(why=why),
    )


def test_every_sentence_is_graded_and_the_grades_remembered_stay_bounded(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(aggregate, "GRADES_KEPT", 3)
    sentences = [f"I turned {n} times because the corridor bends to the left." for n in range(7)]
    totals = Aggregate()
    for text in [*sentences, *sentences]:
        totals.add(said(text))
        assert len(totals._grade_cache) <= 3
    assert totals.grades[("why", "tier1")] == [coleman_liau(t) for t in [*sentences, *sentences]]
    assert len(totals.phrasings[("why", "tier1")]) == 7

"""Explanations that mention people, word for word: giving way (one person, several), keeping
right, AvoidPeople's vetoes, waiting with people too close, and the crowd Advisors in a vote.
What Why says of people is what the record holds: whom a rule yielded to must be among the
people it perceived."""

from __future__ import annotations

import msgspec
import pytest

from common.people import PeopleSeen, PersonSeen
from common.records import DecisionRecord
from common.validation import RecordError
from services.why.answers import explain
from services.why.profile import load_profile

PAPER = load_profile("paper")
FORWARDS = [f"forward:{k}" for k in range(1, 6)]
EVERY = [*FORWARDS, *(f"right:{k}" for k in range(1, 5)), *(f"left:{k}" for k in range(1, 5))]


def people(*ids: int) -> PeopleSeen:
    return PeopleSeen(time=3.0, people=[PersonSeen(i, 2.0 + i, 1.0, 1.57, 1.1) for i in ids])


def test_waiting_for_someone_crossing() -> None:
    record = DecisionRecord(
        decision=7,
        tier="give_way",
        chosen="pause",
        candidates=["pause", *EVERY],
        people=people(4),
        yielded_to=[4],
    )
    e = explain(record, PAPER)
    assert e.why == "I waited because someone was crossing in front of me."
    assert (
        e.confidence == "Highly confident, since I let people cross in front of me before I go on."
    )
    assert e.why_not_text("forward:3") == (
        "I decided not to move forward because someone was crossing in front of me and I let "
        "them pass first."
    )
    assert e.decided_by == "tier 1: I gave way"


def test_waiting_for_several_says_how_many() -> None:
    record = DecisionRecord(
        decision=8,
        tier="give_way",
        chosen="pause",
        candidates=["pause", *EVERY],
        vetoes={"forward:5": "AvoidPeople"},
        people=people(1, 2, 3),
        yielded_to=[1, 3],
    )
    e = explain(record, PAPER)
    assert e.why == "I waited because 2 people were crossing in front of me."
    assert e.why_not_text("forward:5") == (
        "I decided not to move far forward because it would bring me too close to someone."
    )
    assert e.why_not_text("left:1") == (
        "I decided not to shift left a bit because 2 people were crossing in front of me and I "
        "let them pass first."
    )


def test_keeping_right_for_someone_head_on() -> None:
    record = DecisionRecord(
        decision=9,
        tier="keep_right",
        chosen="right:1",
        candidates=["pause", *EVERY],
        people=people(0),
        yielded_to=[0],
    )
    e = explain(record, PAPER)
    assert e.why == "I moved a bit to the right to make way for someone coming towards me."
    assert e.decided_by == "tier 1: I kept to the right"
    assert e.why_not_text("forward:1") == (
        "I decided not to inch forward because someone was coming towards me and I kept to the "
        "right to let them pass."
    )


def test_waiting_with_people_too_close_to_move() -> None:
    record = DecisionRecord(
        decision=10,
        tier="tier3",
        chosen="pause",
        candidates=["pause"],
        vetoes={
            **dict.fromkeys(FORWARDS[:3], "AvoidPeople"),
            **dict.fromkeys(FORWARDS[3:], "AvoidWalls"),
        },
        people=people(0),
    )
    e = explain(record, PAPER)
    assert e.why == "I decided to wait because moving would bring me too close to someone."
    assert e.confidence == (
        "Highly confident, since I must keep my distance from the people around me."
    )
    assert e.why_not_text("forward:2") == (
        "I decided not to move forward a bit because it would bring me too close to someone."
    )
    assert e.why_not_text("forward:5") == (
        "I decided not to move far forward because the wall was in the way."
    )


def test_the_walls_alone_still_say_what_the_paper_says() -> None:
    record = DecisionRecord(
        decision=11,
        tier="tier3",
        chosen="pause",
        candidates=["pause"],
        vetoes=dict.fromkeys(FORWARDS, "AvoidWalls"),
    )
    assert explain(record, PAPER).why == (
        "I decided to wait because there's not enough room to move forward."
    )


def test_a_vote_the_crowd_advisors_shaped() -> None:
    record = DecisionRecord(
        decision=12,
        tier="tier3",
        chosen="right:2",
        candidates=["right:2", "left:2", "pause"],
        comments={
            "Front": {"right:2": 10.0, "left:2": 0.0, "pause": 5.0},
            "Greedy": {"right:2": 4.0, "left:2": 6.0, "pause": 5.0},
        },
        people=people(0),
    )
    e = explain(record, PAPER)
    assert e.why == (
        "Although I don't want to get farther from our target, I decided to bear right because "
        "I want to stay back from someone coming towards me."
    )
    assert e.why_not_text("left:2") == (
        "I thought about bearing left because it would let us get closer to our target, but I "
        "felt much more strongly about bearing right since it lets us stay back from someone "
        "coming towards me."
    )


def test_whom_a_rule_yielded_to_must_be_someone_it_perceived() -> None:
    base = DecisionRecord(
        decision=13,
        tier="give_way",
        chosen="pause",
        candidates=["pause", *FORWARDS],
        people=people(0),
        yielded_to=[5],
    )
    with pytest.raises(RecordError) as e:
        explain(base, PAPER)
    assert e.value.code == "unknown_person" and e.value.field == "yielded_to"
    with pytest.raises(RecordError) as e:
        explain(msgspec.structs.replace(base, yielded_to=[]), PAPER)
    assert e.value.code == "no_one_yielded_to"

"""The semaforr-2021 profile against the original node's published output."""

from __future__ import annotations

from typing import Any

import pytest

from services.why.answers import explain, why_not_one
from services.why.profile import load_profile, with_switches
from services.why.published import published_text
from tests.why.vectors import action_name, skipped_fields, to_record, vectors

ALL_DEFECTS = {
    "mild_opposition_join_defect": True,
    "list_phrase_key_00": True,
    "tier_1_8_typo": True,
    "empty_rationale_for_unknown": True,
}


def _produced(vector: dict[str, Any], defects: bool) -> dict[str, Any]:
    profile = load_profile("semaforr-2021")
    if defects:
        profile = with_switches(profile, **ALL_DEFECTS)
    record = to_record(vector)
    explained = explain(record, profile)
    asked = vector["input"]["ask_why_not"]
    return {
        "why": explained.why,
        "how_sure": explained.confidence,
        "why_not": why_not_one(record, explained, profile, action_name(asked)).text
        if asked
        else "",
        "why_not_all": [
            {"action": "00" if x.action == "forward:0" else x.action, "text": x.text}
            for x in explained.why_not
        ],
        "full_text": published_text(explained, record.vetoes),
    }


def _expected(vector: dict[str, Any]) -> dict[str, Any]:
    expected = dict(vector["expected"])
    expected["why_not_all"] = [
        {
            "action": x["action"] if x["action"] == "00" else action_name(x["action"]),
            "text": x["text"],
        }
        for x in expected["why_not_all"]
    ]
    return expected


def _ids() -> list[str]:
    return [v["id"] for v in vectors()]


@pytest.mark.parametrize("index", range(len(vectors())), ids=_ids())
def test_semaforr_2021_reproduces_every_field_no_defect_affects(index: int) -> None:
    vector = vectors()[index]
    produced, expected = _produced(vector, defects=False), _expected(vector)
    for name in expected.keys() - skipped_fields(vector):
        assert produced[name] == expected[name], name


@pytest.mark.parametrize("index", range(len(vectors())), ids=_ids())
def test_semaforr_2021_with_the_defects_on_reproduces_the_original_byte_for_byte(
    index: int,
) -> None:
    vector = vectors()[index]
    assert _produced(vector, defects=True) == _expected(vector)


def test_the_vectors_cover_every_branch() -> None:
    categories = {v["category"] for v in vectors()}
    assert categories == {"tier3", "tier1", "all_vetoed"}
    eligible = [v for v in vectors() if not skipped_fields(v)]
    assert len(eligible) >= 70


def test_fixed_defects_read_as_intended() -> None:
    """With the defects off, the text is what the original meant to say."""
    profile = load_profile("semaforr-2021")
    for vector in vectors():
        record = to_record(vector)
        explained = explain(record, profile)
        texts = [explained.why, *(x.text for x in explained.why_not)]
        assert all("  " not in t and " ." not in t for t in texts), vector["id"]
        assert all(x.action != "forward:0" for x in explained.why_not)
        if str(record.tier).startswith("1.") and record.chosen != "pause":
            assert any(x.action == "pause" for x in explained.why_not), vector["id"]

"""Records without a plan answer exactly as they did before plan explanations existed."""

from __future__ import annotations

import json
from typing import Any

import msgspec
import pytest

from common.records import DecisionRecord
from services.why.profile import load_profile
from tests.shared_data import DATA
from tests.why.snapshot import answers_of

SNAPSHOT = DATA / "why_no_plan_snapshot.jsonl"


def _entries() -> list[dict[str, Any]]:
    return [json.loads(line) for line in SNAPSHOT.read_text("utf-8").splitlines() if line]


@pytest.mark.parametrize(
    "entry", _entries(), ids=lambda e: f"{e['profile']}-{e['record']['decision']}"
)
def test_every_answer_is_as_it_was(entry: dict[str, Any]) -> None:
    record = msgspec.convert(entry["record"], DecisionRecord)
    assert record.plan is None
    expected = entry["answers"]
    asked = [action for action, _ in expected["asked"]]
    assert answers_of(record, load_profile(entry["profile"]), asked) == expected

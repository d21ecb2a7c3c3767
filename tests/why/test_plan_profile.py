"""The profiles' plan data: checked as they load, and complete where truthfulness needs it."""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from typing import Any

import pytest

from services.why.profile import PROFILES, load_profile, parse_profile


def data(name: str) -> dict[str, Any]:
    text = resources.files("services.why").joinpath(f"profiles/{name}.toml").read_text("utf-8")
    return tomllib.loads(text)


def test_every_paper_rationale_that_speaks_of_the_target_has_a_route_form() -> None:
    for advisor, rationale in load_profile("paper").rationales.items():
        texts = (rationale.support, rationale.opposition, rationale.why_not)
        if any("target" in t for t in texts):
            assert rationale.on_route is not None, advisor
            route = rationale.on_route
            for text in (route.support, route.opposition, route.why_not):
                assert "{waypoint}" in text and "target" not in text, advisor


@pytest.mark.parametrize("name", PROFILES)
def test_both_profiles_word_the_enforcer_with_the_waypoint(name: str) -> None:
    texts = load_profile(name).tier1["enforcer"]
    for text in (texts.why, texts.confidence, texts.why_not_suffix):
        assert "{waypoint}" in text


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["plan"].update(style="poem"), "plan.style"),
        (lambda d: d["plan"]["score_difference"][0].__setitem__(1, "awful"), "score_difference"),
        (lambda d: d["plan"]["score_difference"].pop(), "score_difference"),
        (lambda d: d["route"]["turns"].pop(), "route.turns"),
    ],
)
def test_bad_paper_plan_data_is_refused(change: Any, message: str) -> None:
    broken = copy.deepcopy(data("paper"))
    change(broken)
    with pytest.raises(ValueError, match=message):
        parse_profile(broken)


def test_the_original_needs_a_sentence_for_every_pair_of_degrees() -> None:
    broken = copy.deepcopy(data("semaforr-2021"))
    broken["plan"]["sure"]["really_sure"].pop()
    with pytest.raises(ValueError, match=r"plan.sure: .*\(1, 0\)"):
        parse_profile(broken)

"""Controller profiles are decoded strictly: a typo, a missing key or a wrong type is refused
with the field's dotted name, never silently ignored (the `paper` profile is unchanged)."""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from typing import Any

import pytest

from services.controller.advisors.spatial import Trailer
from services.controller.cycle import DecisionCycle
from services.controller.profile import (
    PROFILES,
    ControllerProfileError,
    load_controller_profile,
    parse_controller_profile,
)


def profile_data(name: str = "paper") -> dict[str, Any]:
    text = resources.files("services.controller").joinpath(f"profiles/{name}.toml")
    return tomllib.loads(text.read_text("utf-8"))


@pytest.mark.parametrize("name", PROFILES)
def test_every_shipped_profile_parses_and_builds_a_cycle(name: str) -> None:
    profile = load_controller_profile(name)
    assert profile.name == name
    cycle = DecisionCycle(profile, seed=0)
    assert [a.name for a in cycle.advisors] == [
        *profile.commonsense,
        *profile.spatial,
        *profile.crowd,
    ]


def changed(path: str, value: Any, name: str = "paper") -> dict[str, Any]:
    data = copy.deepcopy(profile_data(name))
    *tables, key = path.split(".")
    where = data
    for table in tables:
        where = where[table]
    if value is DELETE:
        del where[key]
    else:
        where[key] = value
    return data


DELETE = object()


@pytest.mark.parametrize(
    ("path", "value", "says"),
    [
        (
            "explorer.memory",
            "unqiue",
            "explorer.memory: 'unqiue' is not a choice; one of pose_change, ",
        ),
        ("explorer.mmeory", "unique", "explorer: unknown key 'mmeory'"),
        ("avoid_walls.epsilon", "wide", "avoid_walls.epsilon: Expected `float`, got `str`"),
        ("victory.rule", DELETE, "victory.rule: missing"),
        ("decision_limit", 0, "decision_limit: 0 must be 1 or more"),
        ("target_radius", -1.0, "target_radius: -1.0 must be > 0"),
        ("action_set", "papr", "action_set: no action set 'papr'"),
        (
            "advisors.spatial",
            ["Access", "Trialer"],
            "advisors.spatial.1: 'Trialer' is not a choice; one of Acc",
        ),
        (
            "advisors.commonsense",
            ["Greed"],
            "commonsense.0: 'Greed' is not a choice; one of Big",
        ),
        ("trailer.visible_epsilon", "0.05", "trailer.visible_epsilon: Expected `float`"),
        ("tier_2", {}, "unknown key 'tier_2'"),
    ],
)
def test_a_bad_profile_is_refused_naming_the_field(path: str, value: Any, says: str) -> None:
    with pytest.raises(ControllerProfileError) as caught:
        parse_controller_profile(changed(path, value))
    assert says in str(caught.value), str(caught.value)


def test_a_bad_tier2_value_is_refused_through_the_profile() -> None:
    data = changed("tier2.grid.cell", 5.0, name="plan")
    with pytest.raises(
        ControllerProfileError, match=r"tier2\.grid\.cell: Expected `float` <= 0\.5"
    ):
        parse_controller_profile(data)


def test_trailer_epsilon_is_profile_data() -> None:
    data = changed("trailer.visible_epsilon", 0.2)
    profile = parse_controller_profile(data)
    trailer = next(a for a in DecisionCycle(profile, seed=0).advisors if a.name == "Trailer")
    assert isinstance(trailer, Trailer) and trailer.visible_epsilon == 0.2
    paper = load_controller_profile("paper")
    assert paper.trailer.visible_epsilon == 0.05

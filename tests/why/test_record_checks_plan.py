"""A record's plan and the Enforcer's tier: every bad plan gets an error naming its field."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

from common.actions import action_set
from common.records import normalize_tier
from common.validation import RecordError, decode_record_json
from services.why.record_checks import validate_record

PAPER = action_set("paper")


def valid_plan() -> dict[str, Any]:
    return {
        "id": 3,
        "planner": "trails",
        "waypoints": [[4.0, 0.0, "doorway"], [4.0, 6.0]],
        "current": 1,
        "length": 8.5,
        "scores": {"distance": 4.0, "trails": 0.0},
        "costs": {"distance": 8.5, "trails": 2.0},
        "alternative": "distance",
        "alternative_scores": {"distance": 0.0, "trails": 10.0},
        "alternative_costs": {"distance": 7.0, "trails": 9.0},
        "alternative_length": 7.0,
        "alternative_waypoints": [[0.0, 6.0, ""]],
        "crowded": [[2, 4.0, 6.5, 4.0, 7.5, 1.5]],
        "alternative_crowded": [[0, 0.0, 2.0, 0.0, 4.0, 2.0]],
        "replanned": True,
        "reason": "new_target",
        "planning_ms": 12.5,
    }


def record(plan: dict[str, Any], tier: str = "tier3") -> dict[str, Any]:
    return {
        "decision": 9,
        "tier": tier,
        "chosen": "forward:2",
        "candidates": ["pause", "forward:1", "forward:2"],
        "comments": {"Greedy": {"pause": 0, "forward:1": 4, "forward:2": 10}},
        "plan_active": True,
        "plan": plan,
    }


def check(plan: dict[str, Any], code: str, field: str) -> None:
    # Python's json writes NaN and Infinity; the decoder reads them to name the field.
    with pytest.raises(RecordError) as caught:
        validate_record(decode_record_json(json.dumps(record(plan))), PAPER)
    assert (caught.value.code, caught.value.field) == (code, field)
    assert caught.value.message.startswith(f"{field}: ")


def test_a_valid_plan_passes() -> None:
    decoded = decode_record_json(json.dumps(record(valid_plan())))
    assert validate_record(decoded, PAPER) == "tier3"
    assert decoded.plan is not None and decoded.plan.waypoints[0].landmark == "doorway"
    assert decoded.plan.crowded[0].leg == 2 and decoded.plan.crowded[0].density == 1.5
    # current may point past the last waypoint: the plan heads for the target itself.
    assert (
        validate_record(
            decode_record_json(json.dumps(record(valid_plan() | {"current": 2}))), PAPER
        )
        == "tier3"
    )


def _set(path: str, value: Any) -> dict[str, Any]:
    plan = valid_plan()
    *outer, last = path.split(".")
    target: Any = plan
    for part in outer:
        target = target[part]
    target[last] = value
    return plan


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("id", 0, "plan.id"),
        ("planner", "", "plan.planner"),
        ("waypoints", [[1.0, 2.0], [math.nan, 2.0]], "plan.waypoints[1].x"),
        ("waypoints", [[1.0, math.inf]], "plan.waypoints[0].y"),
        ("current", -1, "plan.current"),
        ("current", 3, "plan.current"),
        ("length", -1.0, "plan.length"),
        ("length", math.inf, "plan.length"),
        ("scores.distance", 10.5, "plan.scores.distance"),
        ("scores.trails", -0.1, "plan.scores.trails"),
        ("scores.trails", math.nan, "plan.scores.trails"),
        ("scores", {"": 1.0}, "plan.scores"),
        ("costs.trails", math.inf, "plan.costs.trails"),
        ("alternative", "", "plan.alternative"),
        ("alternative_scores.trails", 11.0, "plan.alternative_scores.trails"),
        ("alternative_costs.distance", math.nan, "plan.alternative_costs.distance"),
        ("alternative_length", -2.0, "plan.alternative_length"),
        ("alternative_length", math.nan, "plan.alternative_length"),
        ("alternative_waypoints", [[math.inf, 0.0]], "plan.alternative_waypoints[0].x"),
        ("planning_ms", -1.0, "plan.planning_ms"),
        # A crowded stretch lies on a leg of its route: 0 ... len(waypoints).
        ("crowded", [[3, 4.0, 6.5, 4.0, 7.5, 1.5]], "plan.crowded[0].leg"),
        ("crowded", [[-1, 4.0, 6.5, 4.0, 7.5, 1.5]], "plan.crowded[0].leg"),
        ("crowded", [[2, 4.0, math.nan, 4.0, 7.5, 1.5]], "plan.crowded[0].y0"),
        ("crowded", [[2, 4.0, 6.5, 4.0, 7.5, -0.5]], "plan.crowded[0].density"),
        ("alternative_crowded", [[2, 0.0, 2.0, 0.0, 4.0, 2.0]], "plan.alternative_crowded[0].leg"),
        (
            "alternative_crowded",
            [[0, 0.0, 2.0, math.inf, 4.0, 2.0]],
            "plan.alternative_crowded[0].x1",
        ),
    ],
)
def test_a_bad_plan_names_its_field(path: str, value: Any, field: str) -> None:
    check(_set(path, value), "bad_plan", field)


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("scores.distance", "low", "plan.scores.distance"),
        ("alternative_costs.trails", [1], "plan.alternative_costs.trails"),
        ("current", "first", "plan.current"),
        ("planner", 7, "plan.planner"),
    ],
)
def test_a_plan_of_the_wrong_shape_names_its_field(path: str, value: Any, field: str) -> None:
    check(_set(path, value), "invalid_record", field)


def test_the_enforcer_is_a_tier() -> None:
    assert normalize_tier("enforcer") == normalize_tier(" Enforcer ") == "enforcer"
    data = record(valid_plan(), tier="enforcer") | {"comments": {}}
    assert validate_record(decode_record_json(json.dumps(data)), PAPER) == "enforcer"
    with pytest.raises(RecordError) as caught:
        validate_record(decode_record_json(json.dumps(data | {"tier": "tier2"})), PAPER)
    assert "'enforcer'" in caught.value.message

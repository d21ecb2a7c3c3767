"""The live view among people: everyone on the floor goes to a page with each frame (the
newest only), the crowd model as a large piece of its own (an older revision never replaces
a newer), and both arrive in a snapshot; what does not decode is passed over."""

from __future__ import annotations

import msgspec

from common.people import FLOW_DIRECTIONS, CrowdModel, PeopleTruth, PersonTruth
from services.dashboard.intake import Intake
from services.dashboard.live import LiveView


def truth(t: float, x: float) -> PeopleTruth:
    return PeopleTruth(time=t, people=[PersonTruth(3, x, 2.0, 1.5708, 1.2, 0.25)])


def crowd(revision: int) -> CrowdModel:
    flow = [0.0] * (4 * FLOW_DIRECTIONS)
    flow[1 * FLOW_DIRECTIONS + 2] = 0.5  # cell 1: people walking north
    return CrowdModel(
        origin_x=0.0,
        origin_y=0.0,
        cell=2.0,
        width=2,
        height=2,
        learner="cusum",
        density=[0.0, 1.25, 0.0, 0.333],
        risk=[0.0] * 4,
        flow=flow,
        exposures=[1.0] * 4,
        visits=[0.0] * 4,
        seen=[0.0, 1.0, 0.0, 0.0],
        changes=[0] * 4,
        observations=3,
        revision=revision,
    )


def test_people_come_with_every_frame_and_only_the_newest() -> None:
    live = LiveView()
    page = live.open_page()
    live.take(page)  # the first snapshot
    intake = Intake(live)
    intake.handle("people", msgspec.msgpack.encode(truth(1.0, 4.0)))
    intake.handle("people", msgspec.msgpack.encode(truth(1.1, 4.5)))
    [frame] = live.take(page)
    assert frame["type"] == "frame"
    assert frame["people"] == {"time": 1.1, "people": [[3, 4.5, 2.0, 1.57, 1.2, 0.25]]}
    assert live.snapshot()["people"] == frame["people"]
    intake.handle("people", b"\x00not a record")
    assert intake.bad == 1 and live.take(page) == []


def test_the_crowd_model_is_a_layer_of_its_own() -> None:
    live = LiveView()
    page = live.open_page()
    live.take(page)
    live.on_crowd(crowd(5))
    [message] = live.take(page)
    assert message["type"] == "crowd"
    shown = message["crowd"]
    assert shown["density"] == [0.0, 1.25, 0.0, 0.33]
    assert shown["flow"] == [[1, 2, 0.5]]  # cell 1, north, half a person a look
    assert (shown["width"], shown["height"], shown["cell"]) == (2, 2, 2.0)
    live.on_crowd(crowd(4))  # older: kept out
    assert live.take(page) == [] and live.crowd is not None and live.crowd["revision"] == 5
    assert live.snapshot()["crowd"]["revision"] == 5

"""ModelFeed against a real router: the newest model heard is the one decided with, older and
broken ones are passed over, and the wait for a reached target's revision is bounded."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import msgspec
import pytest
import zenoh

from common.records import Marker, Region, SpatialModel, Trail
from common.requests import MSGPACK, Reply
from common.shell import Shell, answer
from common.zenoh_conf import ZenohOptions
from services.controller.model_feed import ModelDecoder, ModelFeed
from services.ops.launch import client, router


@pytest.fixture
def shell(tmp_path: Path) -> Iterator[tuple[Shell, zenoh.Session]]:
    with router(tmp_path) as (endpoint, _), client(endpoint) as other:
        options = ZenohOptions(router=endpoint, robot="feed")
        with Shell("controller", options, handle_signals=False) as opened:
            yield opened, other


def model(revision: int) -> bytes:
    return msgspec.msgpack.encode(
        SpatialModel(revision=revision, regions=[Region(x=1.0, y=1.0, r=1.0)])
    )


def wait_until(check: object, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not callable(check) or not check():
        assert time.monotonic() < deadline
        time.sleep(0.02)  # polling what the subscription delivered


def test_the_newest_model_heard_is_the_one_used(shell: tuple[Shell, zenoh.Session]) -> None:
    controller, other = shell
    feed = ModelFeed(controller, wait=1.0)
    assert feed.current() == (None, None)
    publisher = other.declare_publisher(controller.keys.spatial_update)
    wait_until(lambda: (publisher.put(model(2)), feed.current()[1] == 2)[1])
    publisher.put(model(1))  # an older revision changes nothing
    publisher.put(b"\xc1 not a model")  # nor does garbage
    publisher.put(model(3))
    wait_until(lambda: feed.current()[1] == 3)
    index, revision = feed.current()
    assert index is not None and revision == 3 and index.model.regions
    feed.close()


def test_the_wait_for_a_new_revision_is_bounded(shell: tuple[Shell, zenoh.Session]) -> None:
    controller, other = shell
    feed = ModelFeed(controller, wait=0.5)
    began = time.monotonic()
    feed.await_next()  # no learner alive: no wait at all
    assert time.monotonic() - began < 2.0
    token = other.liveliness().declare_token(controller.keys.alive("spatial_model"))
    queryable = other.declare_queryable(controller.keys.spatial_model)
    served = threading.Event()

    def learner() -> None:  # answers the revision asked for
        query = queryable.recv()
        answer(query, lambda request: Reply(model(7), MSGPACK), "learner")
        served.set()

    threading.Thread(target=learner, daemon=True).start()
    deadline = time.monotonic() + 10  # the token reaches the controller's session first
    while not controller.alive("spatial_model"):
        assert time.monotonic() < deadline, "the learner's liveliness token never arrived"
    feed.await_next()
    assert served.wait(5) and feed.current()[1] == 7
    token.undeclare()
    queryable.undeclare()
    feed.close()


def trail(x: float) -> Trail:
    return Trail(markers=[Marker(x=x, y=1.0, theta=0.0, ranges=[1.0, 2.5, x])])


def test_a_trail_a_newer_revision_still_holds_is_kept_as_it_was(
    shell: tuple[Shell, zenoh.Session], caplog: pytest.LogCaptureFixture
) -> None:
    """The model is decoded as a whole would be, and a trail unchanged byte for byte is the
    same Trail as before (the Trailer keeps what it worked out of it); a changed one is new."""
    controller, other = shell
    feed = ModelFeed(controller, wait=1.0)
    publisher = other.declare_publisher(controller.keys.spatial_update)

    def heard(m: SpatialModel) -> SpatialModel:
        data = msgspec.msgpack.encode(m)
        wait_until(lambda: (publisher.put(data), feed.current()[1] == m.revision)[1])
        index = feed.current()[0]
        assert index is not None
        assert index.model == msgspec.msgpack.decode(data, type=SpatialModel)
        return index.model

    first = heard(SpatialModel(revision=1, trails=[trail(1.0)], learned=["r:1"]))
    second = heard(SpatialModel(revision=2, trails=[trail(1.0), trail(2.0)], learned=["r:2"]))
    assert second.trails[0] is first.trails[0]
    third = heard(SpatialModel(revision=3, trails=[trail(1.5), trail(2.0)]))
    assert third.trails[0] is not second.trails[0] and third.trails[1] is second.trails[1]
    # a model with a broken trail is passed over whole: the one before stays
    broken = msgspec.msgpack.encode(SpatialModel(revision=4, trails=[trail(1.5)]))
    broken = broken.replace(b"markers", b"markerz")
    wait_until(
        lambda: (publisher.put(broken), feed.current(), "bad spatial model" in caplog.text)[2]
    )
    index, revision = feed.current()
    assert revision == 3 and index is not None and index.model.trails[1] is third.trails[1]
    feed.close()


def test_the_decoder_gives_the_model_a_whole_decode_gives_and_keeps_unchanged_trails() -> None:
    decoder = ModelDecoder()
    models = [
        SpatialModel(revision=1, trails=[trail(1.0)], regions=[Region(x=1.0, y=1.0, r=1.0)]),
        SpatialModel(revision=2, trails=[trail(1.0), trail(2.0)], learned=["r:1", "r:2"]),
        SpatialModel(revision=3, trails=[trail(3.0), trail(2.0)]),
    ]
    decoded = []
    for m in models:
        data = msgspec.msgpack.encode(m)
        decoded.append(decoder.decode(data))
        assert decoded[-1] == msgspec.msgpack.decode(data, type=SpatialModel) == m
    assert decoded[1].trails[0] is decoded[0].trails[0]
    assert decoded[2].trails[0] is not decoded[1].trails[0]
    assert decoded[2].trails[1] is decoded[1].trails[1]
    broken = msgspec.msgpack.encode(SpatialModel(revision=4, trails=[trail(3.0), trail(9.0)]))
    with pytest.raises(msgspec.ValidationError):
        decoder.decode(broken.replace(b"theta", b"thetb"))
    again = decoder.decode(msgspec.msgpack.encode(models[2]))  # what it kept is model 3's
    assert again.trails[0] is decoded[2].trails[0]

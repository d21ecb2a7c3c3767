"""The controller's copy of the spatial model: the newest update it has heard, indexed for
the Advisors, and a bounded wait for the revision a reached target produces."""

from __future__ import annotations

import logging
import threading

import msgspec
import zenoh

from common.records import SpatialModel, Trail
from common.shell import Shell
from services.spatial_model.queries import ModelIndex

log = logging.getLogger("whynav.controller")


class _Revision(msgspec.Struct, tag_field="type", tag="spatial_model"):
    """A model's revision alone: read past the rest of a model of several MB, so that one
    heard again (published and also the answer to `await_next`) is not decoded twice."""

    revision: int = 0


class _Parts(SpatialModel, tag="spatial_model"):
    """A model with its trails left encoded: most of a model's bytes are its trails'
    scans, and a revision keeps every trail the one before had, byte for byte."""

    trails: list[msgspec.Raw] = msgspec.field(default_factory=list)  # type: ignore[assignment]


class ModelDecoder:
    """Models as the learner publishes them, decoded: a trail the one before held byte for
    byte is that very Trail (not decoded again, and the Trailer keeps its sights of it)."""

    def __init__(self) -> None:
        self._parts = msgspec.msgpack.Decoder(_Parts)
        self._trail = msgspec.msgpack.Decoder(Trail)
        #: The last model's trails with their encodings (bounded: one model's).
        self._trails: list[tuple[bytes, Trail]] = []

    def decode(self, payload: bytes) -> SpatialModel:
        """The model (msgspec's DecodeError or ValidationError if it is none; the trails
        kept are then those of the model before)."""
        parts = self._parts.decode(payload)
        trails = [self._trail_of(t, bytes(raw)) for t, raw in enumerate(parts.trails)]
        fields = {f: getattr(parts, f) for f in SpatialModel.__struct_fields__}
        self._trails = trails
        return SpatialModel(**{**fields, "trails": [t for _, t in trails]})

    def _trail_of(self, t: int, data: bytes) -> tuple[bytes, Trail]:
        if t < len(self._trails) and self._trails[t][0] == data:
            return self._trails[t]
        return data, self._trail.decode(data)


class ModelFeed:
    """Subscribes to `spatial_model/update`; the callback only stores the bytes."""

    def __init__(self, shell: Shell, wait: float) -> None:
        self.shell = shell
        self.keys = shell.keys
        self.wait = wait
        self._lock = threading.Lock()
        self._pending: bytes | None = None
        self._index: ModelIndex | None = None
        self._models = ModelDecoder()
        self._revision = msgspec.msgpack.Decoder(_Revision)
        self._subscriber = shell.session.declare_subscriber(
            self.keys.spatial_update, self._on_update
        )

    def _on_update(self, sample: zenoh.Sample) -> None:
        with self._lock:
            self._pending = sample.payload.to_bytes()

    def _take(self, payload: bytes) -> None:
        try:
            revision = self._revision.decode(payload).revision
            if self._index is not None and revision <= self._index.revision:
                return  # not newer: the rest need not be read
            model = self._models.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            log.warning("ignored a bad spatial model: %s", e)
            return
        self._index = ModelIndex(model)

    def current(self) -> tuple[ModelIndex | None, int | None]:
        """The newest model (decoded here, on the controller's own thread)."""
        with self._lock:
            payload, self._pending = self._pending, None
        if payload is not None:
            self._take(payload)
        index = self._index
        return index, (index.revision if index is not None else None)

    def await_next(self) -> None:
        """After a reached target: wait (bounded) for the revision it produces, if the
        spatial-model service is there; otherwise carry on with the model we have."""
        if self.wait <= 0:
            return
        if not self.shell.alive("spatial_model"):
            return
        _, revision = self.current()
        wanted = (revision or 0) + 1
        selector = f"{self.keys.spatial_model}?min_revision={wanted};timeout={self.wait}"
        for reply in self.shell.get(selector, timeout=self.wait + 2.0):
            if reply.ok is not None:
                self._take(reply.ok.payload.to_bytes())
            else:
                log.info(
                    "no spatial model revision %d within %.1f s; carrying on", wanted, self.wait
                )

    def close(self) -> None:
        self._subscriber.undeclare()

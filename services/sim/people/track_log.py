"""The simulator's track log: on a floor with people, after every reset and action, where the
robot is and the contacts the action made, and (at most every `every` simulated seconds, and
whenever there was a contact) where everyone is. It is what the social metrics are measured
from after a run (`whynav experiment`): the decision log holds only what the robot perceived.

A file of length-prefixed MessagePack frames, each written whole and flushed, so a log cut
short (the sim killed) reads up to its last whole frame.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

import msgspec

from common.people import Contact, PeopleTruth, PersonTruth
from common.records import Pose

TRACKS_FILE = "tracks.msgpack"
_LENGTH = struct.Struct("<I")


class TrackSample(msgspec.Struct, frozen=True, array_like=True):
    """One moment: simulated time, the robot's pose, whether it was stopped (a wall or a
    person), its contacts with people since the last sample, and everyone's truth (None
    when this sample does not carry it). `reset`: the world started again here."""

    time: float
    pose: Pose
    collided: bool = False
    contacts: list[Contact] = []
    people: list[PersonTruth] | None = None
    reset: bool = False


class TrackSampler:
    """Makes the samples: everyone's truth at most every `every` s of simulated time (and at
    a reset, and with every contact), the robot's pose always."""

    def __init__(self, every: float = 0.2) -> None:
        self.every = every
        self._last: float | None = None

    def sample(
        self,
        time: float,
        pose: Pose,
        truth: PeopleTruth | None,
        contacts: list[Contact] | None = None,
        collided: bool = False,
        reset: bool = False,
    ) -> TrackSample:
        people = None
        due = reset or self._last is None or time - self._last >= self.every - 1e-9
        if truth is not None and (due or contacts):
            people = truth.people
            self._last = time
        return TrackSample(time, pose, collided, contacts or [], people, reset)


class TrackWriter:
    """Appends samples to a track log."""

    def __init__(self, path: str | Path, every: float = 0.2) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._out: BinaryIO = self.path.open("ab")
        self.sampler = TrackSampler(every)
        self._encoder = msgspec.msgpack.Encoder()

    def add(
        self,
        time: float,
        pose: Pose,
        truth: PeopleTruth | None,
        contacts: list[Contact] | None = None,
        collided: bool = False,
        reset: bool = False,
    ) -> None:
        sample = self.sampler.sample(time, pose, truth, contacts, collided, reset)
        frame = self._encoder.encode(sample)
        self._out.write(_LENGTH.pack(len(frame)) + frame)
        self._out.flush()

    def close(self) -> None:
        self._out.close()


def read_tracks(path: str | Path) -> Iterator[TrackSample]:
    """Every whole sample of a track log, in order (a torn last frame is left out)."""
    decoder = msgspec.msgpack.Decoder(TrackSample)
    data = Path(path).read_bytes()
    at = 0
    while at + _LENGTH.size <= len(data):
        (size,) = _LENGTH.unpack_from(data, at)
        end = at + _LENGTH.size + size
        if end > len(data):
            return
        yield decoder.decode(data[at + _LENGTH.size : end])
        at = end

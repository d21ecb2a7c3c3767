"""The situation answers' phrases (phrases.toml), read once and checked as they are read."""

from __future__ import annotations

import math
from functools import cache

import msgspec

from common.data_files import decode_toml, shipped_toml
from services.why.phrase_table import PhraseTable


class _Strict(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A section of the file: an unknown key is an error naming it."""


class Ordinal(_Strict, frozen=True):
    suffixes: dict[str, str]
    other: str


class TargetWords(_Strict, frozen=True):
    heading: str
    heading_unnumbered: str
    none: str


class DistanceWords(_Strict, frozen=True):
    how_far: str
    not_yet: str
    there: str
    here: str
    along_route: str
    straight_line: str
    no_target: str
    no_pose: str
    yes_no_cues: tuple[str, ...]


class PlaceWords(_Strict, frozen=True):
    near: float
    mapped_within: float
    inside: str
    at_exit: str
    inside_closed: str
    doorway: str
    between: str
    unmapped: str
    no_pose: str


class Directions(_Strict, frozen=True):
    compass: tuple[str, str, str, str, str, str, str, str]
    ahead: str
    left: str
    right: str
    behind: str


class ProgressWords(_Strict, frozen=True):
    under_way: str
    done: str
    under_way_abandoned: str
    done_abandoned: str
    #: none left, one left, more left ({count}).
    left: tuple[str, str, str]
    no_time: str


class LearnedWords(_Strict, frozen=True):
    known: str
    known_and_seen: str
    only_seen: str
    nothing: str
    rooms: str
    doors: str
    trails: str
    spots: str
    serial_comma: bool
    percent_step: int


class Wording(_Strict, frozen=True):
    pace: float
    arrived_within: float
    decimals: int
    ordinal: Ordinal
    plural: dict[str, tuple[str, str]]
    time: dict[str, list[tuple[float, str]]]
    target: TargetWords
    distance: DistanceWords
    place: PlaceWords
    directions: Directions
    progress: ProgressWords
    learned: LearnedWords

    def __post_init__(self) -> None:
        if not (math.isfinite(self.pace) and self.pace > 0):
            raise ValueError(f"pace: {self.pace!r} is not a positive speed")

    @property
    def times(self) -> PhraseTable:
        return PhraseTable.from_pairs([[b, p] for b, p in self.time["spoken"]])

    def counted(self, count: int, thing: str) -> str:
        """ "1 target", "3 targets"."""
        one, many = self.plural[thing]
        return f"{count} {one if count == 1 else many}"

    def word(self, count: int, thing: str) -> str:
        one, many = self.plural[thing]
        return one if count == 1 else many

    def nth(self, number: int) -> str:
        """ "1st", "2nd", "3rd", "4th", "11th", "21st"."""
        teen = 10 <= number % 100 <= 19
        suffix = self.ordinal.other if teen else self.ordinal.suffixes.get(str(number % 10))
        return f"{number}{suffix or self.ordinal.other}"

    def duration(self, seconds: float) -> str:
        """A time as spoken ("about 15 seconds", "about 6 minutes", "about 1.5 hours")."""
        phrase = self.times.phrase(max(0.0, seconds))
        hours = round(seconds / 1800) / 2
        return phrase.format(minutes=round(seconds / 60), hours=f"{hours:g}")

    def point(self, x: float, y: float) -> str:
        return f"({x:.{self.decimals}f}, {y:.{self.decimals}f})"


def parse_wording(text: str) -> Wording:
    """The wording from the file's text; ValueError naming the key at fault."""
    return decode_toml(text, Wording, "phrases.toml")


@cache
def wording() -> Wording:
    """The shipped phrases."""
    return shipped_toml("services.why.situation", "phrases.toml", Wording)

"""The understanding's tables (data/understanding.toml), read once and checked as they are read:
a typo in a key is an error naming it, not a rule silently missing."""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import Literal

import msgspec

from common.data_files import decode_toml


class _Strict(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A section of the file: an unknown key is an error naming it."""


class Verdict(_Strict, frozen=True):
    unknown_below: float
    clarify_within: float


class ModelSettings(_Strict, frozen=True):
    char_ngrams: tuple[int, int]
    word_ngrams: tuple[int, int]
    c: float
    solver: Literal["lbfgs", "newton-cg"]
    max_iter: int
    random_state: int
    typo_copies: int
    typo_rate: float


class Spelling(_Strict, frozen=True):
    min_length: int
    max_edits: int
    min_count: int
    long_word: int
    long_edits: int


class Normal(_Strict, frozen=True):
    words: dict[str, str]
    verbs: dict[str, str]


class Slots(_Strict, frozen=True):
    fillers: frozenset[str]
    longest_phrase: int
    fuzzy_similarity: float
    any_other: frozenset[str]
    cue_reach: int
    negations: frozenset[str]
    contrasts: tuple[str, ...]
    done: tuple[str, ...]
    degrees: frozenset[str]
    radians: frozenset[str]
    heading_cues: frozenset[str]
    target_cues: frozenset[str]
    motion: frozenset[str]
    toward: frozenset[str]
    place_cues: frozenset[str]
    unitless_degrees_above: float
    number_words: dict[str, float]
    compass: dict[str, float]
    synonyms: dict[str, str]


class FollowUp(_Strict, frozen=True):
    same_decision: tuple[str, ...]
    before: tuple[str, ...]
    fillers: frozenset[str]
    default_question: str
    past: frozenset[str]
    first: frozenset[str]
    second: frozenset[str]


class Typos(_Strict, frozen=True):
    rows: tuple[str, ...]
    kinds: tuple[Literal["swap", "drop", "double", "neighbour"], ...]
    min_length: int


class Settings(_Strict, frozen=True):
    questions: tuple[str, ...]
    verdict: Verdict
    model: ModelSettings
    spelling: Spelling
    normal: Normal
    slots: Slots
    follow_up: FollowUp
    typos: Typos

    def __post_init__(self) -> None:
        if "unknown" not in self.questions:
            raise ValueError("questions: 'unknown' must be one of them")
        if self.follow_up.default_question not in self.questions:
            raise ValueError("follow_up.default_question: not one of the questions")


def data_text(name: str) -> str:
    """A file of the understanding's data folder, as text."""
    files = resources.files("services.why.understanding")
    return files.joinpath(f"data/{name}").read_text("utf-8")


def parse_settings(text: str) -> Settings:
    """The settings from the file's text; ValueError naming the key at fault."""
    return decode_toml(text, Settings, "understanding.toml")


@cache
def settings() -> Settings:
    """The shipped settings."""
    return parse_settings(data_text("understanding.toml"))

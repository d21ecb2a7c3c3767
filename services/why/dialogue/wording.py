"""The dialogue's wording and limits (dialogue.toml), read once and checked as they are read."""

from __future__ import annotations

import math
from functools import cache

import msgspec

from common.data_files import decode_toml, shipped_toml


class _Strict(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A section of the file: an unknown key is an error naming it."""


class ConversationLimits(_Strict, frozen=True):
    capacity: int
    idle_seconds: float

    def __post_init__(self) -> None:
        if self.capacity < 1:
            raise ValueError(f"conversations.capacity: {self.capacity} is not at least 1")
        if not (math.isfinite(self.idle_seconds) and self.idle_seconds > 0):
            raise ValueError(f"conversations.idle_seconds: {self.idle_seconds!r} is not positive")


class Described(_Strict, frozen=True):
    """Each question as a clause of "Did you mean ...?"."""

    why: str
    why_undecided: str
    why_not: str
    why_not_any: str
    confidence: str
    what_if: str
    what_if_anywhere: str
    plan: str
    route: str
    target: str
    distance: str
    place: str
    progress: str
    learned: str


class AskBack(_Strict, frozen=True):
    template: str
    questions: Described


class WhyNotWords(_Strict, frozen=True):
    chosen: str


class Unknown(_Strict, frozen=True):
    text: str


class SituationWords(_Strict, frozen=True):
    earlier: str
    newer_model: str
    no_place: str


class DialogueWording(_Strict, frozen=True):
    conversations: ConversationLimits
    ask_back: AskBack
    why_not: WhyNotWords
    unknown: Unknown
    situation: SituationWords


def parse_dialogue(text: str) -> DialogueWording:
    """The wording from the file's text; ValueError naming the key at fault."""
    return decode_toml(text, DialogueWording, "dialogue.toml")


@cache
def dialogue_wording() -> DialogueWording:
    """The shipped wording."""
    return shipped_toml("services.why.dialogue", "dialogue.toml", DialogueWording)

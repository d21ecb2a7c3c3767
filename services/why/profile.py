"""An explanation profile: phrase tables, thresholds, templates and switches, read from TOML.

The two shipped profiles are `paper` (the default) and `semaforr-2021`; a profile is
data, so wording and thresholds change without touching code.
"""

from __future__ import annotations

import difflib
import re
import tomllib
from dataclasses import dataclass, field, replace
from functools import cache
from importlib import resources
from typing import Any, Literal

import msgspec

from common.actions import ActionSet, action_set
from common.validation import error_message, field_of
from services.why.phrase_table import PhraseTable, decode_tables
from services.why.plan_answers import PlanWording
from services.why.route import RouteWording
from services.why.waypoints import WaypointNames

#: The shipped profiles: one file each in services/why/profiles/ (adding a profile is adding
#: its file).
PROFILES: tuple[str, ...] = tuple(
    sorted(
        path.name.removesuffix(".toml")
        for path in resources.files("services.why").joinpath("profiles").iterdir()
        if path.name.endswith(".toml")
    )
)
DEFAULT_PROFILE = "paper"


@dataclass(frozen=True)
class Rationale:
    support: str
    opposition: str
    why_not: str
    missing_in_original: bool = False
    #: The texts while the decision heads for a waypoint of a plan, with {waypoint} for its
    #: name; None when the rationale does not speak of the target.
    on_route: Rationale | None = None

    def heading_for(self, waypoint: str | None) -> Rationale:
        """The texts for a decision heading for `waypoint` (None: the target itself)."""
        r = self.on_route
        if waypoint is None or r is None:
            return self
        return Rationale(
            support=r.support.format(waypoint=waypoint),
            opposition=r.opposition.format(waypoint=waypoint),
            why_not=r.why_not.format(waypoint=waypoint),
        )


class TierOneTexts(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    why: str
    confidence: str
    why_not_suffix: str
    why_with_typo: str | None = None
    #: A rule that yields to people (give_way, keep_right): the texts when it yielded to more
    #: than one person, with {count}; `why` and the others speak of one.
    why_many: str | None = None
    why_not_suffix_many: str | None = None


class Switches(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    spread: Literal["sample", "population"]
    mention: Literal["every", "strongest"]
    serial_comma_why: bool
    serial_comma_why_not: bool
    tier1_alternatives: Literal["candidates", "action_set"]
    original_tier_codes: bool
    plan_substitution: bool
    only_pause: Literal["all_but_pause_vetoed", "every_move_and_turn_vetoed"]
    mild_opposition_join_defect: bool
    list_phrase_key_00: bool
    tier_1_8_typo: bool
    empty_rationale_for_unknown: bool


class _Strict(msgspec.Struct, forbid_unknown_fields=True):
    """A section of a profile file: an unknown key (a typo) is an error naming it."""


class _Thresholds(_Strict):
    t_support: list[tuple[float, str]]
    mention_band: tuple[float, float]
    agreement: list[tuple[float, str]]
    overall_support: list[tuple[float, str]]
    confidence: list[tuple[float, str]]
    support_difference: list[tuple[float, str]]
    clear_preference: float


class _Templates(_Strict):
    clause: str
    why_with_opposition: str
    why: str
    why_without_support: str
    what_if_with_opposition: str
    what_if: str
    what_if_without_support: str
    what_if_last_target: str
    support_sentence: str
    confidence_both: str
    confidence_agreement: str
    confidence_support: str
    confidence_concede_agreement: str
    confidence_concede_support: str
    why_not_both: str
    why_not_for: str
    why_not_against: str
    why_not_neither: str
    vetoed: str
    tier1_why_not: str
    not_offered_turn: str
    not_offered_move: str
    not_offered: str


class _OnlyPause(_Strict):
    moves_why: str
    moves_confidence: str
    other_why: str
    other_confidence: str
    #: AvoidPeople (with AvoidWalls at most) left only the pause: people were too close.
    people_why: str
    people_confidence: str


class _DecidedBy(_Strict):
    """Which rule decided, as a tag beside a decision; `enforcer` may name {waypoint}."""

    victory: str
    enforcer: str
    only_pause: str
    tier1: str
    tier3: str
    #: The rules that yield to people (the `social` controller profile).
    give_way: str
    keep_right: str


class _Distances(_Strict):
    #: Lengths as spoken (m -> "about 4 meters").
    spoken: PhraseTable


class _Rationale(_Strict):
    support: str
    opposition: str
    why_not: str | None = None
    missing_in_original: bool = False
    on_route: _Rationale | None = None


class ProfileFile(_Strict):
    """The layout of a profile's TOML file, checked as it is read."""

    name: str
    action_set: str
    switches: Switches
    thresholds: _Thresholds
    templates: _Templates
    only_pause: _OnlyPause
    tier1: dict[str, TierOneTexts]
    decided_by: _DecidedBy
    veto_reasons: dict[str, str]
    actions: dict[str, tuple[str, str]]
    rationales: dict[str, _Rationale]
    aliases: dict[str, str]
    waypoint: WaypointNames
    distances: _Distances
    plan: PlanWording
    route: RouteWording
    synonyms: dict[str, str] = {}


class WhyProfileError(ValueError):
    """A profile file that cannot be used; the message names the key."""


@dataclass(frozen=True)
class WhyProfile:
    """Everything Why needs to word a decision one way."""

    name: str
    actions: ActionSet
    switches: Switches
    t_support: PhraseTable
    mention_band: tuple[float, float]
    agreement: PhraseTable
    overall_support: PhraseTable
    confidence: PhraseTable
    support_difference: PhraseTable
    clear_preference: float
    templates: dict[str, str]
    only_pause: dict[str, str]
    tier1: dict[str, TierOneTexts]
    #: branch ("victory", "enforcer", "only_pause", "tier3"; "tier1" for the original's
    #: codes) -> the tag of the rule that decided.
    decided_by: dict[str, str]
    veto_reasons: dict[str, str]
    #: action name -> (base form, -ing form); may hold phrase-only keys such as forward:0.
    phrases: dict[str, tuple[str, str]]
    rationales: dict[str, Rationale]
    aliases: dict[str, str]
    #: Plans (tier 2): the waypoint's names, lengths as spoken, "why this way", "which way".
    waypoints: WaypointNames
    distances: PhraseTable
    plan: PlanWording
    route: RouteWording
    _lookup: dict[str, str] = field(default_factory=dict, compare=False, repr=False)

    def base(self, action: str) -> str:
        return self.phrases[action][0]

    def ing(self, action: str) -> str:
        return self.phrases[action][1]

    def rationale(self, advisor: str) -> Rationale | None:
        """The advisor's texts, by its own name or an alias; None if the profile has none."""
        found = self.rationales.get(advisor)
        if found is None and advisor in self.aliases:
            found = self.rationales.get(self.aliases[advisor])
        if (
            found is not None
            and found.missing_in_original
            and (self.switches.empty_rationale_for_unknown)
        ):
            return None
        return found

    def resolve_action(self, text: str) -> str | None:
        """An action named by its name ("left:2"), a phrase ("bear left", "bearing left") or
        plain words ("stop", "go straight"), whatever the case and punctuation."""
        return self._lookup.get(phrase_key(text))

    def suggestions(self, text: str, count: int = 3) -> list[str]:
        """The phrases closest to an unknown alternative ("did you mean ...?")."""
        key = phrase_key(text)
        words = [k for k in self._lookup if not k[-1:].isdigit()]
        return difflib.get_close_matches(key, words, n=count, cutoff=0.5)

    @property
    def action_phrases(self) -> list[str]:
        """One phrase per action, in listing order: what a person may ask about."""
        return [self.base(name) for name in self.actions.names]


_PUNCTUATION = str.maketrans({c: " " for c in "?!.,;\"'`()"})
_ASKING = ("why not ", "why didn't you ", "why did you not ", "why don't you ", "why no ")


def phrase_key(text: str) -> str:
    """`"Why not TURN left?"` -> `"turn left"`: the form phrases are looked up by."""
    key = " ".join(text.lower().translate(_PUNCTUATION).split())
    for asking in _ASKING:
        if key.startswith(asking):
            key = key[len(asking) :]
    return key.replace(" : ", ":")


def _build_lookup(
    actions: ActionSet, phrases: dict[str, tuple[str, str]], synonyms: dict[str, str]
) -> dict[str, str]:
    lookup: dict[str, str] = {}
    for name in actions.names:
        lookup[name] = name
        lookup[name.replace(":", " ")] = name
        for form in phrases[name]:
            lookup.setdefault(phrase_key(form), name)
    for words, name in synonyms.items():
        if name not in actions:
            raise ValueError(f"synonyms.{words}: {name!r} is not an action of the profile")
        lookup.setdefault(phrase_key(words), name)
    return lookup


def _rationale(r: _Rationale) -> Rationale:
    return Rationale(
        support=r.support,
        opposition=r.opposition,
        why_not=r.why_not if r.why_not is not None else r.support,
        missing_in_original=r.missing_in_original,
        on_route=_rationale(r.on_route) if r.on_route is not None else None,
    )


def _where(error: msgspec.ValidationError) -> str:
    """A profile error as "plan.sure: no sentence for ...": the table's path, then what its
    own check said (which names its key), or msgspec's message."""
    text = error_message(error)
    path = field_of(error)
    if path is None or text.startswith(f"{path}:"):
        return text
    named = re.match(r"^([a-z_]+): ", text)
    return f"{path}.{text}" if named else f"{path}: {text}"


def _table(pairs: list[tuple[float, str]]) -> PhraseTable:
    return PhraseTable.from_pairs([[bound, phrase] for bound, phrase in pairs])


def parse_profile(data: dict[str, Any]) -> WhyProfile:
    """Build a WhyProfile from the parsed TOML: every key checked (an unknown one, a missing
    one or a wrong type is a WhyProfileError naming it), and every action given its phrases."""
    try:
        f = msgspec.convert(data, ProfileFile, dec_hook=decode_tables)
    except msgspec.ValidationError as e:
        raise WhyProfileError(f"profile {data.get('name', '?')}: {_where(e)}") from None
    except ValueError as e:  # a phrase table's bounds out of order
        raise WhyProfileError(f"profile {data.get('name', '?')}: {e}") from None
    actions = action_set(f.action_set)
    th = f.thresholds
    phrases = {str(k): (v[0], v[1]) for k, v in f.actions.items()}
    missing = [name for name in actions.names if name not in phrases]
    if missing:
        raise WhyProfileError(f"profile {f.name}: no phrases for {', '.join(missing)}")
    low, high = th.mention_band
    return WhyProfile(
        name=f.name,
        actions=actions,
        switches=f.switches,
        t_support=_table(th.t_support),
        mention_band=(float(low), float(high)),
        agreement=_table(th.agreement),
        overall_support=_table(th.overall_support),
        confidence=_table(th.confidence),
        support_difference=_table(th.support_difference),
        clear_preference=th.clear_preference,
        templates=msgspec.structs.asdict(f.templates),
        only_pause=msgspec.structs.asdict(f.only_pause),
        tier1=dict(f.tier1),
        decided_by=msgspec.structs.asdict(f.decided_by),
        veto_reasons=dict(f.veto_reasons),
        phrases=phrases,
        rationales={name: _rationale(r) for name, r in f.rationales.items()},
        aliases=dict(f.aliases),
        waypoints=f.waypoint,
        distances=f.distances.spoken,
        plan=f.plan,
        route=f.route,
        _lookup=_build_lookup(actions, phrases, dict(f.synonyms)),
    )


@cache
def load_profile(name: str = DEFAULT_PROFILE) -> WhyProfile:
    """A shipped profile by name (`services/why/profiles/<name>.toml`)."""
    if name not in PROFILES:
        raise KeyError(name)
    text = resources.files("services.why").joinpath(f"profiles/{name}.toml").read_text("utf-8")
    return parse_profile(tomllib.loads(text))


def with_switches(profile: WhyProfile, **changes: bool | str) -> WhyProfile:
    """A copy of a profile with some switches changed (e.g. the original's defects on)."""
    return replace(profile, switches=msgspec.structs.replace(profile.switches, **changes))

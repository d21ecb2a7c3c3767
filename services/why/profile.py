"""An explanation profile: phrase tables, thresholds, templates and switches, read from TOML.

The two shipped profiles are `paper` (the default) and `semaforr-2021`; a profile is
data, so wording and thresholds change without touching code.
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from typing import Any, Literal

from common.actions import ActionTable, action_table
from services.why.phrase_table import PhraseTable
from services.why.plan_answers import PlanWording, parse_plan_wording
from services.why.route import RouteWording
from services.why.waypoints import WaypointNames

PROFILES = ("paper", "semaforr-2021")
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


@dataclass(frozen=True)
class TierOneTexts:
    why: str
    confidence: str
    why_not_suffix: str
    why_with_typo: str | None = None


@dataclass(frozen=True)
class Switches:
    spread: Literal["sample", "population"]
    mention: Literal["every", "strongest"]
    serial_comma_why: bool
    serial_comma_why_not: bool
    tier1_alternatives: Literal["candidates", "action_table"]
    original_tier_codes: bool
    plan_substitution: bool
    only_pause: Literal["all_but_pause_vetoed", "every_move_and_turn_vetoed"]
    mild_opposition_join_defect: bool
    list_phrase_key_00: bool
    tier_1_8_typo: bool
    empty_rationale_for_unknown: bool


@dataclass(frozen=True)
class Profile:
    """Everything Why needs to word a decision one way."""

    name: str
    actions: ActionTable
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
    actions: ActionTable, phrases: dict[str, tuple[str, str]], synonyms: dict[str, str]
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


def _rationale(r: dict[str, Any]) -> Rationale:
    return Rationale(
        support=r["support"],
        opposition=r["opposition"],
        why_not=r.get("why_not", r["support"]),
        missing_in_original=bool(r.get("missing_in_original", False)),
        on_route=_rationale(r["on_route"]) if "on_route" in r else None,
    )


def parse_profile(data: dict[str, Any]) -> Profile:
    """Build a Profile from the parsed TOML, checking that every action has its phrases."""
    actions = action_table(data["action_table"])
    th = data["thresholds"]
    phrases = {str(k): (str(v[0]), str(v[1])) for k, v in data["actions"].items()}
    missing = [name for name in actions.names if name not in phrases]
    if missing:
        raise ValueError(f"profile {data['name']}: no phrases for {', '.join(missing)}")
    rationales = {name: _rationale(r) for name, r in data["rationales"].items()}
    tier1 = {str(k): TierOneTexts(**v) for k, v in data["tier1"].items()}
    low, high = th["mention_band"]
    return Profile(
        name=data["name"],
        actions=actions,
        switches=Switches(**data["switches"]),
        t_support=PhraseTable.from_pairs(th["t_support"]),
        mention_band=(float(low), float(high)),
        agreement=PhraseTable.from_pairs(th["agreement"]),
        overall_support=PhraseTable.from_pairs(th["overall_support"]),
        confidence=PhraseTable.from_pairs(th["confidence"]),
        support_difference=PhraseTable.from_pairs(th["support_difference"]),
        clear_preference=float(th["clear_preference"]),
        templates=dict(data["templates"]),
        only_pause=dict(data["only_pause"]),
        tier1=tier1,
        veto_reasons=dict(data["veto_reasons"]),
        phrases=phrases,
        rationales=rationales,
        aliases=dict(data["aliases"]),
        waypoints=WaypointNames.from_toml(data["waypoint"]),
        distances=PhraseTable.from_pairs(data["distances"]["spoken"]),
        plan=parse_plan_wording(data["plan"]),
        route=RouteWording.from_toml(data["route"]),
        _lookup=_build_lookup(actions, phrases, dict(data.get("synonyms", {}))),
    )


@cache
def load_profile(name: str = DEFAULT_PROFILE) -> Profile:
    """A shipped profile by name (`services/why/profiles/<name>.toml`)."""
    if name not in PROFILES:
        raise KeyError(name)
    text = resources.files("services.why").joinpath(f"profiles/{name}.toml").read_text("utf-8")
    return parse_profile(tomllib.loads(text))


def with_switches(profile: Profile, **changes: bool | str) -> Profile:
    """A copy of a profile with some switches changed (e.g. the original's defects on)."""
    from dataclasses import replace

    return replace(profile, switches=replace(profile.switches, **changes))  # type: ignore[arg-type]

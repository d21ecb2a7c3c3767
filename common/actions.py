"""Action names ("forward:4", "left:2", "pause") and the action sets that give them magnitudes.

An action is named by its kind and a 1-based index into its action set, so that records stay
readable and independent of the exact distances an action set uses.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from typing import Final, Literal

import msgspec

ActionKind = Literal["forward", "right", "left", "pause"]

#: The original's action type codes; they also fix the order in which actions are listed.
KIND_CODES: Final[dict[str, int]] = {"forward": 0, "right": 1, "left": 2, "pause": 3}
PAUSE: Final = "pause"


class Action(msgspec.Struct, frozen=True, tag="action", tag_field="type", omit_defaults=True):
    """One action: a move forward, a turn in place, or the pause (index 0).

    `magnitude` may name the distance (m) or angle (rad) outright instead of an index;
    the simulator checks it against its action set.
    """

    kind: ActionKind
    index: int = 0
    magnitude: float | None = None

    @property
    def name(self) -> str:
        return PAUSE if self.kind == "pause" else f"{self.kind}:{self.index}"

    @property
    def order(self) -> tuple[int, int]:
        return (KIND_CODES[self.kind], self.index)


class ActionNameError(ValueError):
    """An action name that does not parse, or names no action of the action set."""


def parse_action(name: str) -> Action:
    """Parse "forward:4" / "left:2" / "right:1" / "pause" (the grammar only, not the table)."""
    if name == PAUSE:
        return Action("pause")
    kind, sep, index = name.partition(":")
    if not sep or kind not in ("forward", "left", "right") or not index.isdigit() or len(index) > 4:
        raise ActionNameError(
            f"{name[:40]!r} is not an action name; expected 'pause', 'forward:K', 'left:K' or "
            "'right:K'"
        )
    return Action(kind, int(index))  # type: ignore[arg-type]


def action_order(name: str) -> tuple[int, int]:
    """Sort key of an action name: forward moves, right turns, left turns, then the pause."""
    return parse_action(name).order


@dataclass(frozen=True)
class ActionSet:
    """The actions a robot has: forward distances (m) and turn angles (rad), by name."""

    name: str
    forward: tuple[float, ...]
    turn: tuple[float, ...]
    #: Every action name of the table, for fast membership tests.
    name_set: frozenset[str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "name_set", frozenset(self.names))

    @property
    def names(self) -> tuple[str, ...]:
        """Every action of the table in listing order (moves, right turns, left turns, pause)."""
        return (
            tuple(f"forward:{k}" for k in range(1, len(self.forward) + 1))
            + tuple(f"right:{k}" for k in range(1, len(self.turn) + 1))
            + tuple(f"left:{k}" for k in range(1, len(self.turn) + 1))
            + (PAUSE,)
        )

    @property
    def move_set(self) -> tuple[str, ...]:
        """The forward decision's candidates: the pause and every forward move."""
        return (PAUSE, *(f"forward:{k}" for k in range(1, len(self.forward) + 1)))

    @property
    def turn_set(self) -> tuple[str, ...]:
        """The turn decision's candidates: every turn, right then left."""
        n = len(self.turn)
        return tuple(f"right:{k}" for k in range(1, n + 1)) + tuple(
            f"left:{k}" for k in range(1, n + 1)
        )

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self.name_set

    def magnitude(self, name: str) -> float:
        """Metres for a move, radians for a turn, 0 for the pause."""
        action = self.require(name)
        if action.kind == "pause":
            return 0.0
        values = self.forward if action.kind == "forward" else self.turn
        return values[action.index - 1]

    def require(self, name: str) -> Action:
        """Parse a name and check that this table has it."""
        action = parse_action(name)
        if name not in self:
            raise ActionNameError(
                f"{name[:40]!r} is not an action of the {self.name} action set "
                f"(forward:1..{len(self.forward)}, left/right:1..{len(self.turn)}, pause)"
            )
        return action


@cache
def _action_sets() -> dict[str, dict[str, list[float]]]:
    text = resources.files("common").joinpath("data/action_sets.toml").read_text("utf-8")
    return tomllib.loads(text)


def action_set_names() -> tuple[str, ...]:
    return tuple(sorted(_action_sets()))


@cache
def action_set(name: str) -> ActionSet:
    """A named action set of `common/data/action_sets.toml` ("paper", "semaforr-2021")."""
    tables = _action_sets()
    if name not in tables:
        raise KeyError(f"no action set {name!r}; known: {', '.join(sorted(tables))}")
    entry = tables[name]
    return ActionSet(name, tuple(entry["forward"]), tuple(entry["turn"]))

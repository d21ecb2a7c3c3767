"""Target sets made of other target sets: `NAME=SET,SET:N,...`.

Each part is a set's kept targets, or with `:N` its first N; the parts follow one another in
the order given. The paper's 230 destinations on hunter-10, for instance, are
`paper230=target40test-1,target40test-2,target40test-3,target40test-4,target40test-5,all:30`.
A composed set may use sets composed before it.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

_NAME = re.compile(r"[A-Za-z0-9_.\-/]+")

Targets = list[tuple[float, float]]


class ComposeError(ValueError):
    """A set definition that cannot be used, naming the definition and the part at fault."""


@dataclass(frozen=True)
class SetPart:
    name: str
    first: int | None = None

    def __str__(self) -> str:
        return self.name if self.first is None else f"{self.name}:{self.first}"


@dataclass(frozen=True)
class ComposedSet:
    name: str
    parts: tuple[SetPart, ...]

    def __str__(self) -> str:
        return f"{self.name}={','.join(str(p) for p in self.parts)}"


def parse_composed_set(text: str) -> ComposedSet:
    """`NAME=SET[:N],SET[:N],...`."""
    name, sep, body = text.partition("=")
    name = name.strip()
    if not sep or not _NAME.fullmatch(name):
        raise ComposeError(
            f"--set {text!r}: expected NAME=SET,SET:N,... with a NAME of letters, digits "
            "and _ . - /"
        )
    parts = []
    for word in body.split(","):
        set_name, colon, count = word.strip().partition(":")
        if not _NAME.fullmatch(set_name):
            raise ComposeError(f"--set {name}: {word.strip()!r} is not SET or SET:N")
        first = None
        if colon:
            if not count.isdigit() or int(count) < 1:
                raise ComposeError(
                    f"--set {name}: in {word.strip()!r}, N must be a whole number of at least 1"
                )
            first = int(count)
        parts.append(SetPart(set_name, first))
    return ComposedSet(name, tuple(parts))


def compose_sets(
    sets: Mapping[str, Targets], composed: Sequence[ComposedSet]
) -> dict[str, Targets]:
    """The composed sets, in the order given, from `sets` and the ones composed before."""
    known: dict[str, Targets] = dict(sets)
    out: dict[str, Targets] = {}
    for definition in composed:
        if definition.name in known:
            raise ComposeError(f"--set {definition.name}: a target set of that name exists")
        targets: Targets = []
        for part in definition.parts:
            if part.name not in known:
                names = ", ".join(sorted(known)) or "none"
                raise ComposeError(
                    f"--set {definition.name}: unknown target set {part.name!r} "
                    f"(the sets are: {names})"
                )
            source = known[part.name]
            if part.first is not None and part.first > len(source):
                raise ComposeError(
                    f"--set {definition.name}: {part} asks for {part.first} targets, "
                    f"but {part.name} keeps {len(source)}"
                )
            targets.extend(source if part.first is None else source[: part.first])
        known[definition.name] = out[definition.name] = targets
    return out

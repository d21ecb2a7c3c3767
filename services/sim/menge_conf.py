"""SemaFORR's `.conf` files beside a Menge scene: `dimensions.conf` and target lists.

Both are lines of numbers; blank lines and lines starting with `#` are comments. A target
list is a file whose every data line starts with two numbers `x y`. A `.conf` file whose
first data line does not is some other kind of file and is skipped; one whose first data
line does but a later one does not is a broken target list, and an error.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from services.sim.menge_text import MengeError, decimal

DIMENSIONS = "dimensions.conf"


@dataclass(frozen=True)
class Dimensions:
    """The floor's extent: x from 0 to `width`, y from 0 to `height`."""

    width: float
    height: float


@dataclass(frozen=True)
class TargetLine:
    x: float
    y: float
    line: int


@dataclass(frozen=True)
class TargetFile:
    path: str
    targets: tuple[TargetLine, ...]


@dataclass(frozen=True)
class NotTargets:
    """A `.conf` file that is not a target list, and why."""

    path: str
    reason: str


def _data_lines(text: str) -> Iterator[tuple[int, str]]:
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            yield number, stripped


def _leading_pair(line: str) -> tuple[float, float] | None:
    words = line.split()
    if len(words) < 2:
        return None
    x, y = decimal(words[0]), decimal(words[1])
    return None if x is None or y is None else (x, y)


def parse_dimensions(text: str, path: str = DIMENSIONS) -> Dimensions:
    """The first data line, `width height granularity` (the granularity is not kept)."""
    for number, line in _data_lines(text):
        pair = _leading_pair(line)
        if pair is None or not (pair[0] > 0 and pair[1] > 0):
            raise MengeError(
                f"{path} line {number}: {line!r} is not `width height granularity` "
                "with a positive width and height in metres"
            )
        return Dimensions(*pair)
    raise MengeError(f"{path}: no data line; it should hold `width height granularity`")


def parse_conf(path: str, text: str) -> TargetFile | NotTargets:
    """A target list, or the reason this `.conf` file is not one."""
    targets: list[TargetLine] = []
    for number, line in _data_lines(text):
        pair = _leading_pair(line)
        if pair is None and not targets:
            shown = line if len(line) <= 40 else line[:37] + "..."
            return NotTargets(path, f"line {number} ({shown!r}) does not start with `x y`")
        if pair is None:
            first = targets[0].line
            raise MengeError(
                f"{path} line {number}: {line!r} is not `x y` (two numbers); the file reads "
                f"as a target list, since line {first} is one"
            )
        targets.append(TargetLine(pair[0], pair[1], number))
    if not targets:
        return NotTargets(path, "no data lines")
    return TargetFile(path, tuple(targets))


def target_set_name(path: str) -> str:
    """`target40test-1.conf` -> `target40test-1`, `sub/t.conf` -> `sub/t`; `target.conf` is
    SemaFORR's list of all targets, called `all`."""
    return "all" if path == "target.conf" else path.removesuffix(".conf")

"""The project's data files (phrase tables, thresholds, scenes): TOML decoded into a typed
Struct, so that a file with a wrong key or value fails the same way wherever it is read, with
a message naming the file and the key at fault."""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import TypeVar

import msgspec

T = TypeVar("T")


def decode_toml(text: str, into: type[T], name: str) -> T:
    """`text` decoded into `into`; ValueError "NAME: ..." naming the key at fault (or the
    line, if the text is no TOML)."""
    try:
        return msgspec.convert(tomllib.loads(text), into)
    except (tomllib.TOMLDecodeError, msgspec.ValidationError) as e:
        raise ValueError(f"{name}: {e}") from None


def shipped_toml(package: str, name: str, into: type[T]) -> T:
    """The data file `name` shipped in `package`, decoded into `into`."""
    text = resources.files(package).joinpath(name).read_text("utf-8")
    return decode_toml(text, into, name)

"""Data files: a wrong key, a wrong value or text that is no TOML fails naming the file and
what is wrong; a shipped file decodes into its Struct."""

from __future__ import annotations

import msgspec
import pytest

from common.data_files import decode_toml, shipped_toml
from services.sim.people.params import PeopleParams


class Limits(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    turns: int
    seconds: float


def test_a_good_file_decodes_into_its_struct() -> None:
    assert decode_toml("turns = 3\nseconds = 1.5\n", Limits, "limits.toml") == Limits(3, 1.5)


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ("turns = 3\nseconds = 1.5\nturn = 2\n", "turn"),
        ("turns = 'three'\nseconds = 1.5\n", "turns"),
        ("turns = 3\n", "seconds"),
        ("turns = = 3\n", "line 1"),
    ],
)
def test_a_bad_file_is_named_with_what_is_wrong(text: str, named: str) -> None:
    with pytest.raises(ValueError, match=r"^limits\.toml: ") as raised:
        decode_toml(text, Limits, "limits.toml")
    assert named in str(raised.value)


def test_a_shipped_file_is_read_from_its_package() -> None:
    assert isinstance(
        shipped_toml("services.sim.people", "people.toml", PeopleParams), PeopleParams
    )

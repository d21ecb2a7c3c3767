"""Composed target sets: `NAME=SET,SET:N,...`."""

from __future__ import annotations

import pytest

from services.sim.target_compose import (
    ComposeError,
    SetPart,
    compose_sets,
    parse_composed_set,
)

SETS = {"a": [(1.0, 1.0), (2.0, 2.0)], "b": [(3.0, 3.0), (4.0, 4.0), (5.0, 5.0)]}


def test_parts_follow_one_another() -> None:
    first = parse_composed_set("ab=a,b:2")
    assert first.parts == (SetPart("a"), SetPart("b", 2))
    assert str(first) == "ab=a,b:2"
    second = parse_composed_set("again = ab:3 , a:1")
    made = compose_sets(SETS, [first, second])
    assert made == {
        "ab": [(1, 1), (2, 2), (3, 3), (4, 4)],
        "again": [(1, 1), (2, 2), (3, 3), (1, 1)],
    }


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("nameonly", r"expected NAME=SET,SET:N"),
        ("=a", r"expected NAME=SET"),
        ("bad name=a", r"expected NAME=SET"),
        ("x=", r"--set x: '' is not SET or SET:N"),
        ("x=a,,b", r"--set x: '' is not SET or SET:N"),
        ("x=a:0", r"--set x: in 'a:0', N must be a whole number of at least 1"),
        ("x=a:-1", r"N must be a whole number"),
        ("x=a:two", r"N must be a whole number"),
    ],
)
def test_bad_definitions_name_the_part(text: str, message: str) -> None:
    with pytest.raises(ComposeError, match=message):
        parse_composed_set(text)


def test_unknown_sets_and_short_sets_are_refused() -> None:
    with pytest.raises(ComposeError, match=r"unknown target set 'c' \(the sets are: a, b\)"):
        compose_sets(SETS, [parse_composed_set("x=a,c")])
    with pytest.raises(ComposeError, match=r"b:4 asks for 4 targets, but b keeps 3"):
        compose_sets(SETS, [parse_composed_set("x=b:4")])
    with pytest.raises(ComposeError, match=r"--set a: a target set of that name exists"):
        compose_sets(SETS, [parse_composed_set("a=b")])

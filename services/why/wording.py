"""Small wording helpers: joining clauses into a list, the original's list defect."""

from __future__ import annotations


def join_list(items: list[str], serial_comma: bool) -> str:
    """ "a", "a and b", "a, b and c" (or "a, b, and c" with the serial comma)."""
    if len(items) <= 2:
        return " and ".join(items)
    last = ", and " if serial_comma else " and "
    return ", ".join(items[:-1]) + last + items[-1]


def join_list_dropping_second_to_last(items: list[str]) -> str:
    """The original's join of three or more mild opposers: the second-to-last item is lost
    and the last is written twice ("c1, c3 and c3"), docs/why.md §5."""
    if len(items) < 3:
        return join_list(items, serial_comma=False)
    return "".join(item + ", " for item in items[:-2]) + items[-1] + " and " + items[-1]

"""Doors: arcs of a region's circle that generalise its exits (docs/semaforr.md §5.5)."""

from __future__ import annotations

import itertools
import math

from common.records import Door, Region

TAU = 2 * math.pi


def door_threshold(n: int, a: float, b: float) -> float:
    """eps_door(n) = a - b / (1 + 2 pi / n): 1.036 rad for 2 exits, toward 0.05 for many."""
    return a - b / (1 + TAU / n)


def exit_angle(region: Region, index: int) -> float:
    e = region.exits[index]
    return math.atan2(e.y - region.y, e.x - region.x) % TAU


def learn_doors(regions: list[Region], a: float, b: float) -> None:
    """Rebuild every region's doors from its exits."""
    for region in regions:
        region.doors = _doors(region, a, b)


def _doors(region: Region, a: float, b: float) -> list[Door]:
    n = len(region.exits)
    if n < 2:
        return []
    order = sorted(range(n), key=lambda i: exit_angle(region, i))
    angle = {i: exit_angle(region, i) for i in order}
    eps = door_threshold(n, a, b)
    doors: list[list[int]] = []  # [start, end or -1, strength]
    current = [order[0], -1, 1]
    for previous, nxt in itertools.pairwise(order):
        if angle[nxt] - angle[previous] < eps:
            current[1] = nxt
            current[2] += 1
        else:
            if current[1] != -1:
                doors.append(current)
            current = [nxt, -1, 1]
    if current[1] != -1:
        doors.append(current)
    elif TAU - (angle[current[0]] - angle[order[0]]) < eps and current[0] != order[0]:
        doors.append([current[0], order[0], 2])  # a lone last exit wraps round to the first
    if len(doors) >= 2:
        first, last = doors[0], doors[-1]
        if last[1] == first[0] or TAU - (angle[last[1]] - angle[first[0]]) < eps:
            first[0] = last[0]
            first[2] += last[2]
            doors.pop()
    return [Door(s, e, k) for s, e, k in doors]

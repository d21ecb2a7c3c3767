"""The skeleton: a graph with a node per region and an edge wherever an exit joins two."""

from __future__ import annotations

from common.records import Region


def learn_skeleton(regions: list[Region]) -> list[tuple[int, int]]:
    edges = {
        (min(i, e.to), max(i, e.to)) for i, r in enumerate(regions) for e in r.exits if e.to != i
    }
    return sorted(edges)


def neighbours(skeleton: list[tuple[int, int]], count: int) -> list[list[int]]:
    """nbrs(R) for every region index."""
    out: list[list[int]] = [[] for _ in range(count)]
    for a, b in skeleton:
        if a < count and b < count:
            out[a].append(b)
            out[b].append(a)
    return out

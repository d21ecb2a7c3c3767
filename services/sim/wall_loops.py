"""Closed wall loops, and which side of them a point lies on.

Maps traced from floor-plan images draw a thick wall as its outline: segments whose ends
meet, closing into a loop. The inside of such a loop is solid. A loop here is a connected
group of segments (joined where their end points are equal) in which every end point is
shared by an even number of segments: exactly the groups for which "inside" is well
defined, because a ray from any point crosses them an odd number of times or an even
number of times whatever its direction. Open walls (a line with a door gap) have no
inside and belong to no loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

#: Points x segments handled at once when counting crossings (bounds memory at ~64 MB).
_CHUNK_CELLS = 4_000_000


@dataclass(frozen=True)
class WallLoops:
    """The segments on closed loops, grouped loop by loop."""

    #: Indices into the walls, loop after loop, each loop's in file order.
    segments: npt.NDArray[np.intp]
    #: Where each loop starts in `segments`.
    starts: npt.NDArray[np.intp]

    @property
    def count(self) -> int:
        return len(self.starts)


def closed_loops(walls: npt.NDArray[np.float64]) -> WallLoops:
    """The closed loops among the walls, in the order of their first segment."""
    n = len(walls)
    if n == 0:
        return WallLoops(np.zeros(0, np.intp), np.zeros(0, np.intp))
    ends = np.concatenate([walls[:, :2], walls[:, 2:]])
    points, node = np.unique(ends, axis=0, return_inverse=True)
    node = node.reshape(-1)
    degree = np.bincount(node, minlength=len(points))
    # Segments and end points as one graph: segment i is vertex i, point k vertex n + k.
    rows = np.concatenate([np.arange(n), np.arange(n)])
    graph = coo_matrix((np.ones(2 * n), (rows, n + node)), shape=(n + len(points),) * 2)
    _, label = connected_components(graph, directed=False)
    odd = np.zeros(label.max() + 1, dtype=bool)
    np.logical_or.at(odd, label[n:], degree % 2 == 1)
    segment_label = label[:n]
    on_loop = ~odd[segment_label]
    loop_segments = np.flatnonzero(on_loop)
    # Group loop by loop, loops ordered by their first segment, segments kept in order.
    first: dict[int, int] = {}
    for i in loop_segments:
        first.setdefault(int(segment_label[i]), int(i))
    rank = {lab: r for r, lab in enumerate(sorted(first, key=first.__getitem__))}
    order = np.array([rank[int(segment_label[i])] for i in loop_segments], dtype=np.intp)
    by_loop = loop_segments[np.argsort(order, kind="stable")]
    counts = np.bincount(order, minlength=len(rank))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
    return WallLoops(by_loop.astype(np.intp), starts)


def _crossings(
    points: npt.NDArray[np.float64], walls: npt.NDArray[np.float64]
) -> npt.NDArray[np.bool_]:
    """(points, walls): does the ray from the point towards +x cross the wall? Half-open in
    y, so a ray through a shared end point counts it once."""
    px, py = points[:, :1], points[:, 1:]
    x1, y1, x2, y2 = walls[:, 0], walls[:, 1], walls[:, 2], walls[:, 3]
    spans = (y1 > py) != (y2 > py)
    dy = np.where(y2 == y1, 1.0, y2 - y1)
    x_at = x1 + (py - y1) * (x2 - x1) / dy
    return np.asarray(spans & (x_at > px))


def _chunks(points: npt.NDArray[np.float64], width: int) -> list[slice]:
    step = max(1, _CHUNK_CELLS // max(width, 1))
    return [slice(i, i + step) for i in range(0, len(points), step)]


def inside_parity(
    points: npt.NDArray[np.float64], walls: npt.NDArray[np.float64], loops: WallLoops
) -> npt.NDArray[np.bool_]:
    """Per point: does a ray from it cross the loops' segments, all together, an odd
    number of times? Two points with the same parity lie on the same side of the loops
    taken as one even-odd region."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    segs = walls[loops.segments]
    out = np.zeros(len(points), dtype=bool)
    for part in _chunks(points, len(segs)):
        out[part] = _crossings(points[part], segs).sum(axis=1) % 2 == 1
    return out


def loop_sides(
    points: npt.NDArray[np.float64], walls: npt.NDArray[np.float64], loops: WallLoops
) -> npt.NDArray[np.bool_]:
    """(points, loops): is the point inside the loop?"""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    out = np.zeros((len(points), loops.count), dtype=bool)
    if loops.count == 0:
        return out
    segs = walls[loops.segments]
    for part in _chunks(points, len(segs)):
        crossed = _crossings(points[part], segs).astype(np.int32)
        out[part] = np.add.reduceat(crossed, loops.starts, axis=1) % 2 == 1
    return out

"""Grid searches and straight-line tests, compiled with numba.

`astar` is 8-connected A* over a per-cell cost (metres count `cost` each; a negative cost
is an obstacle), with the octile heuristic scaled by the least cost, so that it stays
admissible and every path it returns is optimal. Diagonal steps may not cut a blocked
corner. The heap and the per-cell bookkeeping are written out in the one function: a call
per node into another compiled function costs more than the node itself.

On a large grid `Searcher` searches coarse to fine (as hierarchical planners do): the grid
pooled into blocks of `COARSE` x `COARSE` cells (a block passable where any of its cells is,
at the least cost among them: optimistic, so no way is ever missed), A* over the blocks,
then A* over the cells only within `BAND` blocks of the block path. Where the blocks connect
but their cells do not (a trap the band cannot leave), the whole grid is searched with every
block's cost to the goal as the heuristic, so that only the trap is explored; a coarse search
that finds no way proves there is none. The work grows with the length of the way, not with
the floor's area.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
CostArray = npt.NDArray[np.float32]

SQRT2 = math.sqrt(2.0)
#: Cells per side of a coarse block.
COARSE = 4
#: Grids with fewer cells than this are searched at once, without the coarse pass.
COARSE_FROM = 40_000
#: The fine search keeps within this many blocks of the block path.
BAND = 2
#: Blocks closed (and the blocks searched again) when the cells do not connect, at most.
REPAIRS = 4
#: How far (in blocks) a block's cost to the goal may overstate a cell's: a guided search
#: counts this much less.
SLACK = 2 * SQRT2


@numba.njit(cache=True, nogil=True, inline="always")
def _meet(
    open_x: npt.NDArray[np.uint8],
    open_y: npt.NDArray[np.uint8],
    nx: int,
    x: int,
    y: int,
    dx: int,
    dy: int,
) -> bool:
    """Whether the cells of block (x, y) meet those of block (x + dx, y + dy)."""
    b = y * nx + x
    if dy == 0:
        return bool(open_x[b if dx > 0 else b - 1] != 0)
    if dx == 0:
        return bool(open_y[b if dy > 0 else b - nx] != 0)
    side = b + dx  # by the block beside it in x, then in y
    if open_x[b if dx > 0 else b - 1] and open_y[side if dy > 0 else side - nx]:
        return True
    side = b + dy * nx
    return bool(open_y[b if dy > 0 else b - nx] and open_x[side if dx > 0 else side - 1])


@numba.njit(cache=True, nogil=True)
def _astar(
    base: CostArray,
    mult: CostArray,
    nx: int,
    ny: int,
    start: int,
    goal: int,
    cell: float,
    least: float,
    g: FloatArray,
    parent: IntArray,
    stamp: npt.NDArray[np.int32],
    done: npt.NDArray[np.int32],
    gen: int,
    allowed: npt.NDArray[np.int32],
    bnx: int,
    factor: int,
    agen: int,
    to_go: FloatArray,
    to_go_stamp: npt.NDArray[np.int32],
    to_go_gen: int,
    slack: float,
    prune: bool,
    open_x: npt.NDArray[np.uint8],
    open_y: npt.NDArray[np.uint8],
) -> tuple[IntArray, float, int]:
    """The search itself over reused buffers: a cell's g and parent are valid when its
    stamp is `gen`, and it is closed when its `done` is `gen`. The cost of a cell is
    base x mult (mult empty: base alone); base < 0 is an obstacle. With `allowed` (per
    block of `factor` cells, `bnx` blocks a row), only cells whose block is marked `agen`
    are entered. With `to_go` (per block, valid where its stamp is `to_go_gen`: the blocks'
    cost to the goal), the heuristic is the larger of the octile one and that cost less
    `slack`; with `prune`, a block without a valid cost (the goal cannot be reached from
    it) is not entered. With `open_x`/`open_y` (a coarse grid's: whether a block's cells
    meet those of the block east of it / north of it), a step between blocks needs their
    cells to meet (a diagonal one, by one of the two blocks beside it). A `goal` below 0
    searches everything reachable (a Dijkstra with `least` 0): g holds every cost."""
    scaled = mult.shape[0] > 0
    masked = allowed.shape[0] > 0
    guided = to_go.shape[0] > 0
    walled = open_x.shape[0] > 0
    if goal < 0:
        goal = start  # no cell is the goal: its test below never stops the search
        everything = True
    else:
        everything = False
    cap = 1024
    heap_f = np.empty(cap)
    heap_h = np.empty(cap)
    heap_c = np.empty(cap, dtype=np.int64)
    size = 0
    gx = goal % nx
    gy = goal // nx
    diag = SQRT2 - 1.0
    if base[start] < 0 or base[goal] < 0:
        return np.zeros(0, dtype=np.int64), np.inf, 0
    g[start] = 0.0
    stamp[start] = gen
    parent[start] = -1
    # push start
    sx = start % nx
    sy = start // nx
    ddx = abs(sx - gx)
    ddy = abs(sy - gy)
    h0 = cell * least * (max(ddx, ddy) + diag * min(ddx, ddy))
    heap_f[0] = h0
    heap_h[0] = h0
    heap_c[0] = start
    size = 1
    expanded = 0
    while size > 0:
        # pop the least f (ties: the least h, i.e. the deepest node)
        node = heap_c[0]
        size -= 1
        if size > 0:
            lf = heap_f[size]
            lh = heap_h[size]
            lc = heap_c[size]
            i = 0
            while True:
                left = 2 * i + 1
                if left >= size:
                    break
                best = left
                right = left + 1
                if right < size and (
                    heap_f[right] < heap_f[left]
                    or (heap_f[right] == heap_f[left] and heap_h[right] < heap_h[left])
                ):
                    best = right
                if heap_f[best] < lf or (heap_f[best] == lf and heap_h[best] < lh):
                    heap_f[i] = heap_f[best]
                    heap_h[i] = heap_h[best]
                    heap_c[i] = heap_c[best]
                    i = best
                else:
                    break
            heap_f[i] = lf
            heap_h[i] = lh
            heap_c[i] = lc
        if done[node] == gen:
            continue
        done[node] = gen
        expanded += 1
        if node == goal and not everything:
            break
        x = node % nx
        y = node // nx
        here = base[node] * mult[node] if scaled else base[node]
        here_g = g[node]
        for k in range(8):
            if k == 0:
                dx, dy = 1, 0
            elif k == 1:
                dx, dy = -1, 0
            elif k == 2:
                dx, dy = 0, 1
            elif k == 3:
                dx, dy = 0, -1
            elif k == 4:
                dx, dy = 1, 1
            elif k == 5:
                dx, dy = 1, -1
            elif k == 6:
                dx, dy = -1, 1
            else:
                dx, dy = -1, -1
            x2 = x + dx
            y2 = y + dy
            if x2 < 0 or x2 >= nx or y2 < 0 or y2 >= ny:
                continue
            nb = y2 * nx + x2
            if done[nb] == gen:
                continue
            there = base[nb]
            if there < 0:
                continue
            if masked and allowed[(y2 // factor) * bnx + x2 // factor] != agen:
                continue
            if prune and to_go_stamp[(y2 // factor) * bnx + x2 // factor] != to_go_gen:
                continue  # no way to the goal from that block
            if scaled:
                there *= mult[nb]
            step = cell
            if dx != 0 and dy != 0:
                if base[y * nx + x2] < 0 or base[y2 * nx + x] < 0:
                    continue  # no cutting past a blocked corner
                step = cell * SQRT2
            if walled and not _meet(open_x, open_y, nx, x, y, dx, dy):
                continue  # the blocks touch, their cells do not
            cand = here_g + step * 0.5 * (here + there)
            if stamp[nb] != gen or cand < g[nb]:
                stamp[nb] = gen
                g[nb] = cand
                parent[nb] = node
                ddx = abs(x2 - gx)
                ddy = abs(y2 - gy)
                h = cell * least * (max(ddx, ddy) + diag * min(ddx, ddy))
                if guided:
                    b = (y2 // factor) * bnx + x2 // factor
                    if to_go_stamp[b] == to_go_gen:
                        coarse = least * (to_go[b] - slack)
                        if coarse > h:
                            h = coarse
                f = cand + h
                if size == cap:
                    cap *= 2
                    nf = np.empty(cap)
                    nh = np.empty(cap)
                    nc = np.empty(cap, dtype=np.int64)
                    nf[:size] = heap_f[:size]
                    nh[:size] = heap_h[:size]
                    nc[:size] = heap_c[:size]
                    heap_f = nf
                    heap_h = nh
                    heap_c = nc
                i = size
                size += 1
                while i > 0:
                    up = (i - 1) // 2
                    if heap_f[up] > f or (heap_f[up] == f and heap_h[up] > h):
                        heap_f[i] = heap_f[up]
                        heap_h[i] = heap_h[up]
                        heap_c[i] = heap_c[up]
                        i = up
                    else:
                        break
                heap_f[i] = f
                heap_h[i] = h
                heap_c[i] = nb
    if everything or done[goal] != gen:
        return np.zeros(0, dtype=np.int64), np.inf, expanded
    length = 0
    node = goal
    while node != -1:
        length += 1
        node = parent[node]
    path = np.empty(length, dtype=np.int64)
    node = goal
    for i in range(length - 1, -1, -1):
        path[i] = node
        node = parent[node]
    return path, g[goal], expanded


@numba.njit(cache=True, nogil=True)
def pool_min(cost: CostArray, nx: int, ny: int, factor: int, bnx: int, bny: int) -> CostArray:
    """Blocks of factor x factor cells: the least cost of a block's passable cells, or -1
    where none is passable."""
    out = np.full(bnx * bny, np.inf, dtype=np.float32)
    for j in range(ny):
        row = (j // factor) * bnx
        at = j * nx
        for bx in range(bnx):
            least = out[row + bx]
            for i in range(bx * factor, min((bx + 1) * factor, nx)):
                v = cost[at + i]
                if 0 <= v < least:
                    least = v
            out[row + bx] = least
    for b in range(bnx * bny):
        if out[b] == np.inf:
            out[b] = -1.0
    return out


@numba.njit(cache=True, nogil=True)
def block_edges(
    cost: CostArray, nx: int, ny: int, factor: int, bnx: int, bny: int
) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
    """Whether each block's passable cells meet (side by side) those of the block east of
    it, and of the block north of it."""
    open_x = np.zeros(bnx * bny, dtype=np.uint8)
    open_y = np.zeros(bnx * bny, dtype=np.uint8)
    for by in range(bny):
        for bx in range(bnx):
            b = by * bnx + bx
            x = (bx + 1) * factor - 1  # the block's last column, beside the next block's first
            if bx + 1 < bnx and x + 1 < nx:
                for j in range(by * factor, min((by + 1) * factor, ny)):
                    if cost[j * nx + x] >= 0 and cost[j * nx + x + 1] >= 0:
                        open_x[b] = 1
                        break
            y = (by + 1) * factor - 1
            if by + 1 < bny and y + 1 < ny:
                for i in range(bx * factor, min((bx + 1) * factor, nx)):
                    if cost[y * nx + i] >= 0 and cost[(y + 1) * nx + i] >= 0:
                        open_y[b] = 1
                        break
    return open_x, open_y


@numba.njit(cache=True, nogil=True)
def _mark_band(
    blocks: IntArray, bnx: int, bny: int, radius: int, allowed: npt.NDArray[np.int32], agen: int
) -> None:
    for k in range(blocks.shape[0]):
        bx = blocks[k] % bnx
        by = blocks[k] // bnx
        for j in range(max(by - radius, 0), min(by + radius + 1, bny)):
            for i in range(max(bx - radius, 0), min(bx + radius + 1, bnx)):
                allowed[j * bnx + i] = agen


@numba.njit(cache=True, nogil=True)
def _first_unreached(
    path: IntArray,
    done: npt.NDArray[np.int32],
    gen: int,
    nx: int,
    ny: int,
    factor: int,
    bnx: int,
) -> int:
    """The index along a block path of the first block none of whose cells a search closed
    (-1: it reached every block)."""
    for k in range(path.shape[0]):
        bx = path[k] % bnx
        by = path[k] // bnx
        reached = False
        for j in range(by * factor, min((by + 1) * factor, ny)):
            for i in range(bx * factor, min((bx + 1) * factor, nx)):
                if done[j * nx + i] == gen:
                    reached = True
        if not reached:
            return k
    return -1


class _Buffers:
    """Per-cell bookkeeping of one grid size, reused search after search (a search then
    costs what it expands, not the clearing of a million cells)."""

    def __init__(self) -> None:
        self.size = -1
        self.gen = 0

    def next(self, n: int) -> None:
        if n != self.size or self.gen >= 2**31 - 2:
            self.g = np.empty(n)
            self.parent = np.empty(n, dtype=np.int64)
            self.stamp = np.zeros(n, dtype=np.int32)
            self.done = np.zeros(n, dtype=np.int32)
            self.size, self.gen = n, 0
        self.gen += 1


_NO_MASK = np.zeros(0, dtype=np.int32)
_NO_FLOAT = np.zeros(0, dtype=np.float32)
_NO_DOUBLE = np.zeros(0, dtype=np.float64)
_NO_BYTES = np.zeros(0, dtype=np.uint8)


class Searcher:
    """A* with its buffers kept between searches on grids of one size, coarse to fine on
    large grids. A `base` handed in must not change after its first search: its pooled
    blocks are kept for the searches that follow (the planners of one plan share it)."""

    def __init__(self, coarse_from: int = COARSE_FROM) -> None:
        self.coarse_from = coarse_from
        self._fine = _Buffers()
        self._coarse = _Buffers()
        self._allowed = np.zeros(0, dtype=np.int32)
        self._agen = 0
        self._pooled_base: tuple[CostArray, CostArray] | None = None
        self._edges = (_NO_BYTES, _NO_BYTES)
        #: Pooled multipliers (at most a few: one model revision's fields), by identity.
        self._pooled_mult: dict[int, tuple[CostArray, CostArray]] = {}

    def search(
        self,
        base: CostArray,
        nx: int,
        ny: int,
        start: int,
        goal: int,
        cell: float,
        mult: CostArray | None = None,
        weight: float = 1.0,
    ) -> tuple[IntArray, float, int]:
        """(cells from start to goal, cost, nodes expanded); no cells when there is no way.
        Every cell costs base (x mult) >= 1 per metre, so with `weight` 1 the octile
        heuristic is admissible (without the coarse pass the path is the optimum; with it,
        the best within the band, or within the blocks' slack of the optimum); a larger
        weight searches less and may return a path up to `weight` times that."""
        scale = _NO_FLOAT if mult is None else mult
        if nx * ny < self.coarse_from:
            return self._fine_search(base, scale, nx, ny, start, goal, cell, weight)
        factor = COARSE
        bnx, bny = -(-nx // factor), -(-ny // factor)
        blocks = self._blocks(base, mult, nx, ny, factor, bnx, bny)
        sb = (start // nx // factor) * bnx + (start % nx) // factor
        gb = (goal // nx // factor) * bnx + (goal % nx) // factor
        if base[start] < 0 or base[goal] < 0:
            return np.zeros(0, dtype=np.int64), np.inf, 0
        # From the goal back to the start: the blocks it closes know their cost to the goal,
        # the fine search's heuristic within the band.
        path, _, expanded = self._coarse_search(blocks, bnx, bny, gb, sb, cell * factor, weight)
        if len(path) == 0:  # optimistic blocks: no way between them, none between the cells
            return path, np.inf, int(expanded)
        path = path[::-1].copy()
        if self._allowed.shape[0] != bnx * bny or self._agen >= 2**31 - 2:
            self._allowed = np.zeros(bnx * bny, dtype=np.int32)
            self._agen = 0
        tried = blocks
        for _ in range(REPAIRS + 1):
            self._agen += 1
            _mark_band(path, bnx, bny, BAND, self._allowed, self._agen)
            band = (self._allowed, bnx, factor, self._agen)
            c = self._coarse
            guide = (c.g, c.done, c.gen, bnx, factor, SLACK * cell * factor)
            cells, cost, more = self._fine_search(
                base, scale, nx, ny, start, goal, cell, weight, band=band, guide=guide
            )
            expanded += more
            if len(cells):
                return cells, cost, int(expanded)
            # The block path runs where the cells do not connect (a block holding cells of
            # both sides of a thin obstacle): the first block of it the cells never reached
            # is closed, and the blocks searched again.
            f = self._fine
            k = _first_unreached(path, f.done, f.gen, nx, ny, factor, bnx)
            if k <= 0:
                break
            tried = tried.copy() if tried is blocks else tried
            tried[path[k]] = -1.0
            path, _, more = self._coarse_search(tried, bnx, bny, gb, sb, cell * factor, weight)
            expanded += more
            if len(path) == 0:
                break
            path = path[::-1].copy()
        # Still no way: every block's cost to the goal guides a search of the whole grid,
        # which then explores only the trap it fell into.
        _, _, more = self._coarse_search(blocks, bnx, bny, gb, -1, cell * factor, 0.0)
        c = self._coarse
        guide = (c.g, c.stamp, c.gen, bnx, factor, SLACK * cell * factor)
        cells, cost, last = self._fine_search(
            base, scale, nx, ny, start, goal, cell, weight, guide=guide, prune=True
        )
        return cells, cost, int(expanded + more + last)

    def _coarse_search(
        self, blocks: CostArray, bnx: int, bny: int, start: int, goal: int, size: float, w: float
    ) -> tuple[IntArray, float, int]:
        self._coarse.next(bnx * bny)
        c = self._coarse
        return _astar(
            blocks,
            _NO_FLOAT,
            bnx,
            bny,
            start,
            goal,
            size,
            w,
            c.g,
            c.parent,
            c.stamp,
            c.done,
            c.gen,
            _NO_MASK,
            0,
            1,
            0,
            _NO_DOUBLE,
            _NO_MASK,
            0,
            0.0,
            False,
            *self._edges,
        )

    def _fine_search(
        self,
        base: CostArray,
        scale: CostArray,
        nx: int,
        ny: int,
        start: int,
        goal: int,
        cell: float,
        weight: float,
        band: tuple[npt.NDArray[np.int32], int, int, int] | None = None,
        guide: tuple[FloatArray, npt.NDArray[np.int32], int, int, int, float] | None = None,
        prune: bool = False,
    ) -> tuple[IntArray, float, int]:
        self._fine.next(nx * ny)
        f = self._fine
        allowed, bnx, factor, agen = band if band is not None else (_NO_MASK, 0, 1, 0)
        to_go, to_go_stamp, to_go_gen, slack = _NO_DOUBLE, _NO_MASK, 0, 0.0
        if guide is not None:
            to_go, to_go_stamp, to_go_gen, bnx, factor, slack = guide
        return _astar(
            base,
            scale,
            nx,
            ny,
            start,
            goal,
            cell,
            weight,
            f.g,
            f.parent,
            f.stamp,
            f.done,
            f.gen,
            allowed,
            bnx,
            factor,
            agen,
            to_go,
            to_go_stamp,
            to_go_gen,
            slack,
            prune,
            _NO_BYTES,
            _NO_BYTES,
        )

    def _blocks(
        self,
        base: CostArray,
        mult: CostArray | None,
        nx: int,
        ny: int,
        factor: int,
        bnx: int,
        bny: int,
    ) -> CostArray:
        """The blocks' costs: pooled base (once per base) x pooled multiplier (once per
        field): the least of each is no more than the least of their product."""
        kept = self._pooled_base
        if kept is None or kept[0] is not base:
            kept = (base, pool_min(base, nx, ny, factor, bnx, bny))
            self._pooled_base = kept
            self._edges = block_edges(base, nx, ny, factor, bnx, bny)
        pooled = kept[1]
        if mult is None:
            return pooled
        entry = self._pooled_mult.get(id(mult))
        if entry is None or entry[0] is not mult or len(entry[1]) != bnx * bny:
            if len(self._pooled_mult) >= 8:
                self._pooled_mult.clear()
            entry = (mult, pool_min(mult, nx, ny, factor, bnx, bny))
            self._pooled_mult[id(mult)] = entry
        return np.where(pooled < 0, pooled, pooled * entry[1]).astype(np.float32)


def astar(
    cost: CostArray, nx: int, ny: int, start: int, goal: int, cell: float, least: float = 1.0
) -> tuple[IntArray, float, int]:
    """One exact search over every cell, without kept buffers (for a single problem)."""
    return Searcher(coarse_from=nx * ny + 1).search(cost, nx, ny, start, goal, cell, None, least)


@numba.njit(cache=True, nogil=True)
def segment_min(
    field: npt.NDArray[np.float32],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    ax: float,
    ay: float,
    bx: float,
    by: float,
    skip: float,
) -> float:
    """The least value of a per-cell field along the segment a-b, sampled every half cell
    from `skip` metres after a (outside the grid counts as +inf: never seen)."""
    length = math.hypot(bx - ax, by - ay)
    steps = math.ceil(length / (0.5 * cell)) + 1
    least = np.inf
    for k in range(steps):
        t = min(k * 0.5 * cell, length)
        if t < skip and t < length:
            continue
        f = t / length if length > 0 else 0.0
        x = ax + f * (bx - ax)
        y = ay + f * (by - ay)
        ix = math.floor((x - x0) / cell)
        iy = math.floor((y - y0) / cell)
        if 0 <= ix < nx and 0 <= iy < ny:
            v = field[iy * nx + ix]
            if v < least:
                least = v
    return least


@numba.njit(cache=True, nogil=True)
def path_integral(
    field: npt.NDArray[np.float32],
    mult: npt.NDArray[np.float32],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    xs: FloatArray,
    ys: FloatArray,
) -> float:
    """The integral of a per-cell cost along a polyline (|field| x mult x metres; mult
    empty: 1), sampled every half cell; cells outside the grid count as 1 (a blocked cell
    counts its magnitude)."""
    scaled = mult.shape[0] > 0
    total = 0.0
    for s in range(xs.shape[0] - 1):
        ax, ay, bx, by = xs[s], ys[s], xs[s + 1], ys[s + 1]
        length = math.hypot(bx - ax, by - ay)
        if length == 0:
            continue
        steps = max(1, math.ceil(length / (0.5 * cell)))
        piece = length / steps
        for k in range(steps):
            f = (k + 0.5) / steps
            x = ax + f * (bx - ax)
            y = ay + f * (by - ay)
            ix = math.floor((x - x0) / cell)
            iy = math.floor((y - y0) / cell)
            v = 1.0
            if 0 <= ix < nx and 0 <= iy < ny:
                v = abs(field[iy * nx + ix])
                if scaled:
                    v *= mult[iy * nx + ix]
            total += v * piece
    return total


@numba.njit(cache=True, nogil=True)
def shortcut(
    path: IntArray,
    dist: npt.NDArray[np.float32],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    wanted: float,
    patience: int,
) -> IntArray:
    """Indices into `path` of the points kept after line-of-sight shortening: from each
    kept point, the farthest later point reached by a straight segment whose clearance
    (the distance field) is at least `wanted`, or at least the least clearance of the
    path it replaces when that is lower (a doorway narrower than `wanted`). The search
    from a point gives up `patience` points after its last success, which bounds the
    work on long paths (a later point seen again past a pillar is rare)."""
    n = path.shape[0]
    keep = np.empty(n, dtype=np.int64)
    count = 0
    keep[0] = 0
    count = 1
    i = 0
    while i < n - 1:
        best = i + 1
        floor = dist[path[i + 1]]
        ax = x0 + (path[i] % nx + 0.5) * cell
        ay = y0 + (path[i] // nx + 0.5) * cell
        for j in range(i + 2, n):
            d = dist[path[j]]
            if d < floor:
                floor = d
            need = min(wanted, floor) - 1e-6
            bx = x0 + (path[j] % nx + 0.5) * cell
            by = y0 + (path[j] // nx + 0.5) * cell
            if segment_min(dist, nx, ny, x0, y0, cell, ax, ay, bx, by, 0.0) >= need:
                best = j
            elif j - best > patience:
                break
        keep[count] = best
        count += 1
        i = best
    return keep[:count]


@numba.njit(cache=True, nogil=True)
def segment_seen(
    observed: npt.NDArray[np.bool_],
    nx: int,
    ny: int,
    x0: float,
    y0: float,
    cell: float,
    ax: float,
    ay: float,
    bx: float,
    by: float,
) -> bool:
    """Whether every cell along the segment a-b (sampled every half cell) has been seen."""
    length = math.hypot(bx - ax, by - ay)
    steps = math.ceil(length / (0.5 * cell)) + 1
    for k in range(steps):
        f = min(k * 0.5 * cell, length) / length if length > 0 else 0.0
        ix = math.floor((ax + f * (bx - ax) - x0) / cell)
        iy = math.floor((ay + f * (by - ay) - y0) / cell)
        if not (0 <= ix < nx and 0 <= iy < ny) or not observed[iy * nx + ix]:
            return False
    return True

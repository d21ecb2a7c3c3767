"""Exit learning's shortcuts against the straightforward computation: the region each point
lies in found through a grid, the trace walked from entry to entry, crossings remembered
(the paper profile's decisions rest on them: the same exits exactly, not nearly)."""

from __future__ import annotations

import copy
import math

import numpy as np
import numpy.typing as npt
from hypothesis import given, settings
from hypothesis import strategies as st

from common.records import Region, RegionExit
from services.spatial_model.exits import Crossings, RegionGrid, crossing, learn_exits

_regions = st.lists(
    st.builds(
        Region,
        x=st.floats(-10.0, 10.0),
        y=st.floats(-10.0, 10.0),
        r=st.floats(0.05, 5.0),
    ),
    max_size=25,
)
_walks = st.lists(
    st.tuples(st.floats(-12.0, 12.0), st.floats(-12.0, 12.0), st.integers(0, 2**32 - 1)),
    min_size=1,
    max_size=4,
)


def _trace(x: float, y: float, seed: int) -> npt.NDArray[np.float64]:
    """A wandering path of up to 200 points from (x, y): in and out of regions, and along
    their edges."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(0.0, 0.4, (int(rng.integers(0, 200)), 2))
    return np.asarray(np.cumsum(steps, axis=0) + np.array([x, y]), dtype=np.float64)


def _members_one_by_one(regions: list[Region], trace: npt.NDArray[np.float64]) -> list[int]:
    """Every point against every region, in order."""
    out = []
    for p in trace:
        inside = [
            i
            for i, g in enumerate(regions)
            if np.hypot(np.array([p[0]]) - g.x, np.array([p[1]]) - g.y)[0] < g.r
        ]
        out.append(inside[0] if inside else -1)
    return out


def _add_exit(region: Region, point: tuple[float, float], to: int, merge: float) -> None:
    for e in region.exits:
        if e.to == to and math.hypot(e.x - point[0], e.y - point[1]) < merge:
            return
    region.exits.append(RegionExit(float(point[0]), float(point[1]), int(to)))


def _exits_point_by_point(regions: list[Region], traces: list[npt.NDArray[np.float64]]) -> None:
    """The exits walking every point of every trace (the spec's loop)."""
    for region in regions:
        region.exits = []
    for trace in traces:
        inside = _members_one_by_one(regions, trace)
        begin_found, start, b, current = False, -1, -1, -1
        for j, cur in enumerate(inside):
            previous, current = current, cur
            if cur == -1:
                continue
            if cur == previous or not begin_found:
                begin_found, start, b = True, cur, j
                continue
            if cur != start:
                xb = crossing(tuple(trace[b]), tuple(trace[b + 1]), regions[start])
                xc = crossing(tuple(trace[j - 1]), tuple(trace[j]), regions[cur])
                _add_exit(regions[start], xb, cur, 0.5)
                _add_exit(regions[cur], xc, start, 0.5)
                begin_found, start, b = True, cur, j


@settings(max_examples=80, deadline=None)
@given(_regions, _walks)
def test_members_finds_the_region_comparing_with_every_one_finds(
    regions: list[Region], walks: list[tuple[float, float, int]]
) -> None:
    for walk in walks:
        trace = _trace(*walk)
        assert RegionGrid(regions).members(trace).tolist() == _members_one_by_one(regions, trace)


def test_members_of_points_on_and_beside_a_boundary() -> None:
    region = Region(x=0.3, y=-0.7, r=1.0)
    on = np.array([(1.3, -0.7), (0.3, 0.3), (1.2999999, -0.7), (1.3000001, -0.7), (-2.0, 5.0)])
    assert RegionGrid([region]).members(on).tolist() == _members_one_by_one([region], on)
    assert RegionGrid([]).members(on).tolist() == [-1] * len(on)
    assert RegionGrid([region]).members(np.zeros((0, 2))).tolist() == []


@settings(max_examples=80, deadline=None)
@given(_regions, _walks)
def test_learned_exits_are_those_of_walking_every_point(
    regions: list[Region], walks: list[tuple[float, float, int]]
) -> None:
    traces = [_trace(*walk) for walk in walks]
    expected = copy.deepcopy(regions)
    _exits_point_by_point(expected, traces)
    crossings = Crossings()
    for _ in range(2):  # the second time from the crossings remembered
        learned = copy.deepcopy(regions)
        learn_exits(learned, traces, 0.5, crossings)
        assert [r.exits for r in learned] == [r.exits for r in expected]


def test_crossings_remembered_are_bounded_and_answer_as_crossing() -> None:
    crossings = Crossings(kept=3)
    region = Region(x=0.0, y=0.0, r=1.0, exits=[RegionExit(1.0, 0.0, 1)])
    for k in range(10):
        a, b = (0.1 * k, 0.0), (2.0, 0.5)
        assert crossings(a, b, region) == crossing(a, b, region)
        assert len(crossings._known) <= 3


def test_no_exit_joins_the_end_of_one_trace_to_the_start_of_the_next() -> None:
    a, b = Region(x=0.0, y=0.0, r=1.0), Region(x=5.0, y=0.0, r=1.0)
    regions = [a, b]
    learn_exits(regions, [np.array([(0.0, 0.0), (0.2, 0.0)]), np.array([(5.0, 0.0)])], 0.5)
    assert a.exits == [] and b.exits == []
    learn_exits(regions, [np.array([(0.0, 0.0), (2.5, 0.0), (5.0, 0.0)]), np.zeros((0, 2))], 0.5)
    assert [e.to for e in a.exits] == [1] and [e.to for e in b.exits] == [0]

"""How a crowd cell's counts are learned from its exposures: plain counts, discounted counts,
CUSUM change detection (counts that restart when the crowd moves) and Thompson sampling.

Each learner keeps, per cell, the people counted and the exposures, and per cell and
direction the people walking that way; the estimates are counts per exposure. All work
on every exposed cell at once (numpy).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from common.people import FLOW_DIRECTIONS
from services.spatial_model.crowd_params import CusumParams

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]


class Learner(Protocol):
    name: str
    counts: FloatArray
    exposures: FloatArray
    flows: FloatArray
    changes: IntArray

    def update(self, exposed: BoolArray, counts: FloatArray, flows: FloatArray) -> None:
        """One observation: which cells were exposed, the people seen in each (n,), and the
        people walking each way in each (n, 8)."""
        ...

    def density(self) -> FloatArray: ...

    def regrid(self, cells: int, moved: IntArray) -> None:
        """The grid grew to `cells` cells; old cell k is new cell `moved[k]`."""
        ...


def regridded(values: npt.NDArray[np.generic], cells: int, moved: IntArray) -> npt.NDArray[Any]:
    """Per-cell values (first axis: cells) on a grown grid: new cells hold zeros."""
    out = np.zeros((cells, *values.shape[1:]), dtype=values.dtype)
    out[moved] = values
    return out


def _rate(counts: FloatArray, exposures: FloatArray) -> FloatArray:
    return np.asarray(np.where(exposures > 0, counts / np.maximum(exposures, 1e-12), 0.0))


class Counts:
    """Plain counts: everything seen, weighed alike."""

    name = "counts"

    def __init__(self, cells: int) -> None:
        self.counts = np.zeros(cells)
        self.exposures = np.zeros(cells)
        self.flows = np.zeros((cells, FLOW_DIRECTIONS))
        self.changes = np.zeros(cells, dtype=np.int64)

    def update(self, exposed: BoolArray, counts: FloatArray, flows: FloatArray) -> None:
        self.counts[exposed] += counts[exposed]
        self.exposures[exposed] += 1.0
        self.flows[exposed] += flows[exposed]

    def density(self) -> FloatArray:
        return _rate(self.counts, self.exposures)

    def regrid(self, cells: int, moved: IntArray) -> None:
        self.counts = regridded(self.counts, cells, moved)
        self.exposures = regridded(self.exposures, cells, moved)
        self.flows = regridded(self.flows, cells, moved)
        self.changes = regridded(self.changes, cells, moved)


class Discounted(Counts):
    """Older observations weigh less: each exposure multiplies a cell's past by alpha."""

    name = "discount"

    def __init__(self, cells: int, alpha: float) -> None:
        super().__init__(cells)
        self.alpha = alpha

    def update(self, exposed: BoolArray, counts: FloatArray, flows: FloatArray) -> None:
        a = self.alpha
        self.counts[exposed] = a * self.counts[exposed] + counts[exposed]
        self.exposures[exposed] = a * self.exposures[exposed] + 1.0
        self.flows[exposed] = a * self.flows[exposed] + flows[exposed]


class Cusum(Counts):
    """Counts, and per cell a Poisson CUSUM for an increase and one for a decrease of the
    people seen per exposure. The rate so far is the model; an alarm means the crowd there
    changed, and the cell's counts restart from the observations since the change began
    (since its detector last stood at zero), so the model follows a crowd that moves."""

    name = "cusum"

    def __init__(self, cells: int, params: CusumParams) -> None:
        super().__init__(cells)
        self.p = params
        self.up = np.zeros(cells)
        self.down = np.zeros(cells)
        self._since: dict[str, tuple[FloatArray, FloatArray, FloatArray]] = {
            side: (np.zeros(cells), np.zeros(cells), np.zeros((cells, FLOW_DIRECTIONS)))
            for side in ("up", "down")
        }

    def regrid(self, cells: int, moved: IntArray) -> None:
        super().regrid(cells, moved)
        self.up = regridded(self.up, cells, moved)
        self.down = regridded(self.down, cells, moved)
        self._since = {
            side: tuple(regridded(a, cells, moved) for a in arrays)  # type: ignore[misc]
            for side, arrays in self._since.items()
        }

    def _step(
        self,
        side: str,
        stat: FloatArray,
        shift: float,
        exposed: BoolArray,
        x: FloatArray,
        flows: FloatArray,
        base: FloatArray,
    ) -> BoolArray:
        floor = self.p.rate_floor
        target = np.maximum(base + shift, floor)
        llr = x * np.log(target / base) - (target - base)
        stat[exposed] = np.maximum(0.0, stat[exposed] + llr[exposed])
        count, n, flow = self._since[side]
        restart = exposed & (stat == 0.0)
        going = exposed & ~restart
        count[restart], n[restart], flow[restart] = 0.0, 0.0, 0.0
        count[going] += x[going]
        n[going] += 1.0
        flow[going] += flows[going]
        threshold = self.p.increase_threshold if side == "up" else self.p.decrease_threshold
        return np.asarray(exposed & (stat > threshold))

    def update(self, exposed: BoolArray, counts: FloatArray, flows: FloatArray) -> None:
        base = np.maximum(_rate(self.counts, self.exposures), self.p.rate_floor)
        tested = exposed & (self.exposures > 0)  # a cell's first sight is its model, no change
        rose = self._step("up", self.up, self.p.increase, tested, counts, flows, base)
        fell = self._step("down", self.down, self.p.decrease, tested, counts, flows, base)
        super().update(exposed, counts, flows)
        for side, alarmed in (("up", rose), ("down", fell & ~rose)):
            if not alarmed.any():
                continue
            count, n, flow = self._since[side]
            self.counts[alarmed] = count[alarmed]
            self.exposures[alarmed] = n[alarmed]
            self.flows[alarmed] = flow[alarmed]
            self.changes[alarmed] += 1
        changed = rose | fell
        self.up[changed] = self.down[changed] = 0.0
        for count, n, flow in self._since.values():
            count[changed], n[changed], flow[changed] = 0.0, 0.0, 0.0


class Thompson(Counts):
    """Counts whose density is drawn, each time it is asked, from Gamma(count, 1 / exposures)
    (shape and rate at least 1): uncertain cells vary, so a planner over them explores."""

    name = "thompson"

    def __init__(self, cells: int, rng: np.random.Generator) -> None:
        super().__init__(cells)
        self.rng = rng

    def density(self) -> FloatArray:
        shape = np.maximum(self.counts, 1.0)
        rate = np.maximum(self.exposures, 1.0)
        return np.asarray(self.rng.gamma(shape, 1.0 / rate))

"""The crowd model, learned online from what the robot perceives: a grid over the floor of
density, risk and flow (8 directions), from the people detector's reports and the laser's
view. Nothing here sees the ground truth.

A cell is exposed by an observation when most of it lies in the laser's view (a lattice of
its points inside the scanned fan, short of where each beam ended: walls and people hide
what is behind them). Density is the people seen in a cell per exposure of it; flow, per
exposed cell, the people walking each of the 8 directions (pi/4 sectors centred on east,
north-east, ...) per exposure; risk, the people within 1 m of the robot counted in the
robot's cell, per visit of the robot to it. Observations are taken at most once a
simulated second, so that one person standing in view is not counted forty times.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from common.people import FLOW_DIRECTIONS, CrowdModel, PeopleSeen
from common.records import LaserGeometry, Pose
from services.spatial_model.crowd_learners import (
    Counts,
    Cusum,
    Discounted,
    Learner,
    Thompson,
    regridded,
)
from services.spatial_model.crowd_params import CrowdParams, crowd_params

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
LEARNERS = ("counts", "discount", "cusum", "thompson")


class CrowdGrid:
    """Cells of `cell` m over `bounds` (xmin, ymin, xmax, ymax)."""

    def __init__(self, bounds: tuple[float, float, float, float], cell: float) -> None:
        self.origin = (bounds[0], bounds[1])
        self.cell = cell
        self.width = max(1, math.ceil((bounds[2] - bounds[0]) / cell))
        self.height = max(1, math.ceil((bounds[3] - bounds[1]) / cell))

    @property
    def cells(self) -> int:
        return self.width * self.height

    def covers(self, xmin: float, ymin: float, xmax: float, ymax: float) -> bool:
        x0, y0 = self.origin
        x1, y1 = x0 + self.width * self.cell, y0 + self.height * self.cell
        return x0 <= xmin and y0 <= ymin and xmax < x1 and ymax < y1

    def grown(
        self, xmin: float, ymin: float, xmax: float, ymax: float, margin: float
    ) -> tuple[CrowdGrid, npt.NDArray[np.int64]]:
        """A grid of the same cells (whole cells added on each side, `margin` m beyond the
        box where it grows) covering this one and the box, and where each old cell went."""
        c = self.cell
        x0, y0 = self.origin
        x1, y1 = x0 + self.width * c, y0 + self.height * c
        left = math.ceil(max(0.0, x0 - (xmin - margin)) / c) if xmin < x0 else 0
        down = math.ceil(max(0.0, y0 - (ymin - margin)) / c) if ymin < y0 else 0
        right = math.ceil(max(0.0, (xmax + margin) - x1) / c) if xmax >= x1 else 0
        up = math.ceil(max(0.0, (ymax + margin) - y1) / c) if ymax >= y1 else 0
        new = CrowdGrid((x0 - left * c, y0 - down * c, x1 + right * c, y1 + up * c), c)
        # Rounding must not shave a cell: the sizes are counted, not measured.
        new.width, new.height = self.width + left + right, self.height + down + up
        i, j = np.divmod(np.arange(self.cells), self.width)
        return new, np.asarray((i + down) * new.width + (j + left), dtype=np.int64)

    def index(self, x: FloatArray, y: FloatArray) -> npt.NDArray[np.int64]:
        """Row-major cell of each point, -1 off the grid."""
        j = np.floor((np.asarray(x) - self.origin[0]) / self.cell).astype(np.int64)
        i = np.floor((np.asarray(y) - self.origin[1]) / self.cell).astype(np.int64)
        inside = (i >= 0) & (i < self.height) & (j >= 0) & (j < self.width)
        return np.where(inside, i * self.width + j, -1)

    def exposed(
        self, pose: Pose, ranges: FloatArray, laser: LaserGeometry, samples: int, fraction: float
    ) -> BoolArray:
        """Which cells lie (by at least `fraction` of a samples x samples lattice) in view."""
        offsets = (np.arange(samples) + 0.5) / samples * self.cell
        jj, ii = np.meshgrid(np.arange(self.width), np.arange(self.height))
        px = self.origin[0] + jj.ravel()[:, None, None] * self.cell + offsets[None, None, :]
        py = self.origin[1] + ii.ravel()[:, None, None] * self.cell + offsets[None, :, None]
        px, py = np.broadcast_arrays(px, py)
        dx, dy = px - pose.x, py - pose.y
        d = np.hypot(dx, dy)
        rel = np.remainder(np.arctan2(dy, dx) - pose.theta + np.pi, 2 * np.pi) - np.pi
        beam = np.rint((rel - laser.angle_min) / laser.angle_increment).astype(np.int64)
        in_fan = (beam >= 0) & (beam < len(ranges))
        reach = np.asarray(ranges)[np.clip(beam, 0, len(ranges) - 1)]
        seen = in_fan & (d < reach)
        return np.asarray(seen.reshape(self.cells, -1).mean(axis=1) >= fraction)


def sector(headings: FloatArray) -> npt.NDArray[np.int64]:
    """The flow direction (0 east, 2 north, ...) of each heading."""
    step = 2 * np.pi / FLOW_DIRECTIONS
    return np.asarray(np.rint(np.asarray(headings) / step).astype(np.int64) % FLOW_DIRECTIONS)


def make_learner(name: str, cells: int, params: CrowdParams, seed: int) -> Learner:
    if name == "counts":
        return Counts(cells)
    if name == "discount":
        return Discounted(cells, params.discount.alpha)
    if name == "cusum":
        return Cusum(cells, params.cusum)
    if name == "thompson":
        return Thompson(cells, np.random.default_rng([seed, 0x7905]))
    raise ValueError(f"learner: {name!r} is not one of {', '.join(LEARNERS)}")


class CrowdLearner:
    """One robot's crowd model, learned from its observations one at a time."""

    def __init__(
        self,
        bounds: tuple[float, float, float, float],
        learner: str = "counts",
        params: CrowdParams | None = None,
        seed: int = 0,
        cell: float | None = None,
    ) -> None:
        self.params = p = params or crowd_params()
        self.grid = CrowdGrid(bounds, cell if cell is not None else p.grid.cell)
        self.learner = make_learner(learner, self.grid.cells, p, seed)
        self.risk = np.zeros(self.grid.cells)
        self.visits = np.zeros(self.grid.cells)
        self.observations = 0
        self.revision = 0
        self.last: float | None = None

    @classmethod
    def around(
        cls,
        xmin: float,
        ymin: float,
        xmax: float,
        ymax: float,
        learner: str = "counts",
        params: CrowdParams | None = None,
        seed: int = 0,
    ) -> CrowdLearner:
        """A learner for a robot with no map: a grid round a box (what it has seen so far)
        on the lattice of whole cells from (0, 0), that `cover` grows as it sees more."""
        p = params or crowd_params()
        c, m = p.grid.cell, p.grid.grow_margin
        x0, y0 = math.floor((xmin - m) / c) * c, math.floor((ymin - m) / c) * c
        x1, y1 = math.ceil((xmax + m) / c) * c, math.ceil((ymax + m) / c) * c
        return cls((x0, y0, max(x1, x0 + c), max(y1, y0 + c)), learner, p, seed)

    def cover(self, xmin: float, ymin: float, xmax: float, ymax: float) -> bool:
        """Grow the grid (keeping every cell and what it learned) to cover the box, unless it
        would pass `grid.max_cells`; whether it grew."""
        grid = self.grid
        if grid.covers(xmin, ymin, xmax, ymax):
            return False
        new, moved = grid.grown(xmin, ymin, xmax, ymax, self.params.grid.grow_margin)
        if new.cells > self.params.grid.max_cells:
            return False
        self.learner.regrid(new.cells, moved)
        self.risk = np.asarray(regridded(self.risk, new.cells, moved))
        self.visits = np.asarray(regridded(self.visits, new.cells, moved))
        self.grid = new
        return True

    def observe(
        self, seen: PeopleSeen, pose: Pose, ranges: FloatArray, laser: LaserGeometry
    ) -> bool:
        """Learn from one report and the scan it came with; False (nothing learned) when it
        comes within the period of the last one learned."""
        o = self.params.observe
        if self.last is not None and seen.time - self.last < o.period - 1e-9:
            return False
        self.last = seen.time
        grid = self.grid
        exposed = grid.exposed(
            pose, np.asarray(ranges, dtype=np.float64), laser, o.samples, o.fraction
        )
        xs = np.array([p.x for p in seen.people], dtype=np.float64)
        ys = np.array([p.y for p in seen.people], dtype=np.float64)
        cells = grid.index(xs, ys)
        counted = cells >= 0
        counted[counted] &= exposed[cells[counted]]
        counts = np.bincount(cells[counted], minlength=grid.cells).astype(np.float64)
        flows = np.zeros((grid.cells, FLOW_DIRECTIONS))
        walking = counted & (np.array([p.speed for p in seen.people]) > 0)
        headings = np.array([p.heading for p in seen.people], dtype=np.float64)
        np.add.at(flows, (cells[walking], sector(headings[walking])), 1.0)
        self.learner.update(exposed, counts, flows)
        here = int(grid.index(np.array([pose.x]), np.array([pose.y]))[0])
        if here >= 0:
            near = np.hypot(xs - pose.x, ys - pose.y) <= o.risk_radius
            self.visits[here] += 1.0
            self.risk[here] += float(near.sum())
        self.observations += 1
        self.revision += 1
        return True

    def model(self) -> CrowdModel:
        learner = self.learner
        exposures = learner.exposures
        flow = np.where(
            exposures[:, None] > 0, learner.flows / np.maximum(exposures[:, None], 1e-12), 0.0
        )
        risk = np.where(self.visits > 0, self.risk / np.maximum(self.visits, 1.0), 0.0)
        return CrowdModel(
            origin_x=self.grid.origin[0],
            origin_y=self.grid.origin[1],
            cell=self.grid.cell,
            width=self.grid.width,
            height=self.grid.height,
            learner=learner.name,
            density=learner.density().tolist(),
            risk=risk.tolist(),
            flow=flow.ravel().tolist(),
            exposures=exposures.tolist(),
            visits=self.visits.tolist(),
            seen=learner.flows.sum(axis=1).tolist(),
            changes=learner.changes.tolist(),
            observations=self.observations,
            time=self.last or 0.0,
            revision=self.revision,
        )


class CrowdKeeper:
    """The crowd model of a robot that has no map, learned one decision state at a time: a
    CrowdLearner over cells of the lattice of whole cells from (0, 0), grown (no cell ever
    moving) to cover what the laser has seen. The controller keeps one to decide with, and
    the learner service one learned from the decision log: the same states in the same
    order, the same learner and seed, give the same model. The model is made again only
    when a new observation was learned (at most once a simulated second)."""

    def __init__(self, learner: str = "cusum", seed: int = 0, params: CrowdParams | None = None):
        if learner not in LEARNERS:
            raise ValueError(f"learner: {learner!r} is not one of {', '.join(LEARNERS)}")
        self.learner_name = learner
        self.seed = seed
        self.params = params
        self.learner: CrowdLearner | None = None
        self._model: CrowdModel | None = None

    @property
    def model(self) -> CrowdModel | None:
        """The newest model (None before any observation)."""
        return self._model

    def observe(
        self, people: PeopleSeen, pose: Pose, ranges: FloatArray, laser: LaserGeometry
    ) -> CrowdModel | None:
        """Learn from one report and its scan; the model, once anything was observed."""
        ranges = np.asarray(ranges, dtype=np.float64)
        angles = pose.theta + laser.angle_min + np.arange(len(ranges)) * laser.angle_increment
        ex, ey = pose.x + ranges * np.cos(angles), pose.y + ranges * np.sin(angles)
        finite = np.isfinite(ex) & np.isfinite(ey)
        xs = [pose.x, *ex[finite].tolist(), *(p.x for p in people.people)]
        ys = [pose.y, *ey[finite].tolist(), *(p.y for p in people.people)]
        box = (min(xs), min(ys), max(xs), max(ys))
        if self.learner is None:
            self.learner = CrowdLearner.around(
                *box, learner=self.learner_name, params=self.params, seed=self.seed
            )
        else:
            self.learner.cover(*box)
        if self.learner.observe(people, pose, ranges, laser) or self._model is None:
            self._model = self.learner.model()
        return self._model if self._model.learned else None

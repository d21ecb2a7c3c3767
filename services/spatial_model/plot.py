"""`whynav model plot`: the world with the learned regions, doors, trails, conveyor counts
and skeleton drawn over it, under them the occupancy grid a `plan` run built, and the crowd
model a `social` run learned (density as a heat map, the flow as arrows)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Arc, Circle

from common.exit_codes import NOT_FOUND
from common.occupancy import OCCUPANCY_FILE, OccupancyFileError, load_occupancy
from common.people import FLOW_DIRECTIONS, CrowdModel
from common.records import OccupancyGrid, SpatialModel
from services.sim.plot import floor_axes, save_figure
from services.sim.world import World, WorldError, default_world, load_world
from services.spatial_model import store
from services.spatial_model.crowd_feed import load_crowd_model

#: Unknown, free, occupied: light enough for the model to read over them.
GRID_COLOURS = ("#e6e6e6", "#ffffff", "#4d4d4d")


def draw_occupancy(ax: object, grid: OccupancyGrid, zorder: float = 0.0) -> object:
    """The grid's cells under whatever else is drawn; the image."""
    cells = np.frombuffer(grid.cells, dtype=np.uint8).reshape(grid.height, grid.width)
    x0, y0 = grid.origin_x, grid.origin_y
    extent = (x0, x0 + grid.width * grid.resolution, y0, y0 + grid.height * grid.resolution)
    return ax.imshow(  # type: ignore[attr-defined]
        np.minimum(cells, 2),
        origin="lower",
        extent=extent,
        cmap=ListedColormap(GRID_COLOURS),
        vmin=0,
        vmax=2,
        interpolation="nearest",
        zorder=zorder,
    )


def plot_occupancy(world: World, grid: OccupancyGrid, out: str | Path) -> Path:
    """The grid alone, the world's true walls thin and red over it: how much of the floor
    the robot saw, and how well its own walls match the real ones."""
    fig, ax = floor_axes(world, linewidth=0.4)
    for collection in ax.collections:
        collection.set_color("tab:red")
        collection.set_zorder(2)
    draw_occupancy(ax, grid, zorder=1)
    x0, y0, x1, y1 = world.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    cells = np.frombuffer(grid.cells, dtype=np.uint8)
    area = grid.resolution**2
    ax.set_title(
        f"{world.name}: the occupancy grid the robot built from its scans — "
        f"{np.count_nonzero(cells == 1) * area:,.0f} m² free, "
        f"{np.count_nonzero(cells == 2) * area:,.0f} m² occupied seen "
        f"({grid.resolution:g} m cells; red: the true walls)"
    )
    return save_figure(fig, out)


def draw_crowd(ax: object, crowd: CrowdModel, fig: object) -> None:
    """The crowd model's density (people per look, a heat map) and its flow (an arrow per
    cell in the strongest direction, as long as its share of the strongest)."""
    n = crowd.width * crowd.height
    if n == 0 or len(crowd.density) != n:
        return
    density = np.asarray(crowd.density, dtype=np.float64).reshape(crowd.height, crowd.width)
    x0, y0, c = crowd.origin_x, crowd.origin_y, crowd.cell
    extent = (x0, x0 + crowd.width * c, y0, y0 + crowd.height * c)
    shown = ax.imshow(  # type: ignore[attr-defined]
        np.ma.masked_less_equal(density, 0.0),
        origin="lower",
        cmap="Blues",
        alpha=0.55,
        extent=extent,
        interpolation="nearest",
        zorder=-0.5,
    )
    fig.colorbar(shown, ax=ax, shrink=0.6, label="crowd density (people seen per look)")  # type: ignore[attr-defined]
    if len(crowd.flow) != n * FLOW_DIRECTIONS:
        return
    flow = np.asarray(crowd.flow, dtype=np.float64).reshape(n, FLOW_DIRECTIONS)
    best = flow.argmax(axis=1)
    strength = flow[np.arange(n), best]
    moving = strength > 0
    if not moving.any():
        return
    k = np.flatnonzero(moving)
    i, j = np.divmod(k, crowd.width)
    angle = best[k] * (2 * math.pi / FLOW_DIRECTIONS)
    length = 0.8 * c * strength[k] / strength[k].max()
    ax.quiver(  # type: ignore[attr-defined]
        x0 + (j + 0.5) * c,
        y0 + (i + 0.5) * c,
        length * np.cos(angle),
        length * np.sin(angle),
        angles="xy",
        scale_units="xy",
        scale=1.0,
        color="tab:green",
        width=0.002,
        zorder=3,
    )


def plot_model(
    world: World,
    model: SpatialModel,
    out: str | Path,
    occupancy: OccupancyGrid | None = None,
    crowd: CrowdModel | None = None,
) -> Path:
    x0, y0, x1, y1 = world.bounds
    fig, ax = floor_axes(world, linewidth=0.6)
    if occupancy is not None:
        draw_occupancy(ax, occupancy, zorder=-1)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    if crowd is not None:
        draw_crowd(ax, crowd, fig)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    cell = model.conveyor_cell
    if model.conveyors:
        nx, ny = math.ceil((x1 - x0) / cell), math.ceil((y1 - y0) / cell)
        grid = np.zeros((ny, nx))
        for key, count in model.conveyors.items():
            ix, iy = (int(v) for v in key.split(","))
            if 0 <= ix < nx and 0 <= iy < ny:
                grid[iy, ix] = count
        shown = ax.imshow(
            np.ma.masked_equal(grid, 0),
            origin="lower",
            cmap="YlOrRd",
            alpha=0.6,
            extent=(x0, x0 + nx * cell, y0, y0 + ny * cell),
        )
        fig.colorbar(shown, ax=ax, shrink=0.6, label="conveyor count (trails entering the cell)")
    for region in model.regions:
        ax.add_patch(Circle((region.x, region.y), region.r, fill=False, color="tab:green", lw=0.7))
        for e in region.exits:
            ax.plot(e.x, e.y, ".", color="tab:purple", ms=3)
        for d in region.doors:
            s, e = region.exits[d.start], region.exits[d.end]
            a = math.degrees(math.atan2(s.y - region.y, s.x - region.x))
            b = math.degrees(math.atan2(e.y - region.y, e.x - region.x))
            ax.add_patch(
                Arc(
                    (region.x, region.y),
                    2 * region.r,
                    2 * region.r,
                    theta1=a,
                    theta2=b,
                    color="tab:purple",
                    lw=2.5,
                )
            )
    for a, b in model.skeleton:
        ra, rb = model.regions[a], model.regions[b]
        ax.plot([ra.x, rb.x], [ra.y, rb.y], color="tab:green", lw=0.5, ls="--")
    for trail in model.trails:
        ax.plot(
            [m.x for m in trail.markers],
            [m.y for m in trail.markers],
            color="tab:blue",
            lw=1.0,
            marker="o",
            ms=2,
        )
    seen = ""
    if occupancy is not None:
        known = np.count_nonzero(np.frombuffer(occupancy.cells, dtype=np.uint8))
        seen = f"; grid {known * occupancy.resolution**2:,.0f} m² seen"
    if crowd is not None:
        seen += f"; crowd model ({crowd.learner}) of {crowd.observations} looks"
    ax.set_title(
        f"{world.name}: spatial model revision {model.revision} — {len(model.regions)} "
        f"regions, {sum(len(r.doors) for r in model.regions)} doors, "
        f"{len(model.trails)} trails{seen}"
    )
    return save_figure(fig, out)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    jobs = parser.add_subparsers(dest="model_command", required=True, metavar="JOB")
    plot = jobs.add_parser("plot", help="draw a run's learned spatial model over its world")
    plot.add_argument(
        "--run", dest="run_folder", required=True, help="the spatial-model service's run folder"
    )
    plot.add_argument("--world", help="world file or shipped name (default: office)")
    plot.add_argument("--out", required=True, help="PNG to write")
    plot.add_argument(
        "--grid",
        metavar="FILE",
        help=f"an occupancy grid to draw underneath (default: the run's own "
        f"controller/{OCCUPANCY_FILE} beside the model's folder, if a plan run left one)",
    )
    plot.set_defaults(run=plot_job)


def plot_job(args: argparse.Namespace) -> int:
    crowd = load_crowd_model(args.run_folder) if Path(args.run_folder).is_dir() else None
    if not (Path(args.run_folder) / store.MODEL_FILE).exists() and crowd is None:
        where = "no such folder" if not Path(args.run_folder).exists() else "no spatial model"
        print(
            f"whynav model plot: {args.run_folder}: {where} (give the model folder of a "
            "run, e.g. runs/up-7447/run-ID/model)",
            file=sys.stderr,
        )
        return NOT_FOUND
    try:
        world = load_world(args.world) if args.world else default_world()
    except WorldError as e:
        print(f"whynav model plot: {e}", file=sys.stderr)
        return e.code
    model, _ = store.load(args.run_folder)
    beside = Path(args.run_folder).resolve().parent / "controller" / OCCUPANCY_FILE
    grid_file = args.grid or (beside if beside.exists() else None)
    grid = None
    if grid_file is not None:
        try:
            grid = load_occupancy(grid_file)
        except OccupancyFileError as e:
            print(f"whynav model plot: {e}", file=sys.stderr)
            return e.code
    extras = []
    if grid is not None:
        extras.append(f"the occupancy grid of {grid_file}")
    if crowd is not None:
        extras.append(f"the crowd model ({crowd.observations} observations)")
    print(
        f"wrote {plot_model(world, model, args.out, grid, crowd)}"
        + (f" (with {' and '.join(extras)})" if extras else "")
    )
    return 0

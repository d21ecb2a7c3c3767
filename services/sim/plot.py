"""Drawing a floor plan: walls, the start pose and the numbered targets of one set."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from services.sim.world import World


def floor_axes(world: World, linewidth: float = 0.8) -> tuple[Figure, Axes]:
    """A figure sized to the world, its walls drawn, limits and aspect set."""
    x0, y0, x1, y1 = world.bounds
    scale = 12.0 / max(x1 - x0, y1 - y0)
    fig, ax = plt.subplots(figsize=(max(4.0, (x1 - x0) * scale), max(3.0, (y1 - y0) * scale)))
    segments = [((a, b), (c, d)) for a, b, c, d in world.walls]
    ax.add_collection(LineCollection(segments, colors="black", linewidths=linewidth))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    return fig, ax


def save_figure(fig: Figure, out: str | Path, dpi: int = 150) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def plot_world(world: World, out: str | Path, target_set: str | None = None) -> Path:
    """Write a PNG of the world; targets of `target_set` (default: the first set) numbered."""
    fig, ax = floor_axes(world)
    name = target_set or next(iter(world.target_sets), None)
    if name is not None:
        points = world.targets(name)
        if points:
            xs, ys = zip(*points, strict=True)
            ax.scatter(
                xs, ys, marker="*", s=60, color="tab:red", zorder=3, label=f"targets ({name})"
            )
            for i, (x, y) in enumerate(points, start=1):
                ax.annotate(str(i), (x, y), textcoords="offset points", xytext=(3, 3), fontsize=6)
    s = world.start
    ax.add_patch(Circle((s.x, s.y), 0.2794, color="tab:blue", zorder=4))
    ax.arrow(
        s.x,
        s.y,
        1.2 * math.cos(s.theta),
        1.2 * math.sin(s.theta),
        width=0.08,
        color="tab:blue",
        zorder=4,
        label="start",
    )
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{world.name}: {len(world.walls)} walls")
    ax.legend(loc="upper right", fontsize=7)
    return save_figure(fig, out)


def plot_paths_over_heat(
    world: World,
    heat: np.ndarray,
    cell: float,
    paths: dict[str, list[list[tuple[float, float]]]],
    out: str | Path,
    title: str = "",
) -> Path:
    """The robot's paths (one colour per label: a profile) over a heat map of where people
    walked (`heat`: person-seconds per `cell` m cell, rows are y)."""
    fig, ax = floor_axes(world, linewidth=0.6)
    x0, y0, _, _ = world.bounds
    ny, nx = heat.shape
    shown = np.where(heat > 0, heat, np.nan)
    image = ax.imshow(
        shown,
        origin="lower",
        extent=(x0, x0 + nx * cell, y0, y0 + ny * cell),
        cmap="Oranges",
        interpolation="nearest",
        zorder=0,
    )
    fig.colorbar(image, ax=ax, shrink=0.7, label="person-seconds per cell")
    colours = ("tab:blue", "tab:green", "tab:purple", "tab:red")
    for k, (label, legs) in enumerate(paths.items()):
        colour = colours[k % len(colours)]
        for n, leg in enumerate(legs):
            if len(leg) > 1:
                xs, ys = zip(*leg, strict=True)
                ax.plot(xs, ys, color=colour, lw=0.7, alpha=0.8, label=label if n == 0 else None)
    if paths:
        ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or f"{world.name}: paths over where people walked", fontsize=9)
    return save_figure(fig, out)

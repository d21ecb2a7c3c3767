"""A seeded office-floor generator: corridors, rooms off them, a doorway into every room.

The floor is a stack of units, each a corridor between two bands of rooms, with a
connecting corridor down each side of the building. Every room opens onto its corridor
through a doorway of at least `min_door` m and every corridor meets both connectors, so
every floor is connected by construction; `generate_office` also proves it with a flood
fill and refuses to return a floor with an unreachable target.

The `varied` style (the default) makes floors like the real ones robots get lost in: some
doors barely wider than the robot allows (`narrow_door`), rooms reached only through another
room (`inner_rooms`), open areas with pillars instead of a band of rooms (`open_areas`), and
corridors whose walls jog in and out from room to room (`jog`). `plain` leaves them out.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from common.records import Pose
from services.sim.reachability import PathGraph, free_space
from services.sim.world import ROBOT_RADIUS, World

MARGIN = 0.5


@dataclass(frozen=True)
class OfficeSpec:
    """Ranges the generator draws from (metres)."""

    room_depth: tuple[float, float] = (4.0, 7.0)
    room_width: tuple[float, float] = (3.5, 8.0)
    corridor_width: tuple[float, float] = (2.2, 3.0)
    connector_width: tuple[float, float] = (2.2, 3.0)
    door_width: tuple[float, float] = (0.9, 1.4)
    min_door: float = 0.8
    unit_height: float = 15.0
    wall_thickness: float = 0.1
    corridor_targets: float = 0.3
    #: The share of doors drawn from `narrow_door` instead of `door_width`.
    narrow_doors: float = 0.0
    narrow_door: tuple[float, float] = (0.85, 1.0)
    #: The share of rooms deep enough that are split into an outer and an inner room.
    inner_rooms: float = 0.0
    #: The share of bands that are one open area with pillars and wide openings.
    open_areas: float = 0.0
    #: How far (m) a room's door wall may stand back from the corridor's line.
    jog: float = 0.0


#: The styles `generate_office` knows: what each adds to the plain office.
STYLES: dict[str, OfficeSpec] = {
    "plain": OfficeSpec(),
    "varied": OfficeSpec(narrow_doors=0.3, inner_rooms=0.25, open_areas=0.12, jog=0.8),
}
Style = Literal["plain", "varied"]


@dataclass
class _Room:
    x0: float
    x1: float
    y0: float
    y1: float
    #: The doorway: its centre's x and the y of the wall it is in.
    door_x: float = 0.0
    door_y: float = 0.0


@dataclass
class _Plan:
    walls: list[tuple[float, float, float, float]] = field(default_factory=list)
    rooms: list[_Room] = field(default_factory=list)
    corridors: list[tuple[float, float]] = field(default_factory=list)  # (y0, y1)

    thickness: float = 0.1
    #: Open areas: (x0, x1, y0, y1), each worth a few targets.
    areas: list[tuple[float, float, float, float]] = field(default_factory=list)
    #: Pillars: (x, y, size).
    pillars: list[tuple[float, float, float]] = field(default_factory=list)

    def pillar(self, x: float, y: float, size: float) -> None:
        """A square pillar of side `size` centred at (x, y)."""
        h = size / 2
        self.pillars.append((x, y, size))
        corners = [(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)]
        for (ax, ay), (bx, by) in zip(corners, corners[1:] + corners[:1], strict=True):
            self.walls.append((round(ax, 4), round(ay, 4), round(bx, 4), round(by, 4)))

    def wall(self, x0: float, y0: float, x1: float, y1: float) -> None:
        """An axis-aligned wall along the given centre line, as the outline of a solid
        strip `thickness` wide, so that its end faces are there to be seen and hit (a
        zero-thickness wall seen edge-on is invisible to a laser)."""
        if abs(x1 - x0) < 1e-9 and abs(y1 - y0) < 1e-9:
            return
        h = self.thickness / 2
        if abs(y1 - y0) < 1e-9:  # horizontal
            a, b = min(x0, x1), max(x0, x1)
            corners = [(a, y0 - h), (b, y0 - h), (b, y0 + h), (a, y0 + h)]
        else:
            a, b = min(y0, y1), max(y0, y1)
            corners = [(x0 - h, a), (x0 + h, a), (x0 + h, b), (x0 - h, b)]
        for (ax, ay), (bx, by) in zip(corners, corners[1:] + corners[:1], strict=True):
            self.walls.append((round(ax, 4), round(ay, 4), round(bx, 4), round(by, 4)))


def _split(rng: random.Random, length: float, low: float, high: float) -> list[float]:
    """Widths in [low, high] that add up to `length` (the last absorbs the rest)."""
    widths: list[float] = []
    left = length
    while left > high:
        w = rng.uniform(low, high)
        if left - w < low:
            w = left / 2
        widths.append(w)
        left -= w
    widths.append(left)
    return widths


def _door(rng: random.Random, spec: OfficeSpec, room: float) -> float:
    """A doorway's width for a wall `room` m long."""
    narrow = spec.narrow_doors > 0 and rng.random() < spec.narrow_doors
    wanted = spec.narrow_door if narrow else spec.door_width
    return max(spec.min_door, min(rng.uniform(*wanted), room - 0.8))


def _band(
    plan: _Plan,
    rng: random.Random,
    spec: OfficeSpec,
    xs: tuple[float, float],
    ys: tuple[float, float],
    door_side: float,
) -> None:
    """A band of rooms between y0 and y1, with doors in the wall at y = door_side (each
    room's door wall may stand back from it by up to `jog`: an alcove of the corridor);
    or, now and then, one open area."""
    xl, xr = xs
    y0, y1 = ys
    plan.wall(xl, y0, xl, y1)
    plan.wall(xr, y0, xr, y1)
    inward = 1.0 if door_side <= y0 + 1e-9 else -1.0  # from the door wall into the band
    far = y1 if inward > 0 else y0
    if spec.open_areas > 0 and rng.random() < spec.open_areas:
        _open_area(plan, rng, spec, xs, ys, door_side)
        return
    x = xl
    widths = _split(rng, xr - xl, *spec.room_width)
    for i, w in enumerate(widths):
        if i:
            plan.wall(x, y0, x, y1)
        back = rng.uniform(0.0, spec.jog) if spec.jog > 0 else 0.0
        back = min(back, max(0.0, abs(far - door_side) - 3.0))
        wall_y = door_side + inward * back
        door = _door(rng, spec, w)
        start = rng.uniform(x + 0.4, x + w - 0.4 - door)
        plan.wall(x, wall_y, start, wall_y)
        plan.wall(start + door, wall_y, x + w, wall_y)
        depth = abs(far - wall_y)
        room = _Room(x, x + w, min(wall_y, far), max(wall_y, far), start + door / 2, wall_y)
        if spec.inner_rooms > 0 and rng.random() < spec.inner_rooms and depth >= 5.0 and w >= 3.5:
            # The far part of the room is a room of its own, reached through this one.
            split = wall_y + inward * rng.uniform(2.2, depth - 2.2)
            inner_door = _door(rng, spec, w)
            at = rng.uniform(x + 0.4, x + w - 0.4 - inner_door)
            plan.wall(x, split, at, split)
            plan.wall(at + inner_door, split, x + w, split)
            room = _Room(x, x + w, min(wall_y, split), max(wall_y, split), room.door_x, wall_y)
            inner = _Room(x, x + w, min(split, far), max(split, far), at + inner_door / 2, split)
            plan.rooms.append(inner)
        plan.rooms.append(room)
        x += w


def _open_area(
    plan: _Plan,
    rng: random.Random,
    spec: OfficeSpec,
    xs: tuple[float, float],
    ys: tuple[float, float],
    door_side: float,
) -> None:
    """A band left open: wide openings onto the corridor, a few pillars inside."""
    xl, xr = xs
    y0, y1 = ys
    edge = xl
    x = xl + rng.uniform(1.0, 4.0)
    while x < xr - 3.0:
        width = rng.uniform(2.0, 4.0)
        plan.wall(edge, door_side, x, door_side)
        edge = min(x + width, xr)
        x = edge + rng.uniform(4.0, 10.0)
    plan.wall(edge, door_side, xr, door_side)
    plan.areas.append((xl, xr, y0, y1))
    for _ in range(int((xr - xl) * (y1 - y0) / 40)):
        size = rng.uniform(0.3, 0.7)
        px = rng.uniform(xl + 1.6, xr - 1.6)
        py = rng.uniform(y0 + 1.6, y1 - 1.6)
        plan.pillar(px, py, size)


def generate_office(
    seed: int,
    width: float = 60.0,
    height: float = 90.0,
    *,
    name: str | None = None,
    spec: OfficeSpec | None = None,
    resolution: float = 0.1,
    tour: int = 20,
    style: Style = "varied",
) -> World:
    """An office floor of `width` x `height` m in `style` (or `spec`), the same for the
    same seed.

    Target sets: `default`, a tour of `tour` targets over rooms, open areas and corridors,
    each the nearest by path from the one before, and `rooms`, one target in every room."""
    spec = spec or STYLES[style]
    if width < 20 or height < 12:
        raise ValueError(f"an office needs at least 20 x 12 m, not {width} x {height}")
    rng = random.Random(seed)
    plan = _Plan(thickness=spec.wall_thickness)
    x0, y0, x1, y1 = MARGIN, MARGIN, width - MARGIN, height - MARGIN
    plan.wall(x0, y0, x1, y0)
    plan.wall(x1, y0, x1, y1)
    plan.wall(x1, y1, x0, y1)
    plan.wall(x0, y1, x0, y0)
    xl = x0 + rng.uniform(*spec.connector_width)
    xr = x1 - rng.uniform(*spec.connector_width)
    units = max(1, round((y1 - y0) / spec.unit_height))
    if units == 1:  # a floor of one corridor keeps both its bands of rooms
        spec = replace(spec, open_areas=0.0)
    parts = [
        (
            rng.uniform(*spec.room_depth),
            rng.uniform(*spec.corridor_width),
            rng.uniform(*spec.room_depth),
        )
        for _ in range(units)
    ]
    # Stretch the room bands (never the corridors) so that the units fill the height.
    corridors = sum(c for _, c, _ in parts)
    rooms = sum(a + b for a, _, b in parts)
    scale = (y1 - y0 - corridors) / rooms
    y = y0
    for i, (below, corridor, above) in enumerate(parts):
        below, above = below * scale, above * scale
        c0, c1 = y + below, y + below + corridor
        _band(plan, rng, spec, (xl, xr), (y, c0), door_side=c0)
        _band(plan, rng, spec, (xl, xr), (c1, c1 + above), door_side=c1)
        plan.corridors.append((c0, c1))
        y = c1 + above
        if i < units - 1:
            plan.wall(xl, y, xr, y)
    targets = _targets(rng, plan, spec, (xl, xr), tour)
    c0, c1 = plan.corridors[0]
    world = World(
        name=name or f"office-{seed}-{width:g}x{height:g}",
        source=f"whynav office generator, seed {seed}, {width:g} x {height:g} m, {style}",
        bounds=(0.0, 0.0, float(width), float(height)),
        walls=np.asarray(plan.walls, dtype=np.float64),
        start=Pose(round((x0 + xl) / 2, 4), round((c0 + c1) / 2, 4), 0.0),
        target_sets=targets,
    )
    targets["default"] = nearest_first(world, targets["default"])
    space = free_space(world, ROBOT_RADIUS, resolution)
    for set_name, points in targets.items():
        for x, y in points:
            if not space.can_reach(x, y):
                raise RuntimeError(f"generator bug: {set_name} target ({x}, {y}) unreachable")
    return world


def _targets(
    rng: random.Random, plan: _Plan, spec: OfficeSpec, xs: tuple[float, float], tour: int
) -> dict[str, list[tuple[float, float]]]:
    """A target in every room, in view of its doorway (1 to 2.5 m inside, roughly in
    line with the door), and a few along each corridor."""
    rooms = []
    for r in plan.rooms:
        inward = 1.0 if r.door_y <= r.y0 + 1e-9 else -1.0
        depth = min(rng.uniform(1.0, 2.5), (r.y1 - r.y0) - 0.8)
        x = min(max(r.door_x + rng.uniform(-0.4, 0.4), r.x0 + 0.8), r.x1 - 0.8)
        rooms.append((round(x, 2), round(r.door_y + inward * depth, 2)))
    halls = [
        (round(rng.uniform(xs[0] + 1.0, xs[1] - 1.0), 2), round((c0 + c1) / 2, 2))
        for c0, c1 in plan.corridors
        for _ in range(max(1, round(len(plan.rooms) * spec.corridor_targets / len(plan.corridors))))
    ]
    areas = [_in_the_open(rng, plan, area) for area in plan.areas for _ in range(3)]
    visits = rooms + halls + areas
    rng.shuffle(visits)
    return {"default": visits[:tour], "rooms": rooms}


def _in_the_open(
    rng: random.Random, plan: _Plan, area: tuple[float, float, float, float]
) -> tuple[float, float]:
    """A point of an open area at least 1 m from its pillars."""
    x0, x1, y0, y1 = area
    while True:
        p = (round(rng.uniform(x0 + 1.0, x1 - 1.0), 2), round(rng.uniform(y0 + 1.0, y1 - 1.0), 2))
        if all(math.dist(p, (px, py)) >= 1.0 + size for px, py, size in plan.pillars):
            return p


def nearest_first(
    world: World, targets: list[tuple[float, float]], resolution: float = 0.2
) -> list[tuple[float, float]]:
    """The targets as a walk: from the start, always the nearest unvisited one by the
    distance a robot would drive (shortest paths over the reachable grid)."""
    if not targets:
        return []
    graph = PathGraph(free_space(world, ROBOT_RADIUS, resolution))
    points = [(world.start.x, world.start.y), *targets]
    far = graph.distances(points, points)
    order: list[int] = []
    here = 0
    left = set(range(1, len(points)))
    while left:
        here = min(left, key=lambda k: (far[here, k], k))
        order.append(here)
        left.remove(here)
    return [points[k] for k in order]

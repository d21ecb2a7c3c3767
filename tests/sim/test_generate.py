"""Generated offices are connected and every target is reachable, over many seeds."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from common.exit_codes import NOT_FOUND
from services.sim.generate import Style, generate_office
from services.sim.reachability import free_space
from services.sim.world import ROBOT_RADIUS, default_world, load_world
from tests.commands import WHYNAV

SIZES = [(60.0, 90.0), (40.0, 30.0), (90.0, 60.0), (25.0, 14.0)]


@pytest.mark.parametrize("seed", range(24))
@pytest.mark.parametrize("style", ["plain", "varied"])
def test_floors_are_connected_and_targets_reachable(seed: int, style: Style) -> None:
    width, height = SIZES[seed % len(SIZES)]
    world = generate_office(seed, width, height, style=style)
    assert world == world
    # Checked at a finer grid than the generator's own check: on a plain floor with a
    # robot of 0.8 m diameter (every doorway is at least 0.9 m wide), on a varied one with
    # the Freight and 5 cm to spare on each side (its narrow doors are meant to be tight).
    radius = 0.39 if style == "plain" else ROBOT_RADIUS + 0.05
    space = free_space(world, radius=radius, resolution=0.05)
    for name in ("default", "rooms"):
        for x, y in world.targets(name):
            assert space.can_reach(x, y), (seed, name, x, y)
    assert len(world.targets("rooms")) >= 4


def test_the_same_seed_gives_the_same_floor() -> None:
    a, b = generate_office(3, 60, 90), generate_office(3, 60, 90)
    assert a.to_json() == b.to_json()
    assert generate_office(4, 60, 90).to_json() != a.to_json()


def test_the_default_office_is_reachable_everywhere() -> None:
    world = default_world()
    space = free_space(world, ROBOT_RADIUS)
    assert all(space.can_reach(x, y) for x, y in world.targets("default"))
    assert space.area > 500


def test_a_varied_floor_has_what_real_floors_have() -> None:
    world = generate_office(2, 136, 96)
    plain = generate_office(2, 136, 96, style="plain")
    assert len(world.targets("rooms")) >= 100  # a hundred rooms and more
    assert len(world.targets("rooms")) > len(plain.targets("rooms"))  # rooms off rooms

    def short(walls: np.ndarray) -> int:  # pillars' sides, and door walls cut by jogs
        lengths = np.hypot(walls[:, 2] - walls[:, 0], walls[:, 3] - walls[:, 1])
        return int(((lengths > 0.25) & (lengths < 0.75)).sum())

    assert short(world.walls) > short(plain.walls)
    assert "varied" in world.source and "plain" in plain.source


def test_too_small_is_refused() -> None:
    with pytest.raises(ValueError, match="at least"):
        generate_office(1, 10, 10)


def test_generate_and_show_from_the_command_line(tmp_path: Path) -> None:
    out = tmp_path / "floor.json"
    png = tmp_path / "floor.png"
    command = [*WHYNAV, "world"]
    args = ["generate", "--seed", "8", "--size", "60x90", "--out", str(out)]
    done = subprocess.run(
        [*command, *args], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr
    world = load_world(out)
    assert world.bounds == (0.0, 0.0, 60.0, 90.0)
    done = subprocess.run(
        [*command, "show", str(out), "--out", str(png)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = subprocess.run(
        [*command, "show", str(tmp_path / "none.json"), "--out", str(png)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert bad.returncode == NOT_FOUND and "cannot read" in bad.stderr  # README: 7

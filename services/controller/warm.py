"""Compile the simulator's laser and tier 2's numba kernels once, at install time, so that a
user's first `plan` run does not wait for them (numba keeps them in `__pycache__`)."""

from __future__ import annotations

import time

from services.controller.offline import navigate
from services.sim.world import default_world


def main() -> int:
    began = time.perf_counter()
    world = default_world()
    navigate(world, world.targets("default")[:1], "plan", seed=0, spatial=False)
    print(f"setup: compiled the planner and the laser in {time.perf_counter() - began:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

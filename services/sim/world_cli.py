"""`whynav world generate` and `whynav world show`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from services.sim.generate import generate_office
from services.sim.plot import plot_world
from services.sim.world import WorldError, load_world


def _size(text: str) -> tuple[float, float]:
    width, sep, height = text.lower().partition("x")
    try:
        if not sep:
            raise ValueError
        return float(width), float(height)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT, e.g. 60x90") from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    jobs = parser.add_subparsers(dest="world_command", required=True, metavar="JOB")
    gen = jobs.add_parser("generate", help="a seeded office floor, always connected")
    gen.add_argument(
        "--seed", type=int, required=True, help="the floor's seed (same seed, same floor)"
    )
    gen.add_argument("--size", type=_size, default=(60.0, 90.0), help="WIDTHxHEIGHT in m")
    gen.add_argument("--out", required=True, help="world file to write (JSON)")
    gen.add_argument("--name", help="world name (default office-SEED-WxH)")
    gen.add_argument("--targets", type=int, default=20, help="length of the default tour")
    gen.set_defaults(run=generate)
    show = jobs.add_parser("show", help="draw a world's floor plan with start and targets")
    show.add_argument("world", help="world file or shipped world name")
    show.add_argument("--out", required=True, help="PNG to write")
    show.add_argument("--targets", help="target set to draw (default: the first)")
    show.set_defaults(run=show_world)


def generate(args: argparse.Namespace) -> int:
    width, height = args.size
    try:
        world = generate_office(args.seed, width, height, name=args.name, tour=args.targets)
    except ValueError as e:
        print(f"whynav world generate: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(world.to_json())
    rooms = len(world.target_sets["rooms"])
    print(f"wrote {out}: {world.name}, {len(world.walls)} walls, {rooms} rooms, "
          f"{len(world.target_sets['default'])} targets")  # fmt: skip
    return 0


def show_world(args: argparse.Namespace) -> int:
    try:
        world = load_world(args.world)
        out = plot_world(world, args.out, args.targets)
    except WorldError as e:
        print(f"whynav world show: {e}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0

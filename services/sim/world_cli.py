"""`whynav world generate`, `whynav world show` and `whynav world import`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import msgspec

from common.exit_codes import USAGE
from common.files import write_atomically
from services.sim.import_report import detail_lines, summary_lines
from services.sim.menge import import_menge
from services.sim.menge_folder import describe_source, read_menge_folder
from services.sim.menge_text import MengeError
from services.sim.people.menge_import import import_people, read_people_folder
from services.sim.people.people_report import report_lines
from services.sim.people.spec import PeopleError, people_path, save_people_beside
from services.sim.target_compose import ComposedSet, ComposeError, parse_composed_set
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
    gen.add_argument(
        "--style",
        choices=["varied", "plain"],
        default="varied",
        help="varied: narrow doors, rooms off rooms, open areas, jogging corridors; "
        "plain: a regular office",
    )
    gen.add_argument(
        "--people",
        type=int,
        default=0,
        metavar="N",
        help="N walkers going between the floor's targets, saved beside the world as "
        "NAME.people.json (default: none)",
    )
    gen.set_defaults(run=generate)
    show = jobs.add_parser("show", help="draw a world's floor plan with start and targets")
    show.add_argument("world", help="world file or shipped world name")
    show.add_argument("--out", required=True, help="PNG to write")
    show.add_argument("--targets", help="target set to draw (default: the first)")
    show.set_defaults(run=show_world)
    imp = jobs.add_parser(
        "import",
        help="a world from another simulator's scenario (menge: a SemaFORR/Menge folder)",
        description="Build a semaforr-world/1 world from a Menge scenario folder: walls from "
        "the scene's explicit obstacles, bounds from dimensions.conf, the robot's start, and "
        "one target set per target .conf file (target.conf is 'all'), keeping only the "
        "targets the robot can use. Prints what it dropped or changed, and why.",
    )
    imp.add_argument("format", choices=["menge"], help="the scenario's format")
    imp.add_argument(
        "folder", metavar="FOLDER", help="the scenario folder, e.g. examples/core/hunter-10"
    )
    imp.add_argument("--out", required=True, metavar="FILE", help="world file to write (JSON)")
    imp.add_argument(
        "--scene",
        metavar="FILE",
        help="the scene file, a path or a name in FOLDER (default: <name>S.xml)",
    )
    imp.add_argument("--name", help="world name (default: the folder's name)")
    imp.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="NAME=SET[:N],...",
        help="add a target set made of others' kept targets, in order; SET:N takes the "
        "first N (repeatable), e.g. paper230=target40test-1,...,target40test-5,all:30",
    )
    imp.add_argument(
        "--source", metavar="TEXT", help="the world's source text (default: where it came from)"
    )
    imp.add_argument("--report", metavar="FILE.json", help="also write the report as JSON")
    imp.add_argument("--verbose", action="store_true", help="list every dropped target")
    imp.add_argument(
        "--behaviour",
        metavar="FILE",
        help="the people's behaviour file, a path or a name in FOLDER (default: the project "
        "file's, else <name>B.xml, else the folder's only one)",
    )
    imp.add_argument(
        "--no-people",
        action="store_true",
        help="import the floor alone, without the scene's people",
    )
    imp.add_argument(
        "--people-seed",
        type=int,
        default=0,
        metavar="N",
        help="the seed of the people's drawn radii and speeds (default: %(default)s)",
    )
    imp.set_defaults(run=import_world)


def generate(args: argparse.Namespace) -> int:
    from services.sim.generate import generate_office  # only this job needs it
    from services.sim.people.walkers import walkers

    width, height = args.size
    if args.people < 0:
        print(f"whynav world generate: --people {args.people}: a count >= 0", file=sys.stderr)
        return USAGE
    try:
        world = generate_office(
            args.seed, width, height, name=args.name, tour=args.targets, style=args.style
        )
        people = walkers(world, args.people, seed=args.seed) if args.people else None
    except (ValueError, PeopleError) as e:
        print(f"whynav world generate: {e}", file=sys.stderr)
        return USAGE
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(out, world.to_json())
    beside = people_path(out)
    if people is not None:
        save_people_beside(out, people)
    elif beside.is_file():
        beside.unlink()  # an old floor's people do not walk this one
    rooms = len(world.target_sets["rooms"])
    walking = f", {len(people.people)} people in {beside}" if people is not None else ""
    print(
        f"wrote {out}: {world.name}, {len(world.walls)} walls, {rooms} rooms, "
        f"{len(world.target_sets['default'])} targets{walking}"
    )
    return 0


def show_world(args: argparse.Namespace) -> int:
    from services.sim.plot import plot_world  # matplotlib: only this job needs it

    try:
        world = load_world(args.world)
        out = plot_world(world, args.out, args.targets)
    except WorldError as e:
        print(f"whynav world show: {e}", file=sys.stderr)
        return e.code
    print(f"wrote {out}")
    return 0


def import_world(args: argparse.Namespace) -> int:
    try:
        composed: list[ComposedSet] = [parse_composed_set(text) for text in args.sets]
        sources = read_menge_folder(args.folder, args.scene)
        folder = Path(args.folder)
        name = args.name if args.name is not None else folder.resolve().name
        source = args.source or describe_source(folder, sources.scene_name)
        result = import_menge(sources, name, source, composed)
        people = None
        if not args.no_people:
            found = read_people_folder(args.folder, args.scene, args.behaviour)
            people = import_people(found, result.world, seed=args.people_seed)
    except (MengeError, WorldError, PeopleError) as e:
        print(f"whynav world import: {e}", file=sys.stderr)
        return e.code
    except ComposeError as e:
        print(f"whynav world import: {e}", file=sys.stderr)
        return USAGE
    written = []
    out = Path(args.out)
    beside = people_path(out)
    with_people = people is not None and bool(people.spec.people)
    report = result.report.to_json()
    if args.report and people is not None:
        joined = msgspec.json.decode(report)
        joined["people"] = msgspec.json.decode(people.report.to_json())
        report = msgspec.json.format(msgspec.json.encode(joined), indent=1) + b"\n"
    try:
        for path, data in (
            (out, result.world.to_json()),
            (beside if with_people else None, people.spec.to_json() if people else b""),
            (args.report, report),
        ):
            if path is None:
                continue
            target = Path(path)
            target.parent.mkdir(parents=True, exist_ok=True)
            write_atomically(target, data)
            written.append(str(target))
        if not with_people and beside.is_file():
            beside.unlink()  # an earlier import's people do not walk this floor
    except OSError as e:
        print(f"whynav world import: cannot write {e.filename}: {e.strerror}", file=sys.stderr)
        return USAGE
    lines = summary_lines(result.report) + detail_lines(result.report, None if args.verbose else 20)
    if people is not None:
        lines += report_lines(people.report, None if args.verbose else 20)
    print(f"wrote {' and '.join(written)}")
    print("\n".join(lines))
    return 0

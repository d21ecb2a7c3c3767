"""The `whynav` command: one subcommand per job.

Each job's module is imported only when that job runs, so that `whynav explain` does
not pay for the simulator's numba and matplotlib imports.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: subcommand -> (module with add_arguments and main, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "explain": ("services.why.explain_cli", "explain decision records offline (JSON lines out)"),
    "sim": ("services.sim.service", "the Freight simulator service"),
    "controller": ("services.controller.service", "the SemaFORR controller service"),
    "spatial-model": ("services.spatial_model.service", "the spatial-model learner service"),
    "why": ("services.why.service", "the Why explanation service"),
    "ask": ("services.why.ask_cli", "ask the robot why (over Zenoh)"),
    "model": ("services.spatial_model.plot", "draw a learned spatial model"),
    "world": ("services.sim.world_cli", "generate or draw worlds"),
    "router": ("services.ops.router", "the Zenoh router the services join"),
    "secure": (
        "services.ops.secure",
        "make the certificates, passwords and Zenoh configs of a secured deployment",
    ),
    "up": ("services.ops.deploy:up", "start the router and the four services in the background"),
    "down": ("services.ops.deploy:down", "stop what `whynav up` started"),
    "status": ("services.ops.deploy:status", "say what `whynav up` started and what still runs"),
    "demo": ("services.ops.demo", "the whole system on the default world, explained live"),
    "experiment": ("services.experiment.cli", "the paper's evaluation on a world file"),
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; with `only`, just that subcommand's module is imported."""
    parser = argparse.ArgumentParser(
        prog="whynav", description="A SemaFORR robot navigator that explains its decisions."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        sub = commands.add_parser(name, help=help_text, description=help_text)
        if only is None or only == name:
            path, _, job = module_name.partition(":")
            module = importlib.import_module(path)
            suffix = f"_{job}" if job else ""
            getattr(module, f"add{suffix}_arguments")(sub)
            if hasattr(module, f"main{suffix}"):
                sub.set_defaults(run=getattr(module, f"main{suffix}"))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    only = argv[0] if argv and argv[0] in COMMANDS else None
    args = build_parser(only).parse_args(argv)
    try:
        status: int = args.run(args)
    except BrokenPipeError:
        status = 0
    except KeyboardInterrupt:
        status = 130
    return status


if __name__ == "__main__":
    sys.exit(main())

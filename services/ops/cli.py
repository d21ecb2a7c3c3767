"""The `whynav` command: one subcommand per job.

Each job's module is imported only when that job runs, so that `whynav explain` does
not pay for the simulator's numba and matplotlib imports.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from importlib.metadata import PackageNotFoundError, version

from common.exit_codes import DESCRIPTIONS, INTERRUPTED, OK

#: What adds a command's options to its parser.
AddArguments = Callable[[argparse.ArgumentParser], None]
#: What runs a command; its exit code.
Main = Callable[[argparse.Namespace], int]
#: A command's entry points; without a main, its own subcommands set theirs (`run`).
Entry = tuple[AddArguments, Main | None]


class Command:
    """A subcommand: its one-line help, and `load`, which imports its module (only when it is
    the command that runs) and gives its entry points. A plain class: making a NamedTuple's
    would add a fraction of a millisecond to every `whynav`."""

    __slots__ = ("help", "load")

    def __init__(self, help: str, load: Callable[[], Entry]) -> None:
        self.help = help
        self.load = load


def _up() -> Entry:
    from services.ops.deploy import add_up_arguments, main_up

    return add_up_arguments, main_up


def _down() -> Entry:
    from services.ops.deploy import add_down_arguments, main_down

    return add_down_arguments, main_down


def _status() -> Entry:
    from services.ops.deploy import add_status_arguments, main_status

    return add_status_arguments, main_status


def _demo() -> Entry:
    from services.ops.demo import add_arguments, main

    return add_arguments, main


def _ask() -> Entry:
    from services.why.ask_cli import add_arguments, main

    return add_arguments, main


def _chat() -> Entry:
    from services.why.chat_cli import add_arguments, main

    return add_arguments, main


def _explain() -> Entry:
    from services.why.explain_cli import add_arguments, main

    return add_arguments, main


def _understand() -> Entry:
    from services.why.understand_cli import add_arguments, main

    return add_arguments, main


def _experiment() -> Entry:
    from services.experiment.cli import add_arguments, main

    return add_arguments, main


def _keys() -> Entry:
    from services.ops.keys_cli import add_arguments, main

    return add_arguments, main


def _echo() -> Entry:
    from services.ops.echo import add_arguments, main

    return add_arguments, main


def _doctor() -> Entry:
    from services.ops.doctor import add_arguments, main

    return add_arguments, main


def _world() -> Entry:
    from services.sim.world_cli import add_arguments

    return add_arguments, None


def _model() -> Entry:
    from services.spatial_model.plot import add_arguments

    return add_arguments, None


def _log() -> Entry:
    from services.log_export.cli import add_arguments

    return add_arguments, None


def _sim() -> Entry:
    from services.sim.service import add_arguments, main

    return add_arguments, main


def _controller() -> Entry:
    from services.controller.service import add_arguments, main

    return add_arguments, main


def _spatial_model() -> Entry:
    from services.spatial_model.service import add_arguments, main

    return add_arguments, main


def _why() -> Entry:
    from services.why.service import add_arguments, main

    return add_arguments, main


def _dashboard() -> Entry:
    from services.dashboard.service import add_arguments, main

    return add_arguments, main


def _router() -> Entry:
    from services.ops.router import add_arguments, main

    return add_arguments, main


def _secure() -> Entry:
    from services.ops.secure import add_arguments, main

    return add_arguments, main


def _supervise() -> Entry:
    from services.ops.supervisor import add_arguments, main

    return add_arguments, main


#: subcommand -> its help and entry points
COMMANDS: dict[str, Command] = {
    "up": Command("start the router and the services in the background", _up),
    "down": Command("stop what `whynav up` started", _down),
    "status": Command("say what `whynav up` started and what still runs", _status),
    "demo": Command("the whole system on the default world, explained live", _demo),
    "ask": Command("ask the robot why, in your own words or by name", _ask),
    "chat": Command("talk with the robot in the terminal, in your own words", _chat),
    "explain": Command("explain decision records offline (JSON lines out)", _explain),
    "understand": Command("say what questions in free words ask", _understand),
    "experiment": Command("the paper's evaluation on a world file", _experiment),
    "keys": Command("every Zenoh key of a robot and what travels on it", _keys),
    "echo": Command("print the records published on a key as JSON lines", _echo),
    "doctor": Command("check the router, the services and their versions", _doctor),
    "world": Command("generate, import or draw worlds", _world),
    "model": Command("draw a learned spatial model", _model),
    "log": Command("export a run's decision log for Foxglove and MCAP tools", _log),
    "sim": Command("the Freight simulator service", _sim),
    "controller": Command("the SemaFORR controller service", _controller),
    "spatial-model": Command("the spatial-model learner service", _spatial_model),
    "why": Command("the Why explanation service", _why),
    "dashboard": Command("the live view: a web page of the robot and why", _dashboard),
    "router": Command("the Zenoh router the services join", _router),
    "secure": Command(
        "make the certificates, passwords and Zenoh configs of a secured deployment", _secure
    ),
    "supervise": Command("run a deployment's processes (used by up)", _supervise),
}


def whynav_version() -> str:
    try:
        return version("whynav")
    except PackageNotFoundError:  # running from a checkout that was never installed
        return "unknown"


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Every option's default in its help, unless the help already says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "%(default)" not in text
            and "default" not in text
            and action.option_strings
            and default is not None
            and default is not False
            and default is not argparse.SUPPRESS
        ):
            text += " (default: %(default)s)"
        return text


EPILOG = "exit codes:\n" + "\n".join(f"  {code:3d}  {text}" for code, text in DESCRIPTIONS.items())


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; with `only`, just that subcommand's module is imported."""
    parser = argparse.ArgumentParser(
        prog="whynav",
        description="A SemaFORR robot navigator that explains its decisions.",
        formatter_class=HelpFormatter,
        epilog=EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"whynav {whynav_version()}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, command in COMMANDS.items():
        sub = commands.add_parser(
            name,
            help=command.help,
            description=command.help,
            formatter_class=HelpFormatter,
            epilog=EPILOG,
        )
        if only is None or only == name:
            add_arguments, run = command.load()
            add_arguments(sub)
            if run is not None:
                sub.set_defaults(run=run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    only = argv[0] if argv and argv[0] in COMMANDS else "__none__"
    args = build_parser(only).parse_args(argv)
    try:
        status: int = args.run(args)
    except BrokenPipeError:
        status = OK
    except KeyboardInterrupt:
        status = INTERRUPTED
    _leave_promptly(status)
    return status


def _leave_promptly(status: int) -> None:
    """A command is done: if threads Zenoh left behind would hold the interpreter at exit
    (a session not closed after an interruption), leave anyway once they had 2 s. A service
    told to stop has closed everything and has a deadline armed (common/shell.py): it leaves
    now, as the interpreter's own teardown on a busy machine could outlast the deadline and
    turn a clean stop into a kill."""
    if signal.getitimer(signal.ITIMER_REAL)[0] > 0:
        logging.shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    others = [
        t
        for t in threading.enumerate()
        if t is not threading.main_thread() and not t.daemon and t.is_alive()
    ]
    deadline = time.monotonic() + 2.0
    for thread in others:
        thread.join(timeout=max(0.0, deadline - time.monotonic()))
    if any(t.is_alive() for t in others):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)


if __name__ == "__main__":
    sys.exit(main())

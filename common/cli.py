"""The `whynav` command: one subcommand per job."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    from services.why import explain_cli

    parser = argparse.ArgumentParser(
        prog="whynav", description="A SemaFORR robot navigator that explains its decisions."
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    explain = commands.add_parser(
        "explain", help="explain decision records offline (JSON in, JSON lines out)"
    )
    explain_cli.add_arguments(explain)
    explain.set_defaults(run=explain_cli.main)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        status: int = args.run(args)
    except BrokenPipeError:
        status = 0
    except KeyboardInterrupt:
        status = 130
    return status


if __name__ == "__main__":
    sys.exit(main())

"""`whynav router`: the Zenoh router every service joins (a Python session in router mode)."""

from __future__ import annotations

import argparse
import logging

from common.service import open_session, stop_event_on_signals
from common.zenoh_conf import DEFAULT_ROUTER, router_config

log = logging.getLogger("whynav.router")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--listen", action="append", metavar="ENDPOINT",
        help=f"endpoint to listen on (repeatable; default {DEFAULT_ROUTER})",
    )  # fmt: skip
    parser.add_argument(
        "--connect", action="append", default=[], metavar="ENDPOINT",
        help="another router to join, for a deployment across machines (repeatable)",
    )  # fmt: skip


def main(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s router %(levelname)s %(message)s")
    listen = args.listen or [DEFAULT_ROUTER]
    stop = stop_event_on_signals()
    session = open_session(router_config(listen, args.connect))
    try:
        log.info("routing on %s", ", ".join(listen))
        stop.wait()
    finally:
        session.close()
    return 0

"""`whynav router`: the Zenoh router every service joins (a Python session in router mode)."""

from __future__ import annotations

import argparse
import logging
import signal
import threading
from types import FrameType

import zenoh

from common.exit_codes import IN_USE, OK, USAGE
from common.shell import configure_logging, quiet_zenoh_logs
from common.zenoh_conf import DEFAULT_ROUTER, EndpointError, endpoint, router_config

log = logging.getLogger("whynav.router")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--listen", action="append", metavar="ENDPOINT",
        help=f"endpoint to listen on, repeatable (default: {DEFAULT_ROUTER}; loopback only)",
    )  # fmt: skip
    parser.add_argument(
        "--connect", action="append", default=[], metavar="ENDPOINT",
        help="another router to join, for a deployment across machines (repeatable)",
    )  # fmt: skip


def serve(listen: list[str], connect: list[str], stop: threading.Event) -> int:
    """Route until `stop` is set."""
    quiet_zenoh_logs()
    try:
        session = zenoh.open(router_config(listen, connect))
    except zenoh.ZError as e:
        text = str(e)
        if "in use" in text.lower() or "address already" in text.lower():
            log.error("cannot listen on %s: the address is already in use", ", ".join(listen))
            return IN_USE
        log.error("cannot start the router on %s: %s", ", ".join(listen), text.split(" at ")[0])
        return USAGE
    try:
        log.info("routing on %s", ", ".join(listen))
        stop.wait()
    finally:
        session.close()
    log.info("stopped")
    return OK


def main(args: argparse.Namespace) -> int:
    configure_logging("router")
    try:
        listen = [endpoint(e) for e in (args.listen or [DEFAULT_ROUTER])]
        connect = [endpoint(e) for e in args.connect]
    except EndpointError as e:
        log.error("%s", e)
        return USAGE
    stop = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    return serve(listen, connect, stop)

"""`whynav router`: the Zenoh router every service joins (a Python session in router mode).

`--config FILE` starts it from a Zenoh JSON5 file (the secured deployment's `router.json5`:
TLS, users, access control); `--listen` and `--connect`, when also given, replace the file's
endpoints (a flag on the command line beats a file)."""

from __future__ import annotations

import argparse
import json
import logging
import sys

import zenoh

from common.service import open_session, stop_event_on_signals
from common.zenoh_conf import (
    DEFAULT_ROUTER,
    ZenohConfigError,
    config_file,
    load_config,
    router_config,
    zenoh_message,
)

log = logging.getLogger("whynav.router")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--listen", action="append", metavar="ENDPOINT",
        help=f"endpoint to listen on (repeatable; default {DEFAULT_ROUTER}; "
        "with --config, replaces the file's)",
    )  # fmt: skip
    parser.add_argument(
        "--connect", action="append", metavar="ENDPOINT",
        help="another router to join, for a deployment across machines (repeatable; "
        "with --config, replaces the file's)",
    )  # fmt: skip
    parser.add_argument(
        "--config", metavar="FILE", type=config_file,
        help="start from this Zenoh JSON5 configuration (mode must be router or unset)",
    )  # fmt: skip


def configure(args: argparse.Namespace) -> zenoh.Config:
    """The router's configuration from the flags; ZenohConfigError if the file is unfit."""
    if args.config is None:
        return router_config(args.listen or [DEFAULT_ROUTER], args.connect)
    conf = load_config(args.config)
    mode = json.loads(conf.get_json("mode"))
    if mode not in (None, "router"):
        raise ZenohConfigError(f"{args.config}: mode is {mode!r}; a router needs 'router'")
    conf.insert_json5("mode", json.dumps("router"))
    if args.listen:
        conf.insert_json5("listen/endpoints", json.dumps(args.listen))
    if args.connect:
        conf.insert_json5("connect/endpoints", json.dumps(args.connect))
    return conf


def main(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s router %(levelname)s %(message)s")
    try:
        conf = configure(args)
        listen = json.loads(conf.get_json("listen/endpoints"))
        stop = stop_event_on_signals()
        session = open_session(conf)
    except ZenohConfigError as e:
        print(f"whynav router: {e}", file=sys.stderr)
        return 2
    except zenoh.ZError as e:
        print(f"whynav router: cannot start: {zenoh_message(e)}", file=sys.stderr)
        return 1
    try:
        where = listen if isinstance(listen, list) else listen.get("router", [])
        source = f" (config {args.config})" if args.config else ""
        log.info("routing on %s%s", ", ".join(where) or "no endpoint", source)
        stop.wait()
    finally:
        session.close()
    return 0

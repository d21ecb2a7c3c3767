"""Command-line flags -> zenoh.Config: services are clients of one router, scouting off."""

from __future__ import annotations

import argparse
import json

import zenoh

from common.keys import DEFAULT_ROBOT

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"


def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--router",
        default=DEFAULT_ROUTER,
        metavar="ENDPOINT",
        help=f"the Zenoh router to join (default {DEFAULT_ROUTER})",
    )
    parser.add_argument("--robot", default=DEFAULT_ROBOT, help="robot name (key prefix)")


def client_config(router: str) -> zenoh.Config:
    """A client session that talks only to `router`; no multicast or gossip scouting."""
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("client"))
    conf.insert_json5("connect/endpoints", json.dumps([router]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    return conf


def router_config(listen: list[str], connect: list[str] | None = None) -> zenoh.Config:
    """A router listening on `listen` (and joining other routers in `connect`)."""
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("router"))
    conf.insert_json5("listen/endpoints", json.dumps(listen))
    conf.insert_json5("connect/endpoints", json.dumps(connect or []))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    return conf

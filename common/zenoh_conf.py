"""Command-line flags -> zenoh.Config: services are clients of one router, scouting off.

`--config FILE` opens the session from a Zenoh JSON5 file instead (TLS, user/password, any
other Zenoh setting). When both are given, the file is the base and `--router` replaces its
connect endpoints: a flag on the command line beats a file, as it does in most tools."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import zenoh

from common.keys import DEFAULT_ROBOT

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"
#: Zenoh's errors end with the Rust source location they were raised at.
_RUST_LOCATION = re.compile(r"\s+at /\S+\.rs:\d+\.?")


class ZenohConfigError(ValueError):
    """A Zenoh configuration file that cannot be used; the message names file and field."""


def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--router",
        metavar="ENDPOINT",
        help=f"the Zenoh router to join (default {DEFAULT_ROUTER}; "
        "with --config, replaces the file's connect endpoints)",
    )
    parser.add_argument(
        "--config",
        metavar="FILE",
        type=config_file,
        help="open the Zenoh session from this JSON5 configuration (TLS, user/password, ...); "
        "mode defaults to client",
    )
    parser.add_argument("--robot", default=DEFAULT_ROBOT, help="robot name (key prefix)")


def zenoh_message(error: Exception) -> str:
    """Zenoh's error text without the Rust source location."""
    return _RUST_LOCATION.sub("", str(error)).strip()


def load_config(path: Path) -> zenoh.Config:
    """The Zenoh configuration in `path` (.json5, .json or .yaml), or ZenohConfigError."""
    if not path.is_file():
        raise ZenohConfigError(f"{path}: no such file")
    try:
        return zenoh.Config.from_file(str(path))
    except zenoh.ZError as e:
        raise ZenohConfigError(f"{path}: {zenoh_message(e)}") from None


def config_file(text: str) -> Path:
    """argparse type for --config: the file must load as a Zenoh configuration, so that a bad
    file is an error at the command line rather than a traceback later."""
    path = Path(text)
    try:
        load_config(path)
    except ZenohConfigError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return path


def session_config(args: argparse.Namespace) -> zenoh.Config:
    """The client session the flags ask for: `--config` (mode client unless the file says
    otherwise; `--router`, when also given, replacing its connect endpoints), else a plain
    client of `--router`."""
    path: Path | None = getattr(args, "config", None)
    router: str | None = getattr(args, "router", None)
    if path is None:
        return client_config(router or DEFAULT_ROUTER)
    conf = load_config(path)
    if json.loads(conf.get_json("mode")) is None:
        conf.insert_json5("mode", json.dumps("client"))
    if router:
        conf.insert_json5("connect/endpoints", json.dumps([router]))
    return conf


def router_of(args: argparse.Namespace) -> str:
    """Where the session of `args` connects, for messages: the endpoint(s), and the file."""
    path: Path | None = getattr(args, "config", None)
    router: str | None = getattr(args, "router", None)
    if path is None:
        return router or DEFAULT_ROUTER
    endpoints = [router] if router else connect_endpoints(load_config(path))
    return f"{', '.join(endpoints) or 'no endpoint'} (config {path})"


def connect_endpoints(conf: zenoh.Config) -> list[str]:
    """The connect endpoints of `conf`: a list, or per-mode lists (Zenoh accepts both)."""
    value = json.loads(conf.get_json("connect/endpoints"))
    if isinstance(value, dict):
        mode = json.loads(conf.get_json("mode")) or "client"
        value = value.get(mode, [])
    return [str(endpoint) for endpoint in value or []]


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

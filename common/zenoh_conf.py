"""Command-line flags -> zenoh.Config: services are clients of one router, scouting off.

Endpoints are written as Zenoh writes them (`tcp/127.0.0.1:7447`); people often leave out the
protocol, so `HOST:PORT` (and a bare `PORT`, meaning loopback) is read as TCP.
"""

from __future__ import annotations

import argparse
import ipaddress
import json
import re
from dataclasses import dataclass

import zenoh

from common.keys import DEFAULT_ROBOT, Keys

DEFAULT_PORT = 7447
DEFAULT_ROUTER = f"tcp/127.0.0.1:{DEFAULT_PORT}"
PROTOCOLS = ("tcp", "tls", "udp", "quic", "ws", "unixsock-stream")
#: How long a service waits for its router at start before it gives up (s).
DEFAULT_ROUTER_WAIT = 60.0
_HOST = re.compile(r"^(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+)$")


class EndpointError(ValueError):
    """An endpoint that cannot be a Zenoh locator, with what a right one looks like."""


def endpoint(text: str) -> str:
    """`tcp/HOST:PORT` from what a person types: `tcp/h:p`, `h:p` or a bare port."""
    given = text.strip()
    if given.isdigit():
        given = f"127.0.0.1:{given}"
    protocol, sep, address = given.partition("/")
    if not sep:
        protocol, address = "tcp", given
    if protocol not in PROTOCOLS:
        raise EndpointError(
            f"{text!r}: unknown protocol {protocol!r}; write tcp/HOST:PORT (or HOST:PORT)"
        )
    if protocol == "unixsock-stream":
        return f"{protocol}/{address}"
    host, colon, port = address.rpartition(":")
    if not colon or not port.isdigit() or not 0 < int(port) < 65536 or not _HOST.match(host):
        raise EndpointError(
            f"{text!r} is not an endpoint; write tcp/HOST:PORT, e.g. {DEFAULT_ROUTER}"
        )
    if host.startswith("["):
        try:
            ipaddress.IPv6Address(host[1:-1])
        except ValueError:
            raise EndpointError(f"{text!r}: {host} is not an IPv6 address") from None
    return f"{protocol}/{host}:{int(port)}"


def _endpoint_argument(text: str) -> str:
    try:
        return endpoint(text)
    except EndpointError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def robot_name(text: str) -> str:
    """A robot name usable as a key segment (argparse type)."""
    try:
        Keys(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


@dataclass(frozen=True)
class ZenohOptions:
    """Where a process finds its router and under which robot it works."""

    router: str = DEFAULT_ROUTER
    robot: str = DEFAULT_ROBOT
    #: How long to wait for the router at start (s).
    router_wait: float = DEFAULT_ROUTER_WAIT

    @property
    def keys(self) -> Keys:
        return Keys(self.robot)

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> ZenohOptions:
        return cls(router=args.router, robot=args.robot,
                   router_wait=getattr(args, "router_wait", DEFAULT_ROUTER_WAIT))  # fmt: skip

    def config(self) -> zenoh.Config:
        return client_config(self.router)


def add_zenoh_arguments(parser: argparse.ArgumentParser, *, service: bool = False) -> None:
    parser.add_argument(
        "--router", default=DEFAULT_ROUTER, type=_endpoint_argument, metavar="ENDPOINT",
        help="the Zenoh router to join: tcp/HOST:PORT, or HOST:PORT (default: %(default)s)",
    )  # fmt: skip
    parser.add_argument(
        "--robot", default=DEFAULT_ROBOT, type=robot_name,
        help="robot name, the key prefix whynav/ROBOT/... (default: %(default)s)",
    )  # fmt: skip
    if service:
        parser.add_argument(
            "--router-wait", type=float, default=DEFAULT_ROUTER_WAIT, metavar="S",
            help="seconds to wait for the router at start before giving up (default: %(default)s)",
        )  # fmt: skip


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

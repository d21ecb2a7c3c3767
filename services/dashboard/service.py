"""`whynav dashboard`: the companion's live view, a web page that shows the robot, its
reasons and answers a click (docs/dashboard.md).

A Shell-shaped service: it subscribes to what the robot publishes (handing every sample to a
mailbox, never waiting in a callback), asks the services for what is not published (the
world, the run, the task events, the model, the occupancy grid; the answers to the page's
questions), and serves the page on loopback from its own event loop. It publishes nothing."""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import errno
import ipaddress
import logging
import socket
import threading
from collections.abc import Callable
from pathlib import Path

import zenoh

from common.actions import action_set
from common.exit_codes import FAILED, IN_USE, NO_ROUTER, OK, USAGE
from common.shell import NoRouter, Shell, Stopped, configure_logging, no_router_message
from common.units import positive
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.dashboard.asks import ZenohAsks
from services.dashboard.auth import PasswordError, ensure_password
from services.dashboard.hosts import Hosts, http_name
from services.dashboard.live import LiveView
from services.dashboard.mailbox import Mailbox
from services.dashboard.sockets import ACK_TIMEOUT
from services.dashboard.views import action_words
from services.dashboard.web import LiveServer
from services.why.profile import load_profile

log = logging.getLogger("whynav.dashboard")
#: Samples waiting for the web side at most (beyond it the oldest are dropped and counted).
MAILBOX_CAPACITY = 5_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser, service=True)
    parser.add_argument(
        "--http",
        type=int,
        default=0,
        metavar="PORT",
        help="the page's port (default 0: a free one, said in the log)",
    )
    parser.add_argument(
        "--http-host",
        default="127.0.0.1",
        metavar="ADDRESS",
        help="the address the page is served on (default: %(default)s, this machine only; "
        "0.0.0.0 for every interface: give --password-file then)",
    )
    parser.add_argument(
        "--http-name",
        action="append",
        default=[],
        type=http_name,
        metavar="NAME",
        help="a host name the page answers to besides its addresses and localhost (repeat for "
        "more); any other name is refused, as a DNS-rebinding attack would use one",
    )
    parser.add_argument(
        "--ack-timeout",
        type=positive,
        default=ACK_TIMEOUT,
        metavar="S",
        help="close a page that leaves what it was sent unacknowledged this long (s); it "
        "reconnects on its own (default: %(default)s)",
    )
    parser.add_argument(
        "--password-file",
        type=Path,
        metavar="FILE",
        help="ask for the password in FILE before showing the page (made on first use, 0600)",
    )


def bind(host: str, port: int) -> socket.socket:
    """The page's listening socket, bound now so that a taken port is said at once."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except BaseException:
        sock.close()
        raise
    sock.listen(128)
    sock.setblocking(False)
    return sock


def url_of(sock: socket.socket, host: str) -> str:
    port = sock.getsockname()[1]
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else "[::1]" if host == "::" else host
    if ":" in shown and not shown.startswith("["):
        shown = f"[{shown}]"
    return f"http://{shown}:{port}/"


def _check_host(text: str) -> str | None:
    """An error message for an --http-host that is no address, else None."""
    try:
        ipaddress.ip_address(text)
    except ValueError:
        if text != "localhost":
            return f"--http-host: {text[:60]!r} is not an IP address (or localhost)"
    return None


def main(args: argparse.Namespace) -> int:
    configure_logging("dashboard")
    problem = _check_host(args.http_host)
    if problem is None and not 0 <= args.http < 65536:
        problem = f"--http: {args.http} is not a port (0-65535; 0 picks a free one)"
    if problem:
        log.error("%s", problem)
        return USAGE
    password = None
    if args.password_file is not None:
        try:
            password = ensure_password(args.password_file)
        except (PasswordError, OSError) as e:
            log.error("%s", e)
            return USAGE
    elif args.http_host not in ("127.0.0.1", "localhost", "::1"):
        log.warning(
            "serving on %s without a password: anyone who reaches it sees the robot "
            "(give --password-file)",
            args.http_host,
        )
    try:
        sock = bind(args.http_host, args.http)
    except OSError as e:
        taken = e.errno == errno.EADDRINUSE
        log.error(
            "cannot serve the page on %s:%d: %s",
            args.http_host,
            args.http,
            "the port is in use (choose another with --http, or 0)" if taken else e.strerror,
        )
        return IN_USE if taken else USAGE
    try:
        with Shell("dashboard", ZenohOptions.from_args(args)) as shell:
            hosts = Hosts(frozenset(args.http_name))
            return serve(shell, sock, args.http_host, password, hosts, args.ack_timeout)
    except NoRouter as e:
        log.error("%s", no_router_message(str(e)))
        return NO_ROUTER
    except Stopped:
        log.info("stopped")
        return OK
    finally:
        sock.close()


def make_live() -> LiveView:
    profile = load_profile("paper")
    names = profile.actions.names
    ing = {name: profile.ing(name) for name in names}
    base = {name: profile.base(name) for name in names}
    return LiveView(words=ing, actions=action_words(action_set("paper"), ing, base))


#: States the sim/state ring holds for its thread at most (a full ring lets the oldest go).
RING = 1_000


class Feeds:
    """The live view's subscriptions, each sample only put in the mailbox (the web side takes
    it from there), all declared once at the start: `sim/state` through a Zenoh ring and a
    thread of its own that passes it on only while a page is open. (Declaring it when a page
    opened, from the web side, while the other callbacks ran, once left the service deaf to
    SIGTERM for 10 s.)"""

    def __init__(self, shell: Shell, mailbox: Mailbox) -> None:
        self.shell = shell
        self.mailbox = mailbox
        self._watching = threading.Event()
        #: The newest sim/state heard, as it came: where the robot is now, for a page that
        #: opens while nothing moves (after the mission, say).
        self._last_state: bytes | None = None
        keys = shell.keys
        declare = shell.session.declare_subscriber
        self._subscribers = [
            declare(keys.spatial_update, self._latest("model")),
            declare(keys.crowd_update, self._latest("crowd")),
            # everyone on the floor, after every action: only the newest is kept
            declare(keys.sim_people_truth, self._latest("people")),
            declare(keys.controller_decision, self._each("decision")),
            declare(keys.why_explanation, self._each("explanation")),
            declare(keys.controller_task, self._each("task")),
        ]
        state = declare(keys.sim_state, zenoh.handlers.RingChannel(RING))

        def drain_state() -> None:
            while True:
                try:
                    sample = state.recv()
                except Exception:  # the session closed
                    return
                payload = sample.payload.to_bytes()
                self._last_state = payload
                if self._watching.is_set():
                    mailbox.put_latest("state", payload)

        threading.Thread(target=drain_state, name="dashboard:state", daemon=True).start()

    def _latest(self, kind: str) -> Callable[[zenoh.Sample], None]:
        return lambda sample: self.mailbox.put_latest(kind, sample.payload.to_bytes())

    def _each(self, kind: str) -> Callable[[zenoh.Sample], None]:
        return lambda sample: self.mailbox.put(kind, sample.payload.to_bytes())

    def watch_state(self, on: bool) -> None:
        """Pass sim/state on, or stop (called from the web side's thread)."""
        if on:
            self._watching.set()
            last = self._last_state
            if last is not None:
                self.mailbox.put_latest("state", last)
        else:
            self._watching.clear()

    def close(self) -> None:
        self._watching.clear()
        for subscriber in self._subscribers:
            subscriber.undeclare()


def serve(
    shell: Shell,
    sock: socket.socket,
    host: str,
    password: str | None,
    hosts: Hosts,
    ack_timeout: float = ACK_TIMEOUT,
) -> int:
    """Subscribe, start the web side, announce, serve until stopped."""
    mailbox = Mailbox(MAILBOX_CAPACITY)
    feeds = Feeds(shell, mailbox)
    asks = dataclasses.replace(ZenohAsks(shell).sources(), watch_state=feeds.watch_state)
    server = LiveServer(
        make_live(), mailbox, asks, sock, password=password, hosts=hosts, ack_timeout=ack_timeout
    )
    ready = threading.Event()
    failed: list[BaseException] = []

    def web() -> None:
        try:
            asyncio.run(server.serve(ready))
        except BaseException as e:
            failed.append(e)
            ready.set()
            raise

    shell.worker(web, "dashboard-web")
    ready.wait(30.0)
    if failed or not ready.is_set():
        log.error("the web side did not start%s", f": {failed[0]}" if failed else "")
        return FAILED
    shell.announce()
    log.info(
        "the live view is at %s (robot %s, router %s)%s",
        url_of(sock, host),
        shell.keys.robot,
        shell.options.where(),
        " with a password" if password else "",
    )
    try:
        shell.run()
    finally:
        server.request_stop()
        feeds.close()
    if mailbox.dropped:
        log.info("%d samples were dropped while the page side was behind", mailbox.dropped)
    log.info("stopped")
    return OK

"""The one shape every service has around its pure core.

A `Shell` opens the Zenoh session once the router answers (waiting for it, bounded and
logged, so a service may start before its router), serves keys on worker threads, hands
subscribed samples to workers through bounded inboxes (Zenoh callbacks never do the work),
publishes, announces the service with a liveliness token, and owns the shutdown: on SIGINT
or SIGTERM every wait is cancelled and the process is gone within `STOP_DEADLINE` seconds,
whatever it was waiting for.
"""

from __future__ import annotations

import logging
import os
import platform
import queue
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from importlib import metadata
from types import FrameType, TracebackType
from typing import Any, Generic, TypeVar

import msgspec
import zenoh

from common.exit_codes import NO_ROUTER, OK
from common.heap import keep_start_up
from common.keys import parameters_of
from common.priority import run_normally
from common.records import ErrorReply
from common.requests import (
    JSON,
    MAX_PAYLOAD,
    Handler,
    Reply,
    Request,
    error_payload,
    parse_parameters,
)
from common.validation import RecordError
from common.zenoh_conf import ZenohOptions

T = TypeVar("T")
log = logging.getLogger("whynav")

#: After SIGTERM a service is gone within this many seconds.
STOP_DEADLINE = 2.0
#: What a clean shutdown may take before the process exits anyway.
_GRACE = 1.5
_errors = msgspec.json.Encoder()


class Stopped(Exception):
    """The service was asked to stop while it waited."""


class NoRouter(ConnectionError):
    """No Zenoh router answered at the endpoint."""


def quiet_zenoh_logs(level: str = "warn") -> None:
    """Keep the logging of Zenoh's Rust core at `level` unless RUST_LOG says otherwise (the
    services keep its warnings in their logs; a person's commands only its errors)."""
    zenoh.init_log_from_env_or(level)


def open_client(config: zenoh.Config, router: str, *, logs: str = "warn") -> zenoh.Session:
    """A session, or NoRouter with a message a person can act on."""
    quiet_zenoh_logs(logs)
    try:
        return zenoh.open(config)
    except zenoh.ZError as e:
        if "Unable to connect" in str(e) or "connect" in str(e).lower():
            raise NoRouter(router) from None
        raise


def no_router_message(router: str) -> str:
    port = router.rpartition(":")[2]
    hint = f"deploy/up.sh --port {port}" if port.isdigit() else "deploy/up.sh"
    secured = f"runs/up-{port}/secure/companion.json5" if port.isdigit() else "ROLE.json5"
    return (
        f"no whynav router at {router}: start one with {hint} (or give --router "
        f"ENDPOINT; a secured one needs --config {secured})"
    )


def to_request(query: zenoh.Query) -> Request:
    payload = query.payload
    return Request(
        key=str(query.key_expr),
        parameters=parse_parameters(str(query.parameters)),
        payload=None if payload is None else payload.to_bytes(),
        encoding=str(query.encoding) if payload is not None else "",
    )


def answer(
    query: zenoh.Query, handler: Handler, name: str, accepted: frozenset[str] | None = None
) -> None:
    """Reply to one query, always: a RecordError becomes its error reply, a bug `internal`.
    A selector parameter the queryable does not take (`accepted`; Zenoh's own begin with
    `_`) is refused, named, as a bad value is: a misspelt one must not be ignored."""
    try:
        request = to_request(query)
        if request.payload is not None and len(request.payload) > MAX_PAYLOAD:
            raise RecordError(
                "payload_too_large",
                f"payload: {len(request.payload)} bytes; the limit is {MAX_PAYLOAD}",
                "payload",
            )
        if accepted is not None:
            check_parameters(request, accepted, name.rpartition(":")[2])
        result = handler(request)
        for reply in result if isinstance(result, list) else [result]:
            query.reply(query.key_expr, reply.payload, encoding=reply.encoding)
    except RecordError as e:
        query.reply_err(error_payload(e), encoding=JSON)
    except Exception as e:  # a bug must not leave the querier hanging
        log.exception("%s: query failed", name)
        crash = ErrorReply(error="internal", message=f"{type(e).__name__}: {e}"[:300])
        query.reply_err(_errors.encode(crash), encoding=JSON)
    finally:
        query.drop()


def timed_out(reply: zenoh.Reply) -> bool:
    """The error reply Zenoh itself gives a query no queryable answered in time (a frozen or
    swamped service), as opposed to a service's own error reply."""
    return reply.err is not None and reply.err.payload.to_bytes() == b"Timeout"


def check_parameters(request: Request, accepted: frozenset[str], key: str) -> None:
    """RecordError `unknown_parameter` naming the first parameter of a query on `key` (short,
    `sim/reset`) not in `accepted`."""
    unknown = sorted(p for p in request.parameters if p not in accepted and not p.startswith("_"))
    if unknown:
        takes = ", ".join(sorted(accepted)) if accepted else "no parameters"
        shown = unknown[0][:40]
        raise RecordError(
            "unknown_parameter", f"{shown}: {key} takes no such parameter (it takes {takes})", shown
        )


class Inbox(Generic[T]):
    """A bounded hand-over from Zenoh callbacks to one worker: `offer` never blocks (a full
    inbox drops and counts, so a flood cannot stall Zenoh or grow memory)."""

    def __init__(self, name: str, capacity: int) -> None:
        self.name = name
        self._queue: queue.Queue[T] = queue.Queue(maxsize=capacity)
        self.dropped = 0

    def offer(self, item: T) -> None:
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            self.dropped += 1
            if self.dropped in (1, 10, 100) or self.dropped % 1000 == 0:
                log.warning("%s: inbox full, %d messages dropped so far", self.name, self.dropped)

    def take(self, stop: threading.Event, timeout: float = 0.25) -> T | None:
        """The next item, or None once `stop` is set (checked every `timeout` s)."""
        while not stop.is_set():
            try:
                return self._queue.get(timeout=timeout)
            except queue.Empty:
                continue
        return None

    def get(self, timeout: float) -> T | None:
        """The next item, or None if none came within `timeout` s."""
        try:
            return self._queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def drain(self) -> list[T]:
        """Whatever is waiting now, without blocking."""
        items: list[T] = []
        while True:
            try:
                items.append(self._queue.get_nowait())
            except queue.Empty:
                return items


class Shell:
    """One service's Zenoh side; use as `with Shell(...) as shell:` from the main thread."""

    def __init__(
        self,
        name: str,
        options: ZenohOptions,
        *,
        config: zenoh.Config | None = None,
        handle_signals: bool = True,
    ) -> None:
        self.name = name
        self._handle_signals = handle_signals
        self.options = options
        self.keys = options.keys
        self.stop = threading.Event()
        self._config = config
        self._session: zenoh.Session | None = None
        self._threads: list[threading.Thread] = []
        self._declared: list[zenoh.Subscriber[Any] | zenoh.LivelinessToken] = []
        self._cancels: set[zenoh.CancellationToken] = set()
        self._lock = threading.Lock()
        self.log = logging.getLogger(f"whynav.{name}")

    # ----------------------------------------------------------------- lifetime

    def __enter__(self) -> Shell:
        if self._handle_signals and threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, self._on_signal)
        self._session = self._open()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def session(self) -> zenoh.Session:
        if self._session is None:
            raise RuntimeError("the shell is not open")
        return self._session

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        if not self.stop.is_set():
            self.log.info("stopping (%s)", signal.Signals(signum).name)
            self.request_stop()
            watchdog = threading.Timer(_GRACE, _exit_now, args=(self.name,))
            watchdog.daemon = True
            watchdog.start()
            # The last resort needs no Python: should a call hold the interpreter so that
            # the watchdog cannot run, the kernel's alarm (default action: terminate) ends
            # the process before the deadline all the same.
            signal.signal(signal.SIGALRM, signal.SIG_DFL)
            signal.setitimer(signal.ITIMER_REAL, STOP_DEADLINE - 0.1)

    def request_stop(self) -> None:
        """Stop: every wait of this shell returns (or raises Stopped) at once."""
        self.stop.set()
        with self._lock:
            cancels = list(self._cancels)
        for token in cancels:
            token.cancel()

    def _open(self) -> zenoh.Session:
        """Open the session, waiting (bounded, logged, interruptible) for the router."""
        router, wait = self.options.router, self.options.router_wait
        config = self._config or self.options.config()
        deadline = time.monotonic() + wait
        said = 0.0
        while True:
            try:
                return open_client(config, router)
            except NoRouter:
                now = time.monotonic()
                if now >= deadline:
                    raise NoRouter(router) from None
                if now - said >= 5.0:
                    self.log.info(
                        "waiting for the router at %s (%.0f s left)", router, deadline - now
                    )
                    said = now
                if self.stop.wait(0.25):
                    raise Stopped from None
                config = self._config or self.options.config()  # a config is used up by open

    def run(self) -> None:
        """Serve until SIGINT/SIGTERM or `request_stop()` (from a worker)."""
        self.stop.wait()

    def close(self) -> None:
        """The shutdown order: stop waits, withdraw the token (others see us go first),
        undeclare, let workers finish, close the session, join the query workers."""
        self.request_stop()
        for item in reversed(self._declared):
            with suppress(Exception):  # already gone with the session
                item.undeclare()
        self._declared.clear()
        deadline = time.monotonic() + _GRACE / 2
        for thread in self._threads:
            if thread.name.startswith("query:"):
                continue
            thread.join(timeout=max(0.0, deadline - time.monotonic()))
        if self._session is not None:
            self._session.close()
        for thread in self._threads:
            thread.join(timeout=max(0.05, deadline - time.monotonic()))
        self._session = None

    # ----------------------------------------------------------------- threads

    def worker(self, target: Callable[[], None], name: str) -> threading.Thread:
        """A thread of the service's own work; an exception stops the service, logged."""

        def run() -> None:
            try:
                target()
            except Stopped:
                pass
            except Exception:
                self.log.exception("%s failed; stopping", name)
                self.request_stop()

        thread = threading.Thread(target=run, name=name, daemon=True)
        self._threads.append(thread)
        thread.start()
        return thread

    # ----------------------------------------------------------------- Zenoh resources

    def serve(self, key: str, handler: Handler, *, workers: int = 2, ahead: bool = False) -> None:
        """Answer every query on `key` with `handler`, on `workers` threads, so that one slow
        request does not hold the others. Only an `ahead` key (one of the robot's control
        loop) keeps the priority the service may have raised (common/priority.py)."""
        queryable = self.session.declare_queryable(key)
        short = f"{key.rsplit('/', 2)[-2]}/{key.rsplit('/', 1)[-1]}"
        label = f"{self.name}:{short}"
        accepted = parameters_of(key)
        if accepted is None:
            raise ValueError(f"{key}: not a queryable of the key table (common/data/keys.toml)")

        def work() -> None:
            if not ahead:
                run_normally()
            while True:
                try:
                    query = queryable.recv()
                except Exception:  # the queryable was undeclared or its session closed
                    return
                answer(query, handler, label, accepted)

        for i in range(workers):
            thread = threading.Thread(target=work, name=f"query:{label}:{i}", daemon=True)
            self._threads.append(thread)
            thread.start()

    def subscribe(
        self, key: str, inbox: Inbox[tuple[str, bytes]], kind: str, capacity: int = 5_000
    ) -> None:
        """Hand every sample on `key` to `inbox` as (kind, payload bytes). Zenoh queues the
        samples in a ring of its own, without waiting for this process's interpreter, so a
        busy service never slows whoever publishes (a full ring lets the oldest go: the
        services fetch what they missed from the controller's log)."""
        subscriber = self.session.declare_subscriber(key, zenoh.handlers.RingChannel(capacity))

        def drain() -> None:
            while True:
                try:
                    sample = subscriber.recv()
                except Exception:  # undeclared, or the session closed
                    return
                inbox.offer((kind, sample.payload.to_bytes()))

        thread = threading.Thread(target=drain, name=f"query:sub:{kind}", daemon=True)
        self._threads.append(thread)
        thread.start()
        self._declared.append(subscriber)

    def publisher(self, key: str, *, lossless: bool = True) -> zenoh.Publisher:
        """A publisher; `lossless` ones wait rather than drop a sample when the network is
        congested (Zenoh's default drops)."""
        control = zenoh.CongestionControl.BLOCK if lossless else zenoh.CongestionControl.DROP
        return self.session.declare_publisher(key, congestion_control=control)

    def announce(self) -> None:
        """Declare `alive/<name>` (the service is ready) and serve `<name>/info`; what it
        made to start is kept out of the garbage collector's way from now on."""
        keep_start_up()
        info = _encode_info(self.name)
        self.serve(self.keys.info(self.name), lambda request: Reply(info, JSON), workers=1)
        self._declared.append(self.session.liveliness().declare_token(self.keys.alive(self.name)))

    # ----------------------------------------------------------------- asking others

    @contextmanager
    def _cancellable(self) -> Iterator[zenoh.CancellationToken]:
        token = zenoh.CancellationToken()
        with self._lock:
            self._cancels.add(token)
        try:
            if self.stop.is_set():
                token.cancel()
            yield token
        finally:
            with self._lock:
                self._cancels.discard(token)

    def get(
        self,
        selector: str,
        *,
        payload: bytes | None = None,
        timeout: float = 10.0,
        meanwhile: Callable[[], None] | None = None,
    ) -> list[zenoh.Reply]:
        """Every reply to a query; cut short (Stopped) when the service is asked to stop.
        `meanwhile` runs once the query is sent, before the replies are awaited."""
        if self.stop.is_set():
            raise Stopped
        try:
            with self._cancellable() as cancel:
                pending = self.session.get(
                    selector, payload=payload, timeout=timeout, cancellation_token=cancel
                )
                if meanwhile is not None:
                    meanwhile()
                replies = list(pending)
        except zenoh.ZError:
            if self.stop.is_set():  # cancelled because the service is stopping
                raise Stopped from None
            raise
        if self.stop.is_set():
            raise Stopped
        return replies

    def alive(self, service: str, timeout: float = 0.5) -> bool:
        """Whether `service`'s liveliness token is present now."""
        try:
            with self._cancellable() as cancel:
                replies = self.session.liveliness().get(
                    self.keys.alive(service), timeout=timeout, cancellation_token=cancel
                )
                found = any(reply.ok is not None for reply in replies)
        except zenoh.ZError:
            if self.stop.is_set():
                raise Stopped from None
            raise
        if self.stop.is_set():
            raise Stopped
        return found

    def wait_for(self, service: str, timeout: float | None = None, *, what: str = "") -> bool:
        """Wait until `service` is alive (logged every 5 s); False after `timeout` s (None:
        until stopped). Raises Stopped if the service is asked to stop meanwhile."""
        deadline = None if timeout is None else time.monotonic() + timeout
        said = time.monotonic()
        self.log.info("waiting for %s (%s)", what or service, self.keys.alive(service))
        while True:
            if self.alive(service):
                return True
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                return False
            if now - said >= 5.0:
                self.log.info("still waiting for %s", what or service)
                said = now
            if self.stop.wait(0.2):
                raise Stopped


def wait_for_token(session: zenoh.Session, key: str, timeout: float) -> bool:
    """True once a liveliness token matching `key` is present; False after `timeout` s (for
    clients; a Shell's own `wait_for` also stops when the service is told to)."""
    deadline = time.monotonic() + timeout
    while True:
        replies = session.liveliness().get(key, timeout=1.0)
        if any(reply.ok is not None for reply in replies):
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.1)  # between liveliness queries


def package_version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "unknown"


def _encode_info(service: str) -> bytes:
    """What `whynav doctor` shows of a running service."""
    return _errors.encode(
        {
            "service": service,
            "version": package_version("whynav"),
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": time.time(),
            "python": platform.python_version(),
            "zenoh": package_version("eclipse-zenoh"),
        }
    )


def _exit_now(name: str) -> None:
    """The shutdown took longer than it may: leave now (the logs are flushed first)."""
    logging.getLogger(f"whynav.{name}").warning("shutdown took too long; exiting now")
    for stream in (sys.stdout, sys.stderr):
        with suppress(Exception):
            stream.flush()
    os._exit(0)


def run_service(name: str, options: ZenohOptions, body: Callable[[Shell], int | None]) -> int:
    """A service's whole life: its shell opened (waiting for the router), `body(shell)` run
    until it returns or the service is told to stop, everything closed in order. An expected
    end is said in one line; the exit code is body's (OK if it returns None)."""
    logger = logging.getLogger(f"whynav.{name}")
    try:
        with Shell(name, options) as shell:
            status = body(shell)
    except NoRouter as e:
        logger.error("%s", no_router_message(str(e)))
        return NO_ROUTER
    except Stopped:
        status = None
    logger.info("stopped")
    return OK if status is None else status


def configure_logging(service: str) -> None:
    logging.basicConfig(
        level=logging.INFO, format=f"%(asctime)s {service} %(levelname)s %(message)s"
    )

"""The live view's web side (aiohttp on one asyncio loop), put together from its three parts:
`keep_up.py` keeps the live view up with the robot (the mailbox drained into it, what is not
published asked for), `gate.py` is the HTTP side (every request's checks and headers, the
assets, the login), and `sockets.py` serves one WebSocket per open page. Blocking calls, the
questions to Why among them, run on one bounded pool of worker threads."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import socket
import threading
from concurrent.futures import ThreadPoolExecutor

from aiohttp import web
from aiohttp.http_exceptions import HttpProcessingError

from services.dashboard.gate import MAX_BODY, Gate
from services.dashboard.hosts import Hosts
from services.dashboard.keep_up import KeepUp, Sources
from services.dashboard.live import LiveView
from services.dashboard.mailbox import Mailbox
from services.dashboard.sockets import ACK_TIMEOUT, ASKS_IN_ALL, Sockets


class LiveServer:
    """Serves `live` on `sock`, kept up from `mailbox` and `sources`."""

    def __init__(
        self,
        live: LiveView,
        mailbox: Mailbox,
        sources: Sources,
        sock: socket.socket,
        *,
        password: str | None = None,
        hosts: Hosts | None = None,
        ack_timeout: float = ACK_TIMEOUT,
    ) -> None:
        self.sock = sock
        self.pool = ThreadPoolExecutor(
            max_workers=ASKS_IN_ALL // 2 + 1, thread_name_prefix="dashboard-ask"
        )
        self.gate = Gate(password, hosts or Hosts())
        self.keep_up = KeepUp(
            live,
            mailbox,
            sources,
            self.pool,
            news=lambda: self.sockets.wake(),
            watched=lambda: bool(self.sockets.pages),
        )
        self.sockets = Sockets(
            live,
            sources,
            self.pool,
            fresh_state=self.keep_up.fresh_state,
            hosts=self.gate.hosts,
            password=password,
            ack_timeout=ack_timeout,
        )
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stopping: asyncio.Event | None = None

    def app(self) -> web.Application:
        app = web.Application(middlewares=[self.gate.guard], client_max_size=MAX_BODY)
        self.gate.add_routes(app.router)
        app.router.add_get("/ws", self.sockets.socket)
        return app

    async def serve(self, ready: threading.Event) -> None:
        """Serve until `request_stop()`; `ready` is set once the page can be loaded."""
        self._loop = asyncio.get_running_loop()
        quiet_malformed_requests()
        self._stopping = asyncio.Event()
        runner = web.AppRunner(
            self.app(), handle_signals=False, access_log=None, shutdown_timeout=0.5
        )
        await runner.setup()
        site = web.SockSite(runner, self.sock)
        await site.start()
        keeping = self.keep_up.start()
        ready.set()
        try:
            await self._stopping.wait()
        finally:
            keeping.cancel()
            await self.sockets.close_all()
            await runner.cleanup()
            self.pool.shutdown(wait=False, cancel_futures=True)

    def request_stop(self) -> None:
        """From any thread: close the pages and stop serving."""
        loop, stopping = self._loop, self._stopping
        if loop is not None and stopping is not None:
            with contextlib.suppress(RuntimeError):  # the loop has already closed
                loop.call_soon_threadsafe(stopping.set)


class MalformedRequests(logging.Filter):
    """aiohttp logs a request it cannot even parse (a 100 KB header, bytes that are no HTTP)
    with a traceback: that is expected input from outside, said in a line."""

    def filter(self, record: logging.LogRecord) -> bool:
        error = record.exc_info[1] if record.exc_info else None
        if isinstance(error, HttpProcessingError):
            peer = record.args[0] if isinstance(record.args, tuple) and record.args else "?"
            reason = str(error.message).splitlines()[0][:120] if error.message else ""
            record.msg = "refused a malformed request from %s: %s %s"
            record.args = (peer, error.code, reason)
            record.exc_info = record.exc_text = None
            record.levelno, record.levelname = logging.WARNING, "WARNING"
        return True


def quiet_malformed_requests() -> None:
    """Install MalformedRequests on aiohttp's server log (once)."""
    server = logging.getLogger("aiohttp.server")
    if not any(isinstance(f, MalformedRequests) for f in server.filters):
        server.addFilter(MalformedRequests())

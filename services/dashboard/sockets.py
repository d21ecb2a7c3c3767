"""The page's WebSocket (`/ws`): one sender per open page takes what its outbox holds at most
`FRAME_INTERVAL` apart and awaits the socket, no more than `WINDOW` batches ahead of the
page's acknowledgements, so a page that reads slowly slows only its own sender while its
outbox keeps only the newest state and feed lines. Everything a page sends is checked
before it is used; its questions are answered on the worker threads (a query to Why
blocks), a few in flight per page and in all."""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections import deque
from collections.abc import Callable, Coroutine
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Final

import msgspec
from aiohttp import WSMsgType, web

from common.shell import Stopped
from common.validation import RecordError, error_message, field_of
from services.dashboard.hosts import Hosts
from services.dashboard.keep_up import Sources
from services.dashboard.live import LiveView, Outbox
from services.dashboard.questions import Ack, Ask, explain_request

log = logging.getLogger("whynav.dashboard")

#: Pages open at once, at most.
MAX_PAGES: Final = 16
#: A message from a page may be this long (a question is a few hundred bytes).
MAX_MESSAGE: Final = 16 * 1024
#: A page is sent at most this often (s): 10 frames a second, smooth enough for a person
#: watching, and on a small machine each frame costs the browser a repaint of the page.
FRAME_INTERVAL: Final = 1 / 10
#: A page that has not taken a message within this long is closed (s).
SEND_TIMEOUT: Final = 10.0
#: Batches sent to a page and not yet acknowledged, at most: a page whose main thread is
#: busy (drawing, laying out) is sent nothing more until it has read what it was sent, so
#: what it sees next is the newest, not a queue of old frames.
WINDOW: Final = 2
#: A page that leaves a batch unacknowledged this long is closed (s), whether more is sent
#: to it or not (an idle socket holds a slot as a live page does); a page reconnects on
#: its own.
ACK_TIMEOUT: Final = 60.0
#: Questions in flight, per page and in all.
ASKS_PER_PAGE: Final = 2
ASKS_IN_ALL: Final = 8
#: What a page sends when it has handled a batch.
ACK: Final = '{"type":"ack"}'


@dataclass(eq=False)
class Page:
    """One open page: its socket, its outbox, the event that wakes its sender."""

    ws: web.WebSocketResponse
    outbox: Outbox
    wake: asyncio.Event = field(default_factory=asyncio.Event)
    #: When each batch sent and not acknowledged yet was sent (loop time), and the event an
    #: acknowledgement sets.
    sent: deque[float] = field(default_factory=deque)
    acked: asyncio.Event = field(default_factory=asyncio.Event)
    #: When the page last acknowledged anything (loop time): the idlest page goes first.
    heard: float = 0.0

    @property
    def unacked(self) -> int:
        return len(self.sent)

    asking: int = 0
    tasks: set[asyncio.Task[None]] = field(default_factory=set)


class AckTimeout(Exception):
    """A page left a batch unacknowledged past its deadline."""


class Sockets:
    """The open pages of `live`, each on its socket. Questions go to `sources.explain` on
    `pool`; the first page to open starts `sources.watch_state` (and `fresh_state()` when
    the view's pose is stale), the last to close stops it. With a password, a page that
    logged in always gets a slot (the idlest page makes room)."""

    def __init__(
        self,
        live: LiveView,
        sources: Sources,
        pool: ThreadPoolExecutor,
        *,
        fresh_state: Callable[[], Coroutine[Any, Any, None]],
        hosts: Hosts,
        password: str | None,
        ack_timeout: float = ACK_TIMEOUT,
    ) -> None:
        self.live = live
        self.sources = sources
        self.pool = pool
        self.fresh_state = fresh_state
        self.hosts = hosts
        self.password = password
        self.ack_timeout = ack_timeout
        self.pages: set[Page] = set()
        #: Questions in flight, in all.
        self._asking = 0
        #: Sockets being closed in the background.
        self._closing: set[asyncio.Task[None]] = set()
        self._encoder = msgspec.json.Encoder()
        self._asks = msgspec.json.Decoder(Ask | Ack)

    def wake(self) -> None:
        """Wake the senders of the pages that have news."""
        for page in self.pages:
            if page.outbox.dirty:
                page.wake.set()

    async def close_all(self) -> None:
        """Stop every page's work and tell it the server is stopping (1001)."""
        for page in list(self.pages):
            for task in list(page.tasks):
                task.cancel()
            with contextlib.suppress(TimeoutError, ConnectionError):
                await asyncio.wait_for(page.ws.close(code=1001, message=b"stopping"), 0.3)

    async def socket(self, request: web.Request) -> web.WebSocketResponse:
        """`GET /ws`: one page, from its opening to its closing."""
        if not self.hosts.same_origin(request.headers.get("Origin"), request.host):
            raise web.HTTPForbidden(text="a page of another site may not open this socket")
        if len(self.pages) >= MAX_PAGES:
            if self.password is None:  # anyone's sockets: the first come keep their slots
                raise web.HTTPServiceUnavailable(text=f"{MAX_PAGES} pages are open already")
            # a page that logged in always gets in: the idlest one makes room
            idlest = min(self.pages, key=lambda p: p.heard)
            self.pages.discard(idlest)
            self._close_soon(idlest, b"room made for a page that logged in")
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE, heartbeat=20.0, compress=False)
        await ws.prepare(request)
        page = Page(ws, self.live.open_page(), heard=asyncio.get_running_loop().time())
        page.wake.set()
        self.pages.add(page)
        if len(self.pages) == 1:
            self.sources.watch_state(True)
            if self.live.state_stale:
                page.tasks.add(asyncio.create_task(self.fresh_state()))
        sender = asyncio.create_task(self._send(page))
        try:
            async for message in ws:
                if message.type == WSMsgType.TEXT:
                    self._received(page, message.data)
                elif message.type == WSMsgType.BINARY:
                    self._reply(
                        page, _error(None, "binary_message", "message: send JSON text, not binary")
                    )
                else:  # an error (a message over the limit closes the socket with 1009)
                    break
        finally:
            sender.cancel()
            for task in list(page.tasks):
                task.cancel()
            self.pages.discard(page)
            if not self.pages:
                self.sources.watch_state(False)
            self.live.close_page(page.outbox)
        return ws

    async def _send(self, page: Page) -> None:
        loop = asyncio.get_running_loop()
        last = 0.0
        try:
            while not page.ws.closed:
                while page.unacked >= WINDOW:
                    page.acked.clear()
                    await self._before_overdue(page, page.acked)
                # nothing new may come for long: the oldest batch keeps its deadline meanwhile
                await self._before_overdue(page, page.wake)
                page.wake.clear()
                delay = last + FRAME_INTERVAL - loop.time()
                if delay > 0:
                    await asyncio.sleep(delay)  # pacing the frames, not synchronising
                last = loop.time()
                batch = self.live.take(page.outbox)
                if not batch:
                    continue
                for message in batch:
                    if message["type"] == "snapshot":
                        message["login"] = self.password is not None
                text = self._encoder.encode(batch).decode()
                page.sent.append(loop.time())
                await asyncio.wait_for(page.ws.send_str(text), SEND_TIMEOUT)
        except AckTimeout:
            log.warning("a page acknowledged nothing for %.0f s; closing it", self.ack_timeout)
            await page.ws.close(code=1013, message=b"no acknowledgement")
        except TimeoutError:
            log.warning("a page took nothing for %.0f s; closing it", SEND_TIMEOUT)
            await page.ws.close(code=1013, message=b"too slow")
        except (ConnectionError, RuntimeError):
            pass  # the page went away

    def _reply(self, page: Page, message: dict[str, Any]) -> None:
        page.outbox.add_reply(message)
        page.wake.set()

    def _close_soon(self, page: Page, reason: bytes) -> None:
        """Close a page's socket without waiting here for its closing handshake."""

        async def close() -> None:
            await page.ws.close(code=1013, message=reason)

        task = asyncio.create_task(close())
        self._closing.add(task)
        task.add_done_callback(self._closing.discard)

    async def _before_overdue(self, page: Page, event: asyncio.Event) -> None:
        """Until `event` is set; AckTimeout if the page's oldest unacknowledged batch is
        overdue first (with nothing unacknowledged, no deadline)."""
        if not page.sent:
            await event.wait()
            return
        left = page.sent[0] + self.ack_timeout - asyncio.get_running_loop().time()
        try:
            await asyncio.wait_for(event.wait(), max(left, 0.0))
        except TimeoutError:
            raise AckTimeout from None

    def _acknowledged(self, page: Page) -> None:
        if page.sent:
            page.sent.popleft()
        page.heard = asyncio.get_running_loop().time()
        page.acked.set()

    def _received(self, page: Page, data: str) -> None:
        if data == ACK:  # the common case, without decoding
            self._acknowledged(page)
            return
        try:
            ask = self._asks.decode(data)
        except msgspec.ValidationError as e:
            field = field_of(e)
            code = "unknown_message" if field == "type" else "invalid_message"
            said = f"{field or 'message'}: {error_message(e)}"
            self._reply(page, _error(_ident(data), code, said, field))
            return
        except msgspec.DecodeError as e:
            self._reply(page, _error(None, "malformed_json", f"message: not JSON ({e})"[:200]))
            return
        if isinstance(ask, Ack):
            self._acknowledged(page)
            return
        if page.asking >= ASKS_PER_PAGE or self._asking >= ASKS_IN_ALL:
            self._reply(
                page, _error(ask.id, "busy", "question: wait for the answers already asked for")
            )
            return
        task = asyncio.create_task(self._answer(page, ask))
        page.tasks.add(task)
        task.add_done_callback(page.tasks.discard)

    async def _answer(self, page: Page, ask: Ask) -> None:
        loop = asyncio.get_running_loop()
        page.asking += 1
        self._asking += 1
        try:
            request = explain_request(ask, self.live.pose_of, self.live.robot, self.live.target)
            payload = await loop.run_in_executor(self.pool, self.sources.explain, request)
            asked: dict[str, object] = {
                "question": request.question,
                "decision": request.decision,
                "alternative": request.alternative,
            }
            if request.question == "what_if":
                asked.update(x=request.x, y=request.y, theta=request.theta)
            message: dict[str, Any] = {
                "type": "answer",
                "id": ask.id,
                "asked": asked,
                "explanation": msgspec.Raw(payload),
            }
        except RecordError as e:
            message = _error(ask.id, e.code, e.message, e.field)
        except (Stopped, asyncio.CancelledError):
            return
        except Exception as e:
            log.exception("a question failed")
            message = _error(ask.id, "internal", f"{type(e).__name__}: {e}")
        finally:
            page.asking -= 1
            self._asking -= 1
        self._reply(page, message)


def _error(ident: object, code: str, message: str, field: str | None = None) -> dict[str, Any]:
    return {
        "type": "error",
        "id": ident if isinstance(ident, int) else None,
        "error": code,
        "message": message[:400],
        "field": field,
    }


def _ident(data: str) -> int | None:
    """The id of a message that did not pass the checks, if it has a plain one."""
    try:
        value = msgspec.json.decode(data[:MAX_MESSAGE])
    except msgspec.DecodeError:
        return None
    ident = value.get("id") if isinstance(value, dict) else None
    return ident if isinstance(ident, int) and not isinstance(ident, bool) else None

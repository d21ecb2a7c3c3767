"""The thin shell every service shares: a session, a liveliness token, and queryables
served by worker threads (Zenoh callbacks never do the work), each query always answered."""

from __future__ import annotations

import json
import logging
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import FrameType
from typing import TypeVar
from urllib.parse import unquote

import msgspec
import zenoh

from common.records import ErrorReply
from common.validation import RecordError

log = logging.getLogger("whynav")
T = TypeVar("T")

JSON = "application/json"
MSGPACK = "application/msgpack"
#: Payloads larger than this are refused before any decoding.
MAX_PAYLOAD = 4 * 1024 * 1024


@dataclass(frozen=True)
class Request:
    """One query, in plain data: selector parameters, payload bytes and their encoding."""

    key: str
    parameters: dict[str, str]
    payload: bytes | None
    encoding: str

    @property
    def is_msgpack(self) -> bool:
        return "msgpack" in self.encoding


@dataclass(frozen=True)
class Reply:
    payload: bytes
    encoding: str = MSGPACK


Handler = Callable[[Request], "Reply | list[Reply]"]


def parse_parameters(text: str) -> dict[str, str]:
    """`a=1;b=turn left` -> {"a": "1", "b": "turn left"} (values may be %-encoded)."""
    out: dict[str, str] = {}
    for part in text.split(";"):
        if not part:
            continue
        name, _, value = part.partition("=")
        out[unquote(name.strip())] = unquote(value)
    return out


def to_request(query: zenoh.Query) -> Request:
    payload = query.payload
    return Request(
        key=str(query.key_expr),
        parameters=parse_parameters(str(query.parameters)),
        payload=None if payload is None else payload.to_bytes(),
        encoding=str(query.encoding) if payload is not None else "",
    )


_encoder = msgspec.json.Encoder()


def error_payload(error: RecordError) -> bytes:
    return _encoder.encode(error.reply())


def serve_queries(
    queryable: zenoh.Queryable[zenoh.Handler[zenoh.Query]], handler: Handler, name: str
) -> threading.Thread:
    """Answer every query of `queryable` on a worker thread; errors become reply_err.
    A handler may return several replies (a range of records)."""

    def work() -> None:
        while True:
            try:
                query = queryable.recv()
            except Exception:  # the queryable was undeclared or its session closed
                return
            try:
                request = to_request(query)
                if request.payload is not None and len(request.payload) > MAX_PAYLOAD:
                    raise RecordError(
                        "payload_too_large",
                        f"payload: {len(request.payload)} bytes; the limit is {MAX_PAYLOAD}",
                        "payload",
                    )
                answer = handler(request)
                for reply in answer if isinstance(answer, list) else [answer]:
                    query.reply(query.key_expr, reply.payload, encoding=reply.encoding)
            except RecordError as e:
                query.reply_err(error_payload(e), encoding=JSON)
            except Exception as e:  # a bug must not leave the querier hanging
                log.exception("%s: query failed", name)
                crash = ErrorReply(error="internal", message=f"{type(e).__name__}: {e}")
                query.reply_err(_encoder.encode(crash), encoding=JSON)
            finally:
                query.drop()

    thread = threading.Thread(target=work, name=name, daemon=True)
    thread.start()
    return thread


def wait_for_liveliness(
    session: zenoh.Session, key: str, timeout: float, *, poll: float = 0.2
) -> bool:
    """True once a liveliness token matching `key` is present; False after `timeout` s."""
    deadline = time.monotonic() + timeout
    while True:
        replies = session.liveliness().get(key, timeout=max(poll, 0.05))
        if any(reply.ok is not None for reply in replies):
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(poll)


def stop_event_on_signals() -> threading.Event:
    """An event set by SIGINT or SIGTERM, so a service can close its session cleanly."""
    stop = threading.Event()

    def handle(signum: int, frame: FrameType | None) -> None:
        stop.set()

    signal.signal(signal.SIGINT, handle)
    signal.signal(signal.SIGTERM, handle)
    return stop


def decode_payload(request: Request, kind: type[T]) -> T:
    """The request's payload as `kind`, from JSON or MessagePack: by its encoding, else by
    its first byte (a JSON object starts with "{"; a MessagePack map never does)."""
    data = request.payload or b""
    if "json" in request.encoding:
        first = "json"
    elif request.is_msgpack:
        first = "msgpack"
    else:
        first = "json" if data.lstrip()[:1] in (b"{", b"[") else "msgpack"
    errors: list[str] = []
    for codec in (first, "msgpack" if first == "json" else "json"):
        try:
            if codec == "json":
                return msgspec.json.decode(data, type=kind)
            return msgspec.msgpack.decode(data, type=kind)
        except msgspec.ValidationError as e:
            if codec == first:
                raise RecordError("invalid_payload", f"payload: {e}", "payload") from None
            errors.append(f"{codec}: {e}")
        except msgspec.DecodeError as e:
            if codec == "json":
                try:  # NaN and Infinity, as Python writes them: read, so the check names the field
                    return msgspec.convert(json.loads(data), kind)
                except msgspec.ValidationError as invalid:
                    raise RecordError("invalid_payload", f"payload: {invalid}", "payload") from None
                except ValueError:
                    pass
            errors.append(f"{codec}: {e}")
    raise RecordError(
        "malformed_payload",
        "payload: neither MessagePack nor JSON (" + "; ".join(errors) + ")",
        "payload",
    )


def encode_like(request: Request, value: object) -> Reply:
    """Reply in JSON when the request spoke JSON (or asked for it), else in MessagePack."""
    wants_json = "json" in request.encoding or request.parameters.get("format") == "json"
    if wants_json:
        return Reply(_encoder.encode(value), JSON)
    return Reply(msgspec.msgpack.encode(value), MSGPACK)


def open_session(conf: zenoh.Config) -> zenoh.Session:
    """zenoh.open with the logging of its Rust core kept at warnings."""
    zenoh.init_log_from_env_or("warn")
    return zenoh.open(conf)


def close_session(session: zenoh.Session, workers: list[threading.Thread]) -> None:
    """Close the session, then wait for the query workers, which end when their queryables
    do: a worker left blocked in Zenoh at interpreter exit aborts the process."""
    session.close()
    for worker in workers:
        worker.join(timeout=5.0)


def record_publisher(session: zenoh.Session, key: str) -> zenoh.Publisher:
    """A publisher for records that must not be lost: it waits rather than drop a sample
    when the network is congested (Zenoh's default drops)."""
    return session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)

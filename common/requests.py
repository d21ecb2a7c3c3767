"""Queries as plain data: a Request (selector parameters, payload, encoding) in, Replies out,
and the decoding and encoding every queryable shares. No Zenoh session here: the shell
(common/shell.py) turns zenoh.Query objects into Requests."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar
from urllib.parse import unquote

import msgspec

from common.validation import RecordError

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


_encoder = msgspec.json.Encoder()


def error_payload(error: RecordError) -> bytes:
    return _encoder.encode(error.reply())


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

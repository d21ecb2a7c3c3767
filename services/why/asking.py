"""A person's commands asking the Why service (`whynav ask`, `whynav chat`): one question
over a client session, and its reply, or a line saying why there is none."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import msgspec
import zenoh

from common.exit_codes import FAILED, NO_ROUTER, NO_SERVICE, TIMEOUT
from common.keys import Keys
from common.records import ErrorReply, ExplainRequest, Explanation
from common.shell import NoRouter, no_router_message, open_client, timed_out
from common.zenoh_conf import ZenohOptions

#: A reply is waited for this much longer than the service's own deadline (a what-if goes on
#: to the controller and the simulator).
MARGIN = 10.0


class AskFailed(Exception):
    """No answer: the message is the line to print, `code` the exit code it means."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class Answer:
    """A reply: as sent (JSON) and decoded."""

    data: bytes
    explanation: Explanation


def error_text(payload: bytes) -> str:
    """An error reply's message (or the payload itself, cut short, if it is none)."""
    try:
        error = msgspec.json.decode(payload, type=ErrorReply)
    except (msgspec.DecodeError, msgspec.ValidationError):
        return payload.decode("utf-8", "replace")[:300]
    return error.message


class Asker:
    """Asks `why/explain` over `session`; each answer waits at most `timeout` + MARGIN s."""

    def __init__(self, session: zenoh.Session, keys: Keys, timeout: float) -> None:
        self.session = session
        self.keys = keys
        self.timeout = timeout

    def why_is_there(self) -> bool:
        """Wait (up to the timeout) for the Why service: its liveliness token, or, for a role
        that may ask but not see tokens (a secured deployment's companion), any answer at
        all to a question about the latest decision."""
        deadline = time.monotonic() + self.timeout
        probe = f"{self.keys.why_explain}?decision=latest;question=why;format=json"
        wait = min(1.0, self.timeout)
        while True:
            replies = self.session.liveliness().get(self.keys.alive("why"), timeout=wait)
            if any(reply.ok is not None for reply in replies):
                return True
            if any(True for _ in self.session.get(probe, timeout=wait)):
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.2)  # a poll interval between liveliness queries, not a synchronisation

    def ask(self, selector: str, payload: bytes | None = None) -> Answer:
        """The reply to one query; AskFailed with the service's own message (FAILED), or
        saying that nothing answered (TIMEOUT)."""
        wait = self.timeout + MARGIN
        began = time.monotonic()
        for reply in self.session.get(selector, payload=payload, timeout=wait):
            if reply.ok is not None:
                data = bytes(reply.ok.payload.to_bytes())
                try:
                    return Answer(data, msgspec.json.decode(data, type=Explanation))
                except (msgspec.DecodeError, msgspec.ValidationError) as e:
                    raise AskFailed(f"Why sent what is no explanation ({e})", FAILED) from None
            if reply.err is not None and not timed_out(reply):
                raise AskFailed(error_text(reply.err.payload.to_bytes()), FAILED)
        if time.monotonic() - began < wait / 2:  # at once, and nothing: no route to Why
            raise AskFailed(
                f"Why did not answer: nothing answers {self.keys.why_explain} (the service "
                "may have stopped, or this role may not ask it)",
                TIMEOUT,
            )
        raise AskFailed(
            f"Why is not answering: no answer within {wait:.0f} s (the service may be busy "
            "or frozen; whynav doctor shows whether it runs)",
            TIMEOUT,
        )

    def ask_in_words(self, request: ExplainRequest) -> Answer:
        """A question in free words (`request.text`), sent as a JSON payload."""
        return self.ask(self.keys.why_explain, msgspec.json.encode(request))


@contextmanager
def reach_why(options: ZenohOptions, keys: Keys, timeout: float) -> Iterator[Asker]:
    """An Asker over a client session that is closed on leaving; AskFailed (NO_ROUTER or
    NO_SERVICE) when there is no router or no Why service behind it, so that every command
    asking Why says the same thing when it cannot."""
    try:
        session = open_client(options.config(), options.router, logs="error")
    except NoRouter:
        raise AskFailed(no_router_message(options.router), NO_ROUTER) from None
    try:
        asker = Asker(session, keys, timeout)
        if not asker.why_is_there():
            raise AskFailed(
                f"the Why service is not running (no {keys.alive('why')} at "
                f"{options.router}); start everything with deploy/up.sh, or check --robot",
                NO_SERVICE,
            )
        yield asker
    finally:
        session.close()

"""A client of the controller's queryables, for the services that need past or hypothetical
decisions (the Why service, the spatial-model learner)."""

from __future__ import annotations

import msgspec

from common.records import DecisionRecord
from common.shell import Shell
from common.validation import RecordError, convert_record, error_from_reply

#: Decisions per `controller/decisions` range query (the controller serves at most 5,000).
FETCH_CHUNK = 1000


class ControllerClient:
    """What other services ask of the controller: hypothetical decisions and stored ones."""

    def __init__(self, shell: Shell) -> None:
        self.shell = shell
        self.keys = shell.keys

    def evaluate(self, x: float, y: float, theta: float,
                 target: tuple[float, float] | None) -> DecisionRecord:  # fmt: skip
        selector = f"{self.keys.controller_evaluate}?x={x};y={y};theta={theta};format=json"
        if target is not None:
            selector += f";tx={target[0]};ty={target[1]}"
        for reply in self.shell.get(selector, timeout=10.0):
            if reply.ok is not None:
                return convert_record(msgspec.json.decode(reply.ok.payload.to_bytes()))
            if reply.err is not None:
                raise error_from_reply(reply.err.payload.to_bytes(), "controller_error")
        raise RecordError("no_controller", "what_if: the controller did not answer", "question")

    def latest(self) -> DecisionRecord | None:
        for reply in self.shell.get(f"{self.keys.controller_decisions}?id=latest", timeout=5.0):
            if reply.ok is not None:
                return msgspec.msgpack.decode(reply.ok.payload.to_bytes(), type=DecisionRecord)
        return None

    def fetch(self, first: int, last: int) -> list[DecisionRecord]:
        """Stored decisions first..last, in chunks the controller serves (missing ones left out)."""
        out: list[DecisionRecord] = []
        for start in range(first, last + 1, FETCH_CHUNK):
            end = min(last, start + FETCH_CHUNK - 1)
            selector = f"{self.keys.controller_decisions}?from={start};to={end}"
            for reply in self.shell.get(selector, timeout=20.0):
                if reply.ok is not None:
                    out += msgspec.msgpack.decode(reply.ok.payload.to_bytes(),
                                                  type=list[DecisionRecord])  # fmt: skip
        return out

"""A Zenoh client process driven over stdin/stdout, for testing what a role may do.

Started as `python -m tests.integration.secure_probe CONFIG`, it opens one session from the
Zenoh configuration file and prints `{"ready": true, "zid": ...}` (or `{"ready": false,
"error": ...}` and exits). Then each line in is one JSON command, each line out its answer.
Everything it sees is what crossed the router: subscribers and queryables take remote samples
and queries only, and queries ask remote queryables only (target ALL, no consolidation, so a
reachable impostor would be seen)."""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import zenoh

#: No list a probe keeps grows past this (a flood would end the test, not the machine).
LIMIT = 10_000
_KIND = {str(zenoh.SampleKind.PUT): "PUT", str(zenoh.SampleKind.DELETE): "DELETE"}


class Seen:
    """What one subscriber, queryable or liveliness watcher has seen, with a way to wait."""

    def __init__(self) -> None:
        self.items: list[str] = []
        self.changed = threading.Condition()

    def add(self, item: str) -> None:
        with self.changed:
            if len(self.items) < LIMIT:
                self.items.append(item)
            self.changed.notify_all()

    def wait_for(self, wanted: list[str], wait: float, grace: float) -> list[str]:
        """Every item seen once all of `wanted` are (or `wait` s passed), plus `grace` s more."""
        deadline = time.monotonic() + wait
        with self.changed:
            while not all(w in self.items for w in wanted):
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self.changed.wait(left)
        end = time.monotonic() + grace
        with self.changed:
            while (left := end - time.monotonic()) > 0:
                self.changed.wait(left)
            return list(self.items)


class Probe:
    def __init__(self, session: zenoh.Session) -> None:
        self.session = session
        self.seen: dict[str, Seen] = {}
        self.held: dict[str, Any] = {}
        self.workers: list[threading.Thread] = []
        self.publishers: dict[str, zenoh.Publisher] = {}
        self.queriers: dict[str, zenoh.Querier] = {}

    def _watch(self, name: str) -> Seen:
        if name in self.seen:
            raise ValueError(f"name {name!r} is taken")
        self.seen[name] = Seen()
        return self.seen[name]

    def sub(self, name: str, key: str) -> dict[str, Any]:
        seen = self._watch(name)
        self.held[name] = self.session.declare_subscriber(
            key, lambda s: seen.add(s.payload.to_string()), allowed_origin=zenoh.Locality.REMOTE
        )
        return {}

    def put(self, key: str, payload: str, via: str = "session") -> dict[str, Any]:
        """Put with session.put, or with a declared publisher (as the services do), which sends
        only once it has learned of a matching subscriber."""
        if via == "publisher":
            if key not in self.publishers:
                self.publishers[key] = self.session.declare_publisher(
                    key, allowed_destination=zenoh.Locality.REMOTE
                )
            self.publishers[key].put(payload)
        else:
            self.session.put(key, payload, allowed_destination=zenoh.Locality.REMOTE)
        return {}

    def get(self, key: str, timeout: float = 2.0, via: str = "session") -> dict[str, Any]:
        """Ask with session.get, or with a declared querier, which asks only once it has
        learned of a matching queryable."""
        options: dict[str, Any] = {
            "target": zenoh.QueryTarget.ALL,
            "consolidation": zenoh.ConsolidationMode.NONE,
            "allowed_destination": zenoh.Locality.REMOTE,
            "timeout": timeout,
        }
        if via == "querier":
            key_expr, _, parameters = key.partition("?")
            if key_expr not in self.queriers:
                self.queriers[key_expr] = self.session.declare_querier(key_expr, **options)
            answers = self.queriers[key_expr].get(parameters=parameters or None)
        else:
            answers = self.session.get(key, **options)
        replies, errors = [], []
        for reply in answers:
            if reply.ok is not None:
                replies.append(reply.ok.payload.to_string())
            elif reply.err is not None:
                errors.append(reply.err.payload.to_string())
        return {"replies": replies, "errors": errors}

    def queryable(self, name: str, key: str, reply: str) -> dict[str, Any]:
        seen = self._watch(name)
        queryable = self.session.declare_queryable(key, allowed_origin=zenoh.Locality.REMOTE)

        def serve() -> None:  # never in a callback: the worker receives, counts and replies
            while True:
                try:
                    query = queryable.recv()
                except Exception:  # undeclared, or the session closed
                    return
                seen.add(str(query.key_expr))
                query.reply(query.key_expr, reply)
                query.drop()

        worker = threading.Thread(target=serve, daemon=True)
        worker.start()
        self.workers.append(worker)
        self.held[name] = queryable
        return {}

    def token(self, name: str, key: str) -> dict[str, Any]:
        self.held[name] = self.session.liveliness().declare_token(key)
        return {}

    def undeclare(self, name: str) -> dict[str, Any]:
        """Undeclare a token or subscriber (a queryable ends with the session: its worker
        holds it in recv())."""
        if isinstance(self.held.get(name), zenoh.Queryable):
            raise ValueError(f"{name!r} is a queryable; it ends with the session")
        self.held.pop(name).undeclare()
        return {}

    def live_get(self, key: str, timeout: float = 2.0) -> dict[str, Any]:
        replies = self.session.liveliness().get(key, timeout=timeout)
        return {"keys": sorted({str(r.ok.key_expr) for r in replies if r.ok is not None})}

    def live_sub(self, name: str, key: str) -> dict[str, Any]:
        seen = self._watch(name)
        self.held[name] = self.session.liveliness().declare_subscriber(
            key, lambda s: seen.add(f"{_KIND[str(s.kind)]} {s.key_expr}"), history=True
        )
        return {}

    def seen_by(
        self, name: str, want: list[str] | None = None, wait: float = 0.0, grace: float = 0.0
    ) -> dict[str, Any]:
        return {"items": self.seen[name].wait_for(want or [], wait, grace)}

    def routers(self) -> dict[str, Any]:
        return {"zids": [str(z) for z in self.session.info.routers_zid()]}


def main() -> int:
    # answers go to the original stdout; everything else written to fd 1 (Zenoh's own log
    # lines) goes to stderr, so that no log line is ever taken for an answer
    answers = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = answers
    zenoh.init_log_from_env_or("error")
    try:
        session = zenoh.open(zenoh.Config.from_file(sys.argv[1]))
    except zenoh.ZError as e:
        print(json.dumps({"ready": False, "error": str(e)}), flush=True)
        return 0
    probe = Probe(session)
    print(json.dumps({"ready": True, "zid": str(session.zid())}), flush=True)
    try:
        for line in sys.stdin:
            command = json.loads(line)
            op = command.pop("do")
            if op == "quit":
                break
            try:
                handler: Callable[..., dict[str, Any]] = getattr(probe, op)
                answer = {"ok": True, **handler(**command)}
            except Exception as e:  # the test reads the error; the probe keeps going
                answer = {"ok": False, "error": f"{type(e).__name__}: {e}"}
            print(json.dumps(answer), flush=True)
    finally:
        # closing the session undeclares everything; a queryable cannot be undeclared while
        # its worker waits in recv() (PyO3: "Already borrowed")
        session.close()
        for worker in probe.workers:  # a worker left blocked in Zenoh at exit aborts the process
            worker.join(timeout=5.0)
    return 0


if __name__ == "__main__":
    sys.exit(main())

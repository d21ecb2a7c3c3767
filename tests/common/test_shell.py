"""The service shell against a real router: a wait cut short by the service stopping ends as
Stopped (a line in the log, no traceback), and a queryable refuses what it does not take."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from common.requests import Reply, Request
from common.shell import Shell, Stopped
from common.zenoh_conf import ZenohOptions
from services.ops.launch import router


@pytest.fixture
def endpoint(tmp_path: Path) -> Iterator[str]:
    with router(tmp_path) as (where, _):
        yield where


def test_a_query_cut_short_by_stopping_raises_stopped_not_a_zenoh_error(endpoint: str) -> None:
    """`down` during Why's catch-up once left `zenoh.ZError: Query was cancelled` with a
    traceback in why.log: a query in flight when the service stops ends as Stopped."""
    options = ZenohOptions(router=endpoint, robot="shell-test")
    with (
        Shell("stopper", options, handle_signals=False) as asker,
        Shell("silent", options, handle_signals=False) as silent,
    ):
        queryable = silent.session.declare_queryable(silent.keys.full("why/explain"))
        outcome: list[BaseException | None] = []

        def ask() -> None:
            try:  # asked again until the silent queryable is known to the router
                while not asker.stop.is_set():
                    asker.get(asker.keys.full("why/explain"), timeout=30.0)
                outcome.append(None)
            except BaseException as error:
                outcome.append(error)

        thread = threading.Thread(target=ask, daemon=True)
        thread.start()
        deadline = time.monotonic() + 20
        query = None
        while query is None:  # the query in flight, never answered
            assert time.monotonic() < deadline, "the query never reached the queryable"
            query = queryable.try_recv()
            if query is None:
                time.sleep(0.01)  # polling a Zenoh channel: it has no wait with a deadline
        asker.request_stop()
        thread.join(10)
        query.drop()
        queryable.undeclare()
    assert not thread.is_alive() and len(outcome) == 1, outcome
    assert isinstance(outcome[0], Stopped), outcome


def test_queries_begun_while_stopping_all_end_as_stopped(endpoint: str) -> None:
    """Whenever the stop falls (before a query, while its token is being made, while it is in
    flight), the query ends as Stopped."""
    options = ZenohOptions(router=endpoint, robot="shell-test")
    for _ in range(20):
        with Shell("stopper", options, handle_signals=False) as asker:
            outcome: list[BaseException | None] = []

            def ask(shell: Shell = asker, seen: list[BaseException | None] = outcome) -> None:
                for _ in range(200):
                    try:
                        shell.get(shell.keys.full("why/explain"), timeout=0.2)
                    except BaseException as error:
                        seen.append(error)
                        return
                seen.append(None)

            threads = [threading.Thread(target=ask) for _ in range(4)]
            for thread in threads:
                thread.start()
            asker.request_stop()
            for thread in threads:
                thread.join(10)
        assert all(isinstance(e, Stopped) for e in outcome), outcome


def test_meanwhile_runs_while_the_query_is_in_flight(endpoint: str) -> None:
    """The controller publishes a decision while the simulator carries out its action: the
    queryable here answers only once `meanwhile` has run, so a get that awaited its replies
    first would time out instead."""
    options = ZenohOptions(router=endpoint, robot="shell-test")
    with (
        Shell("asker", options, handle_signals=False) as asker,
        Shell("server", options, handle_signals=False) as server,
    ):
        told = threading.Event()

        def handler(request: Request) -> Reply:
            told.wait(5.0)
            return Reply(b"told" if told.is_set() else b"not told", "application/octet-stream")

        server.serve(server.keys.full("sim/act"), handler)
        key = asker.keys.full("sim/act")
        answers: list[bytes] = []
        deadline = time.monotonic() + 20
        while not answers:  # asked again until the router knows the queryable
            assert time.monotonic() < deadline, "the queryable never answered"
            told.clear()
            for reply in asker.get(key, timeout=10.0, meanwhile=told.set):
                if reply.ok is not None:
                    answers.append(reply.ok.payload.to_bytes())
    assert answers == [b"told"]

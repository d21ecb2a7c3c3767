"""The live view as a process against a router and a stand-in robot made by the test: what it
draws of records no controller here makes yet (a tier-2 plan, an occupancy grid), and how
its web side takes hostile HTTP and WebSocket input while it goes on serving."""

from __future__ import annotations

import asyncio
import json
import signal
import socket
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import aiohttp
import msgspec
import pytest
import zenoh

from common.keys import Keys
from common.records import (
    Answers,
    DecisionRecord,
    Explanation,
    OccupancyGrid,
    Plan,
    Pose,
    RunInfo,
    SensorState,
    Waypoint,
)
from services.ops.launch import Processes, client, free_port, router, wait_alive
from services.sim.world import default_world
from tests.integration.browser import chromium, count_colour, open_page

ROBOT = "standin"
PLAN_COLOUR = (150, 40, 170)
OCCUPIED_COLOUR = (70, 80, 90)


@dataclass
class Standin:
    """A router, the live view, and a session that plays the robot's services."""

    url: str
    endpoint: str
    session: zenoh.Session
    keys: Keys
    processes: Processes
    grid: list[OccupancyGrid | None]


def _serve(session: zenoh.Session, key: str, reply: Any, stop: threading.Event) -> None:
    """Answer a key from a thread of its own (never in a callback)."""
    queryable = session.declare_queryable(key)

    def work() -> None:
        while not stop.is_set():
            try:
                query = queryable.recv()
            except Exception:
                return
            payload = reply()
            if payload is not None:
                query.reply(query.key_expr, payload)
            query.drop()

    threading.Thread(target=work, daemon=True).start()


@pytest.fixture(scope="module")
def standin(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Standin]:
    logs = tmp_path_factory.mktemp("standin")
    keys = Keys(ROBOT)
    port = free_port()
    grid: list[OccupancyGrid | None] = [None]
    stop = threading.Event()
    with router(logs) as (endpoint, processes), client(endpoint) as session:
        world = default_world().to_json()
        _serve(session, keys.sim_world, lambda: world, stop)

        def occupancy() -> bytes | None:
            return None if grid[0] is None else msgspec.msgpack.encode(grid[0])

        _serve(session, keys.controller_occupancy, occupancy, stop)
        # The live view shows a run's records once the controller says the run is its own.
        run = msgspec.msgpack.encode(RunInfo(run="standin-run", targets=1, target=0))
        _serve(session, keys.controller_run, lambda: run, stop)
        processes.start(
            "dashboard",
            "dashboard",
            "--router",
            endpoint,
            "--robot",
            ROBOT,
            "--http",
            str(port),
            "--http-name",
            "robot.lan",
        )
        wait_alive(session, keys, "dashboard", processes)
        try:
            yield Standin(f"http://127.0.0.1:{port}/", endpoint, session, keys, processes, grid)
        finally:
            stop.set()


def decision(n: int, plan: Plan | None) -> bytes:
    record = DecisionRecord(
        decision=n,
        tier="tier3",
        chosen="forward:1",
        candidates=["pause", "forward:1"],
        pose=(2.0 + 0.1 * n, 8.0, 0.0),
        target=(30.0, 9.0),
        run="standin-run",
        task=0,
        plan=plan,
    )
    return msgspec.msgpack.encode(record)


def explanation(n: int) -> bytes:
    return msgspec.msgpack.encode(
        Explanation(
            decision=n,
            question="all",
            profile="paper",
            tier="tier3",
            text="",
            answers=Answers(why=f"Because of reason {n}.", confidence="I'm sure."),
            run="standin-run",
            task=0,
            pose=(2.0 + 0.1 * n, 8.0, 0.0),
            action="forward:1",
        )
    )


def test_the_plan_of_a_tier_2_decision_is_drawn_and_its_layer_switches_it_off(
    standin: Standin,
) -> None:
    route = [Waypoint(10.0, 8.0, "doorway"), Waypoint(20.0, 12.0, "corner")]
    plan = Plan(id=1, planner="distance", current=0, length=30.0, waypoints=route)
    with chromium() as browser:
        watched = open_page(browser, standin.url)
        page = watched.page
        page.wait_for_function(
            "() => !document.getElementById('status').textContent.startsWith('connecting')"
        )
        standin.session.put(
            standin.keys.sim_state,
            msgspec.msgpack.encode(
                SensorState(
                    pose=Pose(2.5, 8.0, 0.0),
                    ranges=[5.0] * 10,
                    angle_min=-1.0,
                    angle_increment=0.2,
                    range_max=25.0,
                    time=1.0,
                    seq=1,
                )
            ),
        )
        for n in range(1, 6):
            standin.session.put(standin.keys.controller_decision, decision(n, plan))
            standin.session.put(standin.keys.why_explanation, explanation(n))
        page.wait_for_selector('#feed li[data-decision="5"]')
        assert page.inner_text('#feed li[data-decision="5"]').endswith("Because of reason 5.")
        assert count_colour(page, PLAN_COLOUR, 20) > 100
        page.uncheck("#layer-plan")
        assert count_colour(page, PLAN_COLOUR, 20) == 0
        page.check("#layer-plan")
        standin.session.put(standin.keys.controller_decision, decision(6, None))
        page.wait_for_function("() => true")
        deadline = time.monotonic() + 10
        while count_colour(page, PLAN_COLOUR, 20) > 0:  # the plan is gone with the next record
            assert time.monotonic() < deadline, "the finished plan is still drawn"
        assert not watched.outside() and not watched.errors, (watched.outside(), watched.errors)


def test_the_occupancy_grid_is_drawn_once_the_controller_serves_one(standin: Standin) -> None:
    with chromium() as browser:
        page = open_page(browser, standin.url).page
        page.wait_for_function(
            "() => document.getElementById('layer-notes').textContent.includes('No occupancy grid')"
        )
        deadline = time.monotonic() + 15  # the floor is drawn once the world has come
        while (before := count_colour(page, OCCUPIED_COLOUR, 6)) == 0:
            assert time.monotonic() < deadline, "the floor was never drawn"
            page.wait_for_timeout(100)  # polling the canvas itself, bounded by the deadline
        cells = bytes([2 if (i // 40) % 2 else 1 for i in range(40 * 40)])
        standin.grid[0] = OccupancyGrid(
            origin_x=1.0,
            origin_y=1.0,
            resolution=0.25,
            width=40,
            height=40,
            cells=cells,
            revision=1,
        )
        page.wait_for_function(
            "() => document.getElementById('layer-notes').textContent === ''", timeout=15_000
        )
        drawn = count_colour(page, OCCUPIED_COLOUR, 6)
        assert drawn > before + 1000
        page.uncheck("#layer-occupancy")
        assert count_colour(page, OCCUPIED_COLOUR, 6) <= before + 50
        standin.grid[0] = None


# ----------------------------------------------------------------------------- hostile input


def run(coroutine: Any) -> Any:
    return asyncio.run(coroutine)


async def _get(url: str, method: str = "GET", **options: Any) -> tuple[int, str]:
    async with aiohttp.ClientSession() as http, http.request(method, url, **options) as reply:
        return reply.status, await reply.text()


async def _socket_exchange(url: str, messages: list[Any]) -> list[dict[str, Any]]:
    """Send each message and collect the replies that are not frames or snapshots."""
    answers: list[dict[str, Any]] = []
    async with aiohttp.ClientSession() as http, http.ws_connect(url + "ws") as ws:
        for message in messages:
            if isinstance(message, bytes):
                await ws.send_bytes(message)
            else:
                await ws.send_str(message)
            replied = False
            while not replied:
                received = await ws.receive(timeout=10)
                for data in json.loads(received.data):  # a batch of messages
                    if data["type"] not in ("snapshot", "frame", "world", "model", "occupancy"):
                        answers.append(data)
                        replied = True
                await ws.send_str(json.dumps({"type": "ack"}))
    return answers


def test_unknown_paths_methods_and_hosts_are_refused(standin: Standin) -> None:
    for path in ("nope", "static/../../etc/passwd", "app.js/x", "%2e%2e/%2e%2e/etc/passwd"):
        status, _ = run(_get(standin.url + path))
        assert status == 404, path
    assert run(_get(standin.url, "POST"))[0] == 405
    status, text = run(_get(standin.url, headers={"Host": "rebind.example:80"}))
    assert status == 421 and "own address" in text
    status, page = run(_get(standin.url))
    assert status == 200 and "/app.js" in page


@pytest.mark.parametrize(
    ("host", "status"),
    [
        ("127.0.0.1.nip.io", 421),
        ("127.0.0.1.evil.example", 421),
        ("localhost.evil.example", 421),
        ("evil.example", 421),
        ("127.1", 421),
        ("127.0.0.1", 200),
        ("localhost", 200),
        ("LOCALHOST", 200),
        ("[::1]", 200),
        ("robot.lan", 200),
    ],
)
def test_only_the_names_it_was_started_for_are_answered(
    standin: Standin, host: str, status: int
) -> None:
    """DNS rebinding: a hostile site's name resolved to 127.0.0.1 is sent as Host; only IP
    literals, localhost and the names given with --http-name (robot.lan here) are answered,
    on the page and on the socket."""
    port = standin.url.rsplit(":", 1)[1].strip("/")
    got, _ = run(_get(standin.url, headers={"Host": f"{host}:{port}"}))
    assert got == status

    async def socket() -> int:
        async with aiohttp.ClientSession() as http:
            try:
                async with http.ws_connect(standin.url + "ws", headers={"Host": f"{host}:{port}"}):
                    return 101
            except aiohttp.WSServerHandshakeError as e:
                return e.status

    assert run(socket()) == (101 if status == 200 else 421)


@pytest.mark.parametrize(
    "origin",
    [
        "http://evil.example",
        "http://127.0.0.1.nip.io:{port}",
        "null",
        "http://127.0.0.1:1",
        "file://",
        "http://localhost:{port}",
    ],
)
def test_a_socket_or_a_form_from_another_origin_is_refused(standin: Standin, origin: str) -> None:
    port = standin.url.rsplit(":", 1)[1].strip("/")
    origin = origin.format(port=port)

    async def attempt() -> tuple[int, int]:
        async with aiohttp.ClientSession() as http:
            try:
                async with http.ws_connect(standin.url + "ws", headers={"Origin": origin}):
                    opened = 101
            except aiohttp.WSServerHandshakeError as e:
                opened = e.status
            async with http.post(
                standin.url + "logout", headers={"Origin": origin}, allow_redirects=False
            ) as reply:
                posted = reply.status
        return opened, posted

    assert run(attempt()) == (403, 403)


def test_its_own_origin_opens_the_socket(standin: Standin) -> None:
    async def attempt() -> int:
        origin = standin.url.rstrip("/")
        async with (
            aiohttp.ClientSession() as http,
            http.ws_connect(standin.url + "ws", headers={"Origin": origin}),
        ):
            return 101

    assert run(attempt()) == 101


def test_a_huge_header_is_refused_in_a_line_of_the_log_not_a_traceback(standin: Standin) -> None:
    port = int(standin.url.rsplit(":", 1)[1].strip("/"))
    with socket.create_connection(("127.0.0.1", port), timeout=10) as raw:
        raw.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: " + b"a" * 100_000 + b"\r\n\r\n")
        assert raw.recv(64).startswith(b"HTTP/1.0 400")
    status, page = run(_get(standin.url))
    assert status == 200 and "/app.js" in page  # it went on serving
    deadline = time.monotonic() + 10
    while "refused a malformed request" not in standin.processes.log("dashboard"):
        assert time.monotonic() < deadline, standin.processes.log("dashboard")[-2000:]
        time.sleep(0.1)  # polling a log file another process writes
    assert "Traceback" not in standin.processes.log("dashboard")


def test_bad_messages_are_answered_with_an_error_naming_what_is_wrong(standin: Standin) -> None:
    answers = run(
        _socket_exchange(
            standin.url,
            [
                "not json at all",
                json.dumps({"type": "teleport", "id": 3}),
                json.dumps({"type": "ask", "id": 4, "alternatve": "left"}),
                json.dumps({"type": "ask", "id": 5, "text": "w" * 500}),
                json.dumps({"type": "ask", "id": 6, "text": "make me a sandwich"}),
                json.dumps({"type": "ask", "id": 7, "question": "what_if", "x": 1e300, "y": 2}),
                b"\x00\x01 binary",
                json.dumps({"type": "ask", "id": 8, "question": "why", "decision": 1}),
            ],
        )
    )
    codes = [(a.get("id"), a["error"]) for a in answers]
    assert codes[:7] == [
        (None, "malformed_json"),
        (3, "unknown_message"),
        (4, "invalid_message"),
        (5, "invalid_message"),
        (6, "unknown_question"),
        (7, "bad_parameter"),
        (None, "binary_message"),
    ]
    assert "alternatve" in answers[2]["message"] and "text" in answers[3]["message"]
    assert all(len(a["message"]) <= 400 for a in answers)
    assert answers[7]["id"] == 8 and answers[7]["type"] == "error"  # no Why service here
    assert answers[7]["error"] == "no_why"


def test_a_huge_message_closes_only_that_socket_and_the_view_goes_on(standin: Standin) -> None:
    async def huge() -> int | None:
        async with aiohttp.ClientSession() as http, http.ws_connect(standin.url + "ws") as ws:
            await ws.send_str(json.dumps({"type": "ask", "id": 1, "text": "x" * 2_000_000}))
            while True:
                received = await ws.receive(timeout=10)
                if received.type in (
                    aiohttp.WSMsgType.CLOSE,
                    aiohttp.WSMsgType.CLOSED,
                    aiohttp.WSMsgType.CLOSING,
                ):
                    return ws.close_code

    assert run(huge()) == 1009  # message too big
    answers = run(_socket_exchange(standin.url, ["{}"]))
    assert answers[0]["error"] == "invalid_message"
    assert run(_get(standin.url))[0] == 200
    assert standin.processes.running["dashboard"].poll() is None


def test_a_page_is_served_complete_from_the_package_and_needs_nothing_else(
    standin: Standin, tmp_path: Path
) -> None:
    for asset in ("", "app.js", "style.css", "favicon.svg"):
        status, text = run(_get(standin.url + asset))
        assert status == 200 and "http://" not in text.replace("http://www.w3.org", ""), asset
        assert "https://" not in text, asset


# ----------------------------------------------------------------------------- the shell


def test_it_serves_its_info_and_stops_within_two_seconds_of_sigterm(standin: Standin) -> None:
    keys = Keys("stopper")
    port = free_port()
    standin.processes.start(
        "stopper",
        "dashboard",
        "--router",
        standin.endpoint,
        "--robot",
        "stopper",
        "--http",
        str(port),
    )
    wait_alive(standin.session, keys, "dashboard", standin.processes)
    [reply] = list(standin.session.get(keys.info("dashboard"), timeout=5))
    assert reply.ok is not None
    assert json.loads(reply.ok.payload.to_bytes())["service"] == "dashboard"
    with aiohttp_page_open(f"http://127.0.0.1:{port}/"):
        began = time.monotonic()
        code = standin.processes.stop("stopper")
        took = time.monotonic() - began
    # 0: it shut down cleanly; -SIGALRM: the shell's last resort ended it (an interpreter held
    # by a call, on a loaded machine), within the deadline all the same.
    assert took < 2.0 and code in (0, -signal.SIGALRM), (took, code)
    if code == 0:
        assert "stopped" in standin.processes.log("stopper")


class aiohttp_page_open:
    """An open WebSocket to the live view for the length of a `with` block (in a thread)."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.opened = threading.Event()
        self.thread = threading.Thread(target=lambda: asyncio.run(self._hold()), daemon=True)

    async def _hold(self) -> None:
        async with aiohttp.ClientSession() as http, http.ws_connect(self.url + "ws") as ws:
            self.opened.set()
            async for _ in ws:
                await ws.send_str('{"type":"ack"}')

    def __enter__(self) -> None:
        self.thread.start()
        assert self.opened.wait(10)

    def __exit__(self, *exc: object) -> None:
        self.thread.join(5)


def test_a_taken_port_is_said_in_a_line_with_its_exit_code(standin: Standin) -> None:
    import socket
    import subprocess

    from common.exit_codes import IN_USE
    from tests.commands import WHYNAV

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = subprocess.run(
            [*WHYNAV, "dashboard", "--http", str(port), "--router-wait", "1"],
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
    assert done.returncode == IN_USE
    assert "the port is in use" in done.stderr and "Traceback" not in done.stderr


def test_idle_sockets_that_acknowledge_nothing_give_their_slots_back(tmp_path: Path) -> None:
    """All 16 slots held by sockets that took the snapshot and never acknowledged it: the 17th
    page is turned away, but only until the acknowledgement timeout, when the idle holders
    are closed (they were kept open for ever while the robot stood still)."""
    keys = Keys("idle")
    port = free_port()
    with router(tmp_path) as (endpoint, processes), client(endpoint) as session:
        processes.start(
            "dashboard",
            "dashboard",
            "--router",
            endpoint,
            "--robot",
            keys.robot,
            "--http",
            str(port),
            "--ack-timeout",
            "3",
        )
        wait_alive(session, keys, "dashboard", processes)
        url = f"http://127.0.0.1:{port}/"

        async def hold_them() -> tuple[int, list[int | None], int]:
            async with aiohttp.ClientSession() as http:
                idle = [await http.ws_connect(url + "ws") for _ in range(16)]
                for ws in idle:  # each takes its snapshot, and acknowledges nothing
                    await ws.receive(timeout=10)
                try:
                    async with http.ws_connect(url + "ws"):
                        turned_away = 101
                except aiohttp.WSServerHandshakeError as e:
                    turned_away = e.status
                closed = []
                for ws in idle:  # each is closed once its snapshot is overdue
                    while True:
                        message = await ws.receive(timeout=30)
                        if message.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED):
                            closed.append(ws.close_code)
                            break
                async with http.ws_connect(url + "ws") as fresh:
                    await fresh.receive(timeout=10)
                    return turned_away, closed, 101

        turned_away, closed, later = run(hold_them())
    assert turned_away == 503
    assert closed == [1013] * 16
    assert later == 101

"""Real processes for integration tests: a Zenoh router on a free loopback port and the
services as `whynav` subprocesses, with a client session to talk to them."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import zenoh

from common.keys import Keys
from common.service import open_session, wait_for_liveliness
from common.zenoh_conf import client_config

STARTUP_TIMEOUT = 60.0


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Processes:
    """Starts `whynav` subcommands; stops them all, politely first, on exit."""

    def __init__(self, logs: Path) -> None:
        self.logs = logs
        self.running: dict[str, subprocess.Popen[bytes]] = {}

    def start(self, name: str, *args: str) -> subprocess.Popen[bytes]:
        log = open(self.logs / f"{name}.log", "ab")  # noqa: SIM115 - closed with the process
        process = subprocess.Popen(
            [sys.executable, "-m", "common.cli", *args],
            stdout=log,
            stderr=subprocess.STDOUT,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        log.close()
        self.running[name] = process
        return process

    def stop(self, name: str, sig: int = signal.SIGTERM) -> int:
        process = self.running.pop(name)
        if process.poll() is None:
            process.send_signal(sig)
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        return int(process.returncode)

    def log(self, name: str) -> str:
        return (self.logs / f"{name}.log").read_text(errors="replace")

    def stop_all(self) -> None:
        for name in reversed(list(self.running)):
            self.stop(name)


@contextlib.contextmanager
def router(tmp: Path) -> Iterator[tuple[str, Processes]]:
    """A running router (multicast scouting off) and the process list to add services to."""
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    processes = Processes(tmp)
    processes.start("router", "router", "--listen", endpoint)
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            if time.monotonic() > deadline or processes.running["router"].poll() is not None:
                raise RuntimeError("the router did not start:\n" + processes.log("router"))
            time.sleep(0.05)
        yield endpoint, processes
    finally:
        processes.stop_all()


@contextlib.contextmanager
def client(endpoint: str) -> Iterator[zenoh.Session]:
    session = open_session(client_config(endpoint))
    try:
        yield session
    finally:
        session.close()


def wait_alive(session: zenoh.Session, keys: Keys, service: str, processes: Processes) -> None:
    if not wait_for_liveliness(session, keys.alive(service), STARTUP_TIMEOUT):
        raise RuntimeError(f"{service} never came up:\n" + processes.log(service))

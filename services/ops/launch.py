"""Starting whynav services as separate processes on this machine: a router on a free
loopback port and `whynav` subcommands, each with its own log, stopped politely."""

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

STARTUP_TIMEOUT = 60.0


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Processes:
    """`whynav` subcommands as child processes, logs in one folder."""

    def __init__(self, logs: Path) -> None:
        self.logs = logs
        self.logs.mkdir(parents=True, exist_ok=True)
        self.running: dict[str, subprocess.Popen[bytes]] = {}

    def start(self, name: str, *args: str) -> subprocess.Popen[bytes]:
        with open(self.logs / f"{name}.log", "ab") as log:
            process = subprocess.Popen(
                [sys.executable, "-m", "services.ops.cli", *args],
                stdout=log,
                stderr=subprocess.STDOUT,
                env={**os.environ, "PYTHONUNBUFFERED": "1"},
            )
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
def router(logs: Path, port: int | None = None) -> Iterator[tuple[str, Processes]]:
    """A running router on loopback (multicast scouting off) and the process list."""
    port = port or free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    processes = Processes(logs)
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

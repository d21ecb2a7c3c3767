"""Real processes for integration tests (services.ops.launch), plus a client session."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import zenoh

from common.keys import Keys
from common.service import open_session, wait_for_liveliness
from common.zenoh_conf import client_config
from services.ops.launch import STARTUP_TIMEOUT, Processes, free_port, router

__all__ = ["Processes", "client", "free_port", "router", "wait_alive"]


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

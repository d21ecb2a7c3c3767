"""Real processes for integration tests (services.ops.launch)."""

from __future__ import annotations

from services.ops.launch import Processes, client, free_port, router, wait_alive

__all__ = ["Processes", "client", "free_port", "router", "wait_alive"]

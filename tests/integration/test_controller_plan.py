"""The `plan` profile as processes: the controller service drives tier 2 over Zenoh, its
published records carry the Plan, and `controller/evaluate` still answers."""

from __future__ import annotations

import json
from pathlib import Path

import msgspec

from common.keys import Keys
from common.records import DecisionRecord
from services.sim.world import default_world
from tests.integration.harness import client, router, wait_alive
from tests.integration.test_controller_service import Listener, ask, start_controller


def test_the_plan_profile_tours_the_office_over_zenoh(tmp_path: Path) -> None:
    keys = Keys("plan")
    with router(tmp_path) as (endpoint, processes), client(endpoint) as session:
        listener = Listener(session, keys)
        processes.start("sim", "sim", "--router", endpoint, "--robot", keys.robot)
        wait_alive(session, keys, "sim", processes)
        start_controller(processes, endpoint, keys, tmp_path / "run", "--profile", "plan",
                         "--linger", "--model-wait", "0")  # fmt: skip
        assert listener.done.wait(300), processes.log("controller")[-3000:]
        outcomes = [e.kind for e in listener.tasks if e.kind in ("reached", "abandoned")]
        assert outcomes == ["reached"] * len(default_world().targets("default"))
        records = listener.decisions
        assert all(r.plan is not None for r in records)
        assert {str(r.tier) for r in records} >= {"enforcer"}
        assert records[0].plan is not None and records[0].plan.reason == "new_target"
        # the decision log serves them with their plans
        [(ok, data)] = ask(session, f"{keys.controller_decisions}?id=latest")
        assert ok and msgspec.msgpack.decode(data, type=DecisionRecord).plan == records[-1].plan
        start = default_world().start
        query = f"{keys.controller_evaluate}?x={start.x};y={start.y};theta=0;tx=30;ty=9;format=json"
        [(ok, data)] = ask(session, query)
        assert ok, data
        assert json.loads(data)["chosen"]
        listener.close()

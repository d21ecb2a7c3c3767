"""The `social` profile as a deployment among people: the simulator finds the people beside
its world file and publishes what its detector sees and everyone's truth, the controller's
records carry the people it perceived, Why explains every decision, the learner learns the
crowd model the controller learned (the same revision) and serves it, the simulator keeps a
track log the social measures come from, and `whynav model plot` draws the crowd model."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import msgspec
import zenoh

from common.keys import Keys
from common.people import CrowdModel, PeopleSeen, PeopleTruth
from common.records import DecisionPage, DecisionRecord, TaskPage
from common.shell import open_client
from common.zenoh_conf import client_config
from services.experiment.people import people_measures
from services.ops.deploy import running
from services.sim.generate import generate_office
from services.sim.people.spec import save_people_beside
from services.sim.people.track_log import TRACKS_FILE
from services.sim.people.walkers import walkers
from services.sim.world import load_world
from tests.commands import WHYNAV
from tests.integration.test_controller_plan import wait_for_tasks
from tests.integration.test_controller_service import ask
from tests.integration.test_system import stack_options


def _floor(folder: Path) -> Path:
    world = generate_office(4, 30.0, 20.0, style="plain")
    path = folder / "floor.json"
    path.write_bytes(world.to_json())
    save_people_beside(path, walkers(world, 12, seed=4))
    return path


def _records(session: zenoh.Session, keys: Keys, last: int) -> list[DecisionRecord]:
    out: list[DecisionRecord] = []
    start: int | None = 1
    while start is not None:
        [(ok, data)] = ask(session, f"{keys.controller_decisions}?from={start};to={last}")
        assert ok, data
        page = msgspec.msgpack.decode(data, type=DecisionPage)
        out += page.records
        start = page.next
    return out


def _crowd_at(session: zenoh.Session, keys: Keys, revision: int) -> CrowdModel:
    selector = f"{keys.crowd_model}?min_revision={revision};timeout=20"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        [(ok, data)] = ask(session, selector)
        if ok:
            return msgspec.msgpack.decode(data, type=CrowdModel)
    raise AssertionError(f"the learner did not reach crowd revision {revision}: {data!r}")


def test_a_social_deployment_among_people(tmp_path: Path) -> None:
    world_file = _floor(tmp_path)
    options = stack_options("social", profile="social", world=str(world_file), first=2)
    keys = Keys(options.robot)
    with running(options, tmp_path / "stack") as stack:
        session = open_client(client_config(stack.endpoint), stack.endpoint)
        try:
            [(ok, data)] = ask(session, f"{keys.sim_people_truth}?format=json")
            assert ok, data
            truth = msgspec.json.decode(data, type=PeopleTruth)
            assert len(truth.people) == 12
            [(ok, data)] = ask(session, keys.sim_people)
            assert ok and isinstance(msgspec.msgpack.decode(data, type=PeopleSeen), PeopleSeen)
            wait_for_tasks(session, keys, outcomes=2, timeout=400)
            [(ok, data)] = ask(session, f"{keys.controller_tasks}?from=0")
            events = msgspec.msgpack.decode(data, type=TaskPage).events
            last = max(e.decision for e in events)
            records = _records(session, keys, last)
            assert len(records) == last
            assert all(r.people is not None for r in records)
            assert any(r.people and r.people.people for r in records)
            revision = max(r.crowd_revision or 0 for r in records)
            assert revision > 0
            # The learner's crowd model, learned from the log, is the controller's.
            crowd = _crowd_at(session, keys, revision)
            assert crowd.revision >= revision and crowd.learner == "cusum"
            # Why explains every decision, people and all.
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                [(ok, data)] = ask(session, f"{keys.why_explain}?decision={last};question=why")
                if ok:
                    break
            assert ok, data
            for ident in range(1, last + 1, max(1, last // 20)):
                [(ok, data)] = ask(session, f"{keys.why_explain}?decision={ident};question=all")
                assert ok, data
                assert json.loads(data)["answers"]["why"]
            # A bad crowd query is refused, naming the field.
            [(ok, data)] = ask(session, f"{keys.crowd_model}?min_revision=x;format=json")
            assert not ok and json.loads(data)["field"] == "min_revision"
        finally:
            session.close()
    run = stack.run_folder
    measured = people_measures(load_world(world_file), events, run / "sim" / TRACKS_FILE)
    assert measured is not None and measured.count == 12
    assert measured.run["path_length_m"] > 0 and len(measured.legs) == 2
    out = tmp_path / "model.png"
    drawn = subprocess.run(
        [
            *WHYNAV,
            "model",
            "plot",
            "--run",
            str(run / "model"),
            "--world",
            str(world_file),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert drawn.returncode == 0, drawn.stderr
    assert "the crowd model" in drawn.stdout and out.stat().st_size > 10_000

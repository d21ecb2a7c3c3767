"""Records nobody can forge (in the default deployment, where anyone on the router may
publish): Why and the learner take decisions and task events only from the controller's
current run, ids advance one by one, a record far ahead triggers a bounded catch-up from the
controller's log, and a second record for an id with other content is settled by that log.
One forged record can never hide, replace or delay real ones."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import msgspec
import pytest

from common.keys import Keys
from common.records import DecisionRecord, Explanation, SpatialModel, TaskEvent, TaskPage
from common.shell import open_client
from common.zenoh_conf import ZenohOptions, client_config
from services.ops.deploy import running
from services.ops.stack import Stack, StackOptions, free_port
from tests.integration.test_controller_service import Listener, ask


@pytest.fixture(scope="module")
def mission(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Keys, Listener]]:
    """A mission at six times real time: the forgeries land while the robot travels."""
    options = StackOptions(port=free_port(), robot="forged", first=9, speed=6.0)
    held: dict[str, Any] = {}

    def watch(stack: Stack) -> None:
        endpoint = stack.endpoint
        held["session"] = open_client(client_config(endpoint), endpoint)
        held["listener"] = Listener(held["session"], Keys(options.robot))

    with running(options, tmp_path_factory.mktemp("forged"), before_controller=watch):
        try:
            held["listener"].wait_for(20)
            yield held["session"], Keys(options.robot), held["listener"]
        finally:
            held["listener"].close()
            held["session"].close()


def explanation(session: Any, keys: Keys, ident: int | str) -> Explanation | None:
    replies = ask(session, f"{keys.why_explain}?decision={ident};question=all;format=msgpack")
    if replies and replies[0][0]:
        return msgspec.msgpack.decode(replies[0][1], type=Explanation)
    return None


def test_forgeries_neither_hide_replace_delay_nor_teach(mission: Any) -> None:
    session, keys, listener = mission
    real = listener.decisions[-1]
    run = real.run
    template = msgspec.structs.replace(real, scan=None)
    # 1. another run's decision 1
    session.put(
        keys.controller_decision,
        msgspec.msgpack.encode(msgspec.structs.replace(template, run="forged-run", decision=1)),
    )
    # 2. two hundred decisions of the real run, ahead of the robot, saying something else
    ahead = real.decision + 10
    for ident in range(ahead, ahead + 200):
        forged = msgspec.structs.replace(
            template, decision=ident, chosen="pause", candidates=["pause"], comments={}, vetoes={}
        )
        session.put(keys.controller_decision, msgspec.msgpack.encode(forged))
    # 3. one decision ten million ahead
    session.put(
        keys.controller_decision,
        msgspec.msgpack.encode(msgspec.structs.replace(template, decision=10_000_000)),
    )
    # 4. a reached target that never was, with decisions to make a trail of
    fake_task = 999
    for ident in range(1, 30):
        session.put(
            keys.controller_decision,
            msgspec.msgpack.encode(
                msgspec.structs.replace(
                    real, decision=ident + 5_000_000, task=fake_task, pose=(40.0, 25.0, 0.0)
                )
            ),
        )
    session.put(
        keys.controller_task,
        msgspec.msgpack.encode(
            TaskEvent(
                kind="reached",
                task=fake_task,
                decisions=29,
                decision=5_000_029,
                run=run,
                pose=(40.0, 25.0, 0.0),
                scan=real.scan,
                laser=real.laser,
            )
        ),
    )
    sent = time.monotonic()
    assert listener.done.wait(600)
    listener.wait_explained(session, keys)
    last = listener.decisions[-1].decision
    assert last > ahead + 200, "the mission should outlast the forged ids"
    # Not delayed: the robot's own decisions went on being explained as they came.
    latest = explanation(session, keys, "latest")
    assert latest is not None and latest.run == run and latest.decision == last
    # Not hidden, not replaced: every real id answers with the real decision (as the
    # controller's log has it: the listener heard the forgeries too).
    for ident in [1, 2, *range(ahead, ahead + 200, 17), last]:
        got = explanation(session, keys, ident)
        [(ok, data)] = ask(session, f"{keys.controller_decisions}?id={ident}")
        logged = msgspec.msgpack.decode(data, type=DecisionRecord)
        assert ok and got is not None and got.run == run, ident
        assert got.action == logged.chosen, (ident, got.action, logged.chosen)
    assert explanation(session, keys, 10_000_000) is None
    # Not taught: no trail or region where the forged target was.
    [(_, data)] = ask(session, keys.spatial_model)
    model = msgspec.msgpack.decode(data, type=SpatialModel)
    assert f"{run}:{fake_task}" not in model.learned
    assert not any(
        abs(m.x - 40.0) < 1e-9 and abs(m.y - 25.0) < 1e-9
        for trail in model.trails
        for m in trail.markers
    )
    assert time.monotonic() - sent < 600


def test_a_forged_copy_of_the_next_decision_is_settled_by_the_log(mission: Any) -> None:
    """A forger who wins the race to the next id: the real record, heard second, has other
    content; the controller's log decides, and the real answer is the one kept."""
    session, keys, listener = mission
    record = listener.decisions[-1]
    forged = msgspec.structs.replace(
        record, scan=None, chosen="pause", candidates=["pause"], comments={}, vetoes={}
    )
    assert isinstance(forged, DecisionRecord)
    session.put(keys.controller_decision, msgspec.msgpack.encode(forged))
    deadline = time.monotonic() + 60
    while True:
        got = explanation(session, keys, record.decision)
        if got is not None and got.action == record.chosen:
            break
        assert time.monotonic() < deadline, got
        time.sleep(0.1)  # polling the answer until the log has settled it


def test_the_secured_deployment_reaches_its_targets_and_the_companion_forges_nothing(
    tmp_path: Path,
) -> None:
    """Under --secure: the mission runs; the companion (a person's app) asks and hears
    explanations, and cannot drive, reset, forge records or stand in for a service."""
    options = StackOptions(port=free_port(), robot="secured", first=4, secure=True)
    keys = Keys(options.robot)
    held: dict[str, Any] = {}
    heard: list[bytes] = []

    def join(stack: Stack) -> None:
        """The companion listens before the mission starts: at full speed four targets can
        be over before a session opened after `ready` has subscribed."""

        def session_of(role: str) -> Any:
            config = stack.config_of(role)
            assert config is not None
            return open_client(
                ZenohOptions(router=stack.endpoint, config_file=config).config(), stack.endpoint
            )

        held["companion"], held["watcher"] = session_of("companion"), session_of("dashboard")
        held["hear"] = held["companion"].declare_subscriber(
            keys.why_explanation, lambda s: heard.append(b"x")
        )

    try:
        with running(options, tmp_path / "stack", before_controller=join):
            companion, watcher, hear = held["companion"], held["watcher"], held["hear"]
            # the queries that reach the companion's would-be Why: kept as text, so that each
            # query is dropped (and so finished) at once and never holds an ask for its timeout
            reached: list[str] = []
            impostor = companion.declare_queryable(
                keys.why_explain, lambda query: reached.append(str(query.selector))
            )
            token = companion.liveliness().declare_token(keys.alive("why"))
            assert not ask(companion, f"{keys.sim_act}?action=forward:3")  # denied: no reply
            assert not ask(companion, f"{keys.sim_reset}?x=5;y=5")
            forged = DecisionRecord(
                decision=1, tier="tier3", chosen="pause", candidates=["pause"], run="forged-run"
            )
            companion.put(keys.controller_decision, msgspec.msgpack.encode(forged))
            deadline = time.monotonic() + 300
            while True:  # the mission goes on and is explained: the companion hears it
                replies = ask(companion, f"{keys.why_explain}?decision=latest;question=why")
                if replies and replies[0][0] and heard:
                    break
                assert time.monotonic() < deadline, "the companion never got an answer"
                time.sleep(0.2)  # polling the answer
            reached.clear()  # a session hears its own queries: those are not another's
            [(ok, _)] = ask(watcher, f"{keys.why_explain}?decision=latest;question=why")
            assert ok and reached == []  # another's query never reached it
            outcomes: list[str] = []
            while True:
                [(ok, data)] = ask(watcher, f"{keys.controller_tasks}?from=0")
                page = msgspec.msgpack.decode(data, type=TaskPage)
                outcomes = [e.kind for e in page.events if e.kind in ("reached", "abandoned")]
                if any(e.kind == "mission_done" for e in page.events):
                    break
                assert time.monotonic() < deadline, f"the mission is not done: {outcomes}"
                time.sleep(0.5)  # polling the mission's progress
            [(ok, data)] = ask(watcher, f"{keys.why_explain}?decision=1;question=why")
            assert ok and msgspec.json.decode(data)["run"] != "forged-run"
            assert outcomes == ["reached"] * 4
            for resource in (token, impostor, hear):
                resource.undeclare()
    finally:
        for role in ("companion", "watcher"):
            if role in held:
                held[role].close()

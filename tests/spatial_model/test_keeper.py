"""ModelKeeper: learning once per reached target, the index kept per revision."""

from __future__ import annotations

from common.records import TaskEvent
from services.spatial_model.keeper import ModelKeeper
from tests.spatial_model.scenes import reached, walk_records


def test_a_reached_target_is_learned_once() -> None:
    keeper = ModelKeeper()
    assert keeper.index is None  # nothing learned yet
    records = walk_records()
    for record in records:
        keeper.observe_record(record)
    event = reached(records)
    assert keeper.observe_event(event)
    model = keeper.model
    assert model.revision == 1 and model.learned == ["r:0"] and model.regions
    assert model.laser == records[0].laser
    assert not keeper.observe_event(event)  # a replayed event teaches nothing again
    assert keeper.model.revision == 1
    index = keeper.index
    assert index is not None and index.revision == 1 and keeper.index is index


def test_started_and_abandoned_tasks_change_nothing() -> None:
    keeper = ModelKeeper()
    records = walk_records()
    for record in records:
        keeper.observe_record(record)
    assert not keeper.observe_event(TaskEvent(kind="started", task=0, run="r"))
    assert not keeper.observe_event(reached(records, kind="abandoned"))
    assert keeper.model.revision == 0


def test_a_second_run_over_the_same_task_teaches_again() -> None:
    keeper = ModelKeeper()
    for run in ("a", "b"):
        records = walk_records(run=run)
        for record in records:
            keeper.observe_record(record)
        assert keeper.observe_event(reached(records))
    assert keeper.model.learned == ["a:0", "b:0"] and len(keeper.model.trails) == 2

"""The learner's folder: a model saved is the model loaded; a save cut short changes nothing."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from services.spatial_model import store
from services.spatial_model.keeper import ModelKeeper
from tests.spatial_model.scenes import reached, walk_records


def learned() -> ModelKeeper:
    keeper = ModelKeeper()
    records = walk_records()
    for record in records:
        keeper.observe_record(record)
    keeper.observe_event(reached(records))
    return keeper


def test_a_saved_model_and_its_traces_load_as_they_were(tmp_path: Path) -> None:
    keeper = learned()
    store.save(tmp_path, keeper.model, keeper.traces)
    model, traces = store.load(tmp_path)
    assert model == keeper.model
    assert len(traces) == len(keeper.traces)
    for a, b in zip(traces, keeper.traces, strict=True):
        np.testing.assert_array_equal(a, b)


def test_an_empty_folder_is_an_empty_model(tmp_path: Path) -> None:
    model, traces = store.load(tmp_path / "nothing")
    assert model.revision == 0 and traces == []


def test_a_save_cut_short_leaves_the_last_model(tmp_path: Path) -> None:
    keeper = learned()
    store.save(tmp_path, keeper.model, keeper.traces)
    (tmp_path / (store.MODEL_FILE + ".tmp")).write_bytes(b"\x00half a model")  # the crash
    model, _ = store.load(tmp_path)
    assert model == keeper.model

"""The learner's state in the run folder, written atomically after each learning step, so
that a restarted service carries on from exactly what it had learned."""

from __future__ import annotations

import os
from pathlib import Path

import msgspec
import numpy as np

from common.files import write_atomically
from common.records import SpatialModel

MODEL_FILE = "spatial_model.msgpack"
TRACES_FILE = "spatial_traces.npz"


def save(
    folder: str | Path, model: SpatialModel, traces: list[np.ndarray], encoded: bytes | None = None
) -> None:
    """Keep the model and the traces (`encoded`: the model's MessagePack, when made already)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / (TRACES_FILE + ".tmp.npz")
    np.savez(tmp, *traces)
    os.replace(tmp, folder / TRACES_FILE)
    # the model last: it commits
    write_atomically(
        folder / MODEL_FILE, encoded if encoded is not None else msgspec.msgpack.encode(model)
    )


def load(folder: str | Path) -> tuple[SpatialModel, list[np.ndarray]]:
    """The saved model and traces, or an empty model if nothing was saved yet."""
    folder = Path(folder)
    model_path = folder / MODEL_FILE
    if not model_path.exists():
        return SpatialModel(), []
    model = msgspec.msgpack.decode(model_path.read_bytes(), type=SpatialModel)
    traces: list[np.ndarray] = []
    if (folder / TRACES_FILE).exists():
        with np.load(folder / TRACES_FILE) as data:
            traces = [data[f"arr_{i}"] for i in range(len(data.files))]
    return model, traces

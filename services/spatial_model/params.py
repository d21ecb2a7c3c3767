"""The learner's parameters, as data (`params.toml`), each overridable."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, fields, replace
from importlib import resources


@dataclass(frozen=True)
class LearningParams:
    door_a: float = 1.35
    door_b: float = 1.3
    exit_merge_distance: float = 0.5
    trail_sense_limit: float = 25.0
    trail_sense_beams: int = 4
    conveyor_cell: float = 2.0
    dead_end_spread: float = 1.5707963267948966

    def with_overrides(self, pairs: list[str]) -> LearningParams:
        """`name=value` pairs (e.g. `door_a=1.2`), checked against the field names."""
        known = {f.name: f.type for f in fields(self)}
        changes: dict[str, float | int] = {}
        for pair in pairs:
            name, sep, value = pair.partition("=")
            if not sep or name not in known:
                raise ValueError(
                    f"{pair!r}: expected NAME=VALUE with NAME one of {', '.join(known)}"
                )
            changes[name] = int(value) if known[name] == "int" else float(value)
        return replace(self, **changes)  # type: ignore[arg-type]


def load_params() -> LearningParams:
    text = resources.files("services.spatial_model").joinpath("params.toml").read_text("utf-8")
    data = tomllib.loads(text)
    return LearningParams(
        door_a=data["doors"]["a"],
        door_b=data["doors"]["b"],
        exit_merge_distance=data["exits"]["merge_distance"],
        trail_sense_limit=data["trails"]["sense_limit"],
        trail_sense_beams=data["trails"]["sense_beams"],
        conveyor_cell=data["conveyors"]["cell"],
        dead_end_spread=data["dead_end"]["spread"],
    )

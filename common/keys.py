"""The Zenoh key expressions of docs/interfaces.md, built in one place."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources

DEFAULT_ROBOT = "freight"
SERVICES = ("sim", "controller", "spatial_model", "why")


@dataclass(frozen=True)
class Keys:
    """Every key of one robot, under `whynav/<robot>`."""

    robot: str = DEFAULT_ROBOT

    def __post_init__(self) -> None:
        if not self.robot or any(c in self.robot for c in "/*$?#"):
            raise ValueError(f"robot name {self.robot!r} may not be empty or hold / * $ ? #")

    @property
    def prefix(self) -> str:
        return f"whynav/{self.robot}"

    @property
    def sim_act(self) -> str:
        return f"{self.prefix}/sim/act"

    @property
    def sim_state(self) -> str:
        return f"{self.prefix}/sim/state"

    @property
    def sim_world(self) -> str:
        return f"{self.prefix}/sim/world"

    @property
    def sim_reset(self) -> str:
        return f"{self.prefix}/sim/reset"

    @property
    def sim_scan(self) -> str:
        return f"{self.prefix}/sim/scan"

    @property
    def sim_people(self) -> str:
        return f"{self.prefix}/sim/people"

    @property
    def sim_people_truth(self) -> str:
        return f"{self.prefix}/sim/people_truth"

    @property
    def controller_decision(self) -> str:
        return f"{self.prefix}/controller/decision"

    @property
    def controller_decisions(self) -> str:
        return f"{self.prefix}/controller/decisions"

    @property
    def controller_task(self) -> str:
        return f"{self.prefix}/controller/task"

    @property
    def controller_tasks(self) -> str:
        return f"{self.prefix}/controller/tasks"

    @property
    def controller_run(self) -> str:
        return f"{self.prefix}/controller/run"

    @property
    def controller_occupancy(self) -> str:
        return f"{self.prefix}/controller/occupancy"

    @property
    def controller_evaluate(self) -> str:
        return f"{self.prefix}/controller/evaluate"

    @property
    def spatial_model(self) -> str:
        return f"{self.prefix}/spatial_model/model"

    @property
    def spatial_update(self) -> str:
        return f"{self.prefix}/spatial_model/update"

    @property
    def crowd_model(self) -> str:
        return f"{self.prefix}/spatial_model/crowd"

    @property
    def crowd_update(self) -> str:
        return f"{self.prefix}/spatial_model/crowd_update"

    @property
    def why_explain(self) -> str:
        return f"{self.prefix}/why/explain"

    @property
    def why_explanation(self) -> str:
        return f"{self.prefix}/why/explanation"

    @property
    def dashboard(self) -> str:
        return f"{self.prefix}/dashboard"

    def alive(self, service: str) -> str:
        return f"{self.prefix}/alive/{service}"

    def info(self, service: str) -> str:
        return f"{self.prefix}/{service}/info"

    def full(self, key: str) -> str:
        """`controller/decision` -> `whynav/<robot>/controller/decision`; a key that already
        starts with `whynav/` is kept as it is."""
        key = key.strip().strip("/")
        return key if key.startswith("whynav/") else f"{self.prefix}/{key}"


@dataclass(frozen=True)
class KeyInfo:
    """One row of the key table (common/data/keys.toml)."""

    key: str
    kind: str
    service: str
    record: str
    what: str
    #: The selector parameters a queryable takes; None for a key that is no queryable.
    parameters: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.parameters is not None:
            object.__setattr__(self, "parameters", tuple(self.parameters))


@cache
def key_table() -> tuple[KeyInfo, ...]:
    """What travels on every key, as the docs and `whynav keys` tell it."""
    text = resources.files("common").joinpath("data/keys.toml").read_text("utf-8")
    return tuple(KeyInfo(**row) for row in tomllib.loads(text)["key"])


def parameters_of(key: str) -> frozenset[str] | None:
    """The selector parameters the queryable at `key` (whole, `whynav/<robot>/...`) takes;
    None when the key table does not list it as a queryable."""
    short = key.split("/", 2)[2] if key.startswith("whynav/") and key.count("/") >= 2 else key
    name = short.partition("/")[2]
    for row in key_table():
        if row.parameters is not None and row.key in (short, f"<service>/{name}"):
            return frozenset(row.parameters)
    return None

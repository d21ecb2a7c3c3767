"""The Zenoh key expressions of interfaces.md, built in one place."""

from __future__ import annotations

from dataclasses import dataclass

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
    def controller_decision(self) -> str:
        return f"{self.prefix}/controller/decision"

    @property
    def controller_decisions(self) -> str:
        return f"{self.prefix}/controller/decisions"

    @property
    def controller_task(self) -> str:
        return f"{self.prefix}/controller/task"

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
    def why_explain(self) -> str:
        return f"{self.prefix}/why/explain"

    @property
    def why_explanation(self) -> str:
        return f"{self.prefix}/why/explanation"

    def alive(self, service: str) -> str:
        return f"{self.prefix}/alive/{service}"

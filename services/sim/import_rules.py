"""The thresholds of the Menge import (menge_rules.toml), read once into a frozen record."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any


@dataclass(frozen=True)
class ImportRules:
    decimals: int
    start_too_close: float
    start_lattice: float
    start_search: float
    start_clearance: float
    on_wall: float
    grid: float
    robot_radius: float
    reach: float
    max_file_bytes: int


def parse_import_rules(data: dict[str, Any]) -> ImportRules:
    """Rules from the decoded TOML; a missing or non-positive value is a KeyError/ValueError
    naming it (the file ships with whynav, so this guards edits to it)."""
    start, targets, limits = data["start"], data["targets"], data["limits"]
    rules = ImportRules(
        decimals=int(data["decimals"]),
        start_too_close=float(start["too_close"]),
        start_lattice=float(start["lattice"]),
        start_search=float(start["search"]),
        start_clearance=float(start["clearance"]),
        on_wall=float(targets["on_wall"]),
        grid=float(targets["grid"]),
        robot_radius=float(targets["robot_radius"]),
        reach=float(targets["reach"]),
        max_file_bytes=int(limits["max_file_bytes"]),
    )
    for field, value in vars(rules).items():
        if not value > 0:
            raise ValueError(f"menge_rules.toml: {field} must be positive, not {value}")
    return rules


@cache
def default_import_rules() -> ImportRules:
    text = resources.files("services.sim").joinpath("menge_rules.toml").read_text("utf-8")
    return parse_import_rules(tomllib.loads(text))

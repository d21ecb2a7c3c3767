"""The crowd model's parameters: `crowd.toml`, decoded strictly into Structs."""

from __future__ import annotations

import tomllib
from functools import cache
from importlib import resources

import msgspec


class GridParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    cell: float
    grow_margin: float
    max_cells: int


class ObserveParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    period: float
    samples: int
    fraction: float
    risk_radius: float


class DiscountParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    alpha: float


class CusumParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    increase: float
    increase_threshold: float
    decrease: float
    decrease_threshold: float
    rate_floor: float


class CrowdParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    grid: GridParams
    observe: ObserveParams
    discount: DiscountParams
    cusum: CusumParams


@cache
def crowd_params() -> CrowdParams:
    text = resources.files("services.spatial_model").joinpath("crowd.toml").read_text("utf-8")
    return msgspec.convert(tomllib.loads(text), CrowdParams)

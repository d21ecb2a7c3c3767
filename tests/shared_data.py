"""Where the team's shared specs and worlds live: ../shared beside the checkout."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def shared_dir() -> Path:
    path = Path(os.environ.get("WHYNAV_SHARED", REPO.parent / "shared"))
    if not (path / "spec").is_dir():
        pytest.fail(f"the shared folder is missing: {path} (set WHYNAV_SHARED)")
    return path

"""The team's shared specs and worlds (../shared beside the checkout, or $WHYNAV_SHARED).

A user's clone has no shared folder: tests that need one of its files skip, naming the
file, and everything else runs on the project's own data (tests/data, shipped worlds).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: Test data kept in the project: facts the tests check against, such as the original
#: Why node's outputs (tests/data/why_vectors.jsonl, from ../shared/spec).
DATA = REPO / "tests" / "data"


def shared_dir() -> Path:
    """Where the shared folder would be (it may not exist)."""
    return Path(os.environ.get("WHYNAV_SHARED", REPO.parent / "shared"))


def shared_file(*parts: str) -> Path:
    """A file of the shared folder, or skip the test saying which file is missing."""
    path = shared_dir().joinpath(*parts)
    if not path.exists():
        pytest.skip(f"needs {path} (the team's shared folder; set WHYNAV_SHARED to use another)")
    return path


HUNTER_10 = ("worlds", "hunter-10.json")

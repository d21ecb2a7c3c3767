"""What every test shares: Hypothesis keeps its examples and its own caches (the constants
and Unicode tables it writes beside them) under the environment's cache (the venv), not in
the checkout, so a test run leaves nothing in the clone but .venv."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir
from hypothesis.database import DirectoryBasedExampleDatabase

_IN_A_VENV = sys.prefix != sys.base_prefix
CACHE = Path(sys.prefix if _IN_A_VENV else tempfile.gettempdir()) / "cache" / "whynav-tests"

set_hypothesis_home_dir(CACHE / "hypothesis-home")
settings.register_profile(
    "whynav", database=DirectoryBasedExampleDatabase(str(CACHE / "hypothesis"))
)
settings.load_profile("whynav")

"""The `whynav` command as the tests run it: this checkout's code, in this interpreter."""

from __future__ import annotations

import sys

WHYNAV = [sys.executable, "-m", "services.ops.cli"]

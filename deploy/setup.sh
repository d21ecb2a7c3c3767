#!/usr/bin/env bash
# Create .venv with the machine's python3 and install whynav with its test tools.
# Idempotent: re-installs only when pyproject.toml changed since the last run.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
venv="$root/.venv"
stamp="$venv/.whynav-installed"
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ]; then
    echo "setup: creating $venv"
    python3 -m venv "$venv"
fi
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] \
    && "$venv/bin/python" -c "import common, services.why, msgspec" 2>/dev/null; then
    echo "setup: up to date"
    exit 0
fi
echo "setup: installing whynav and its test tools (log: .venv/setup.log)"
if ! { "$venv/bin/python" -m pip install --upgrade pip \
        && "$venv/bin/python" -m pip install -e ".[test]"; } > "$venv/setup.log" 2>&1; then
    tail -n 30 "$venv/setup.log"
    echo "setup: FAILED (see .venv/setup.log)"
    exit 1
fi
# numba compiles the laser and the planner on first use (seconds): do it now, not in a run.
"$venv/bin/python" -m services.controller.warm >> "$venv/setup.log" 2>&1 \
    || echo "setup: the planner could not be compiled ahead (see .venv/setup.log); it will be on first use"
echo "$want" > "$stamp"
echo "setup: done"

#!/usr/bin/env bash
# The project's test command: set up, then ruff, mypy and pytest; non-zero on any failure.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash deploy/setup.sh || { echo "test: setup failed"; exit 1; }
bin="$root/.venv/bin"
status=0
echo "== ruff check"; "$bin/ruff" check . || status=1
echo "== ruff format --check"; "$bin/ruff" format --check . || status=1
echo "== mypy"; "$bin/mypy" || status=1
echo "== pytest"; "$bin/pytest" -q "$@" || status=1
if [ "$status" -ne 0 ]; then echo "test: FAILED"; else echo "test: all checks passed"; fi
exit "$status"

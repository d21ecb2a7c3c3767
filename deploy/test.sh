#!/usr/bin/env bash
# The project's test command: set up, then ruff, mypy and pytest; non-zero on any failure.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash deploy/setup.sh || { echo "test: setup failed"; exit 1; }
# The live view's browser tests drive Debian's chromium (playwright cannot download a browser
# here). As root, install it when missing; otherwise those tests skip, naming what is missing.
if ! command -v chromium >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "test: installing chromium for the browser tests (log: .venv/chromium.log)"
    { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium; } \
        > .venv/chromium.log 2>&1 || echo "test: chromium could not be installed; browser tests will skip"
fi
# Speech tests write WAVs with Debian's espeak-ng (services/why/speech.py); installed the same way.
if ! command -v espeak-ng >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "test: installing espeak-ng for the speech tests (log: .venv/espeak-ng.log)"
    { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y espeak-ng; } \
        > .venv/espeak-ng.log 2>&1 || echo "test: espeak-ng could not be installed; speech tests will skip"
fi
bin="$root/.venv/bin"
# Every cache of the tools and the tests in the venv, so a run leaves nothing in the clone
# but .venv (numba's compiled kernels: services/__init__.py, the same place as setup.sh's).
cache="$root/.venv/cache"
export RUFF_CACHE_DIR="$cache/ruff" MYPY_CACHE_DIR="$cache/mypy" PYTHONPYCACHEPREFIX="$cache/pycache"
export HYPOTHESIS_STORAGE_DIRECTORY="$cache/whynav-tests/hypothesis-home"
status=0
echo "== ruff check"; "$bin/ruff" check . || status=1
echo "== ruff format --check"; "$bin/ruff" format --check . || status=1
echo "== mypy"; "$bin/mypy" || status=1
echo "== pytest"; "$bin/pytest" -q -o cache_dir="$cache/pytest" "$@" || status=1
if [ "$status" -ne 0 ]; then echo "test: FAILED"; else echo "test: all checks passed"; fi
exit "$status"

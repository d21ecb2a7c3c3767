#!/usr/bin/env bash
# Say what deploy/up.sh started and what of it still runs.
set -euo pipefail
cd "$(dirname "$0")/.."
exec .venv/bin/whynav status "$@"

#!/usr/bin/env bash
# Stop what deploy/up.sh started (and only that): deploy/down.sh --port P [--router E --robot R].
set -euo pipefail
cd "$(dirname "$0")/.."
exec .venv/bin/whynav down "$@"

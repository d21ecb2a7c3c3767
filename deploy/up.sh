#!/usr/bin/env bash
# Start the Zenoh router and the four whynav services in the background; waits until every
# liveliness token is present, then prints how to ask. Options: --port P, --router ENDPOINT,
# --world FILE, --targets SET, --robot NAME, --seed N (see: .venv/bin/whynav up --help).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh >/dev/null
exec .venv/bin/whynav up "$@"

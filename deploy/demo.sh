#!/usr/bin/env bash
# The project's main job: on a fresh clone it sets itself up, starts everything on the
# default world, shows decision by decision what the robot does and why, prints a summary
# and stops everything. --targets N cuts the tour to N targets; other options as up.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
exec .venv/bin/whynav demo "$@"

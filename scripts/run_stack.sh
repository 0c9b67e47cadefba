#!/usr/bin/env bash
# The main job: set up from nothing, then run the whole stack (four nodes and the MCAP recorder,
# each its own process) on the embedded default path until the robot is at the goal.
# Extra arguments go to `run_stack` (see `run_stack --help`).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck source=/dev/null
. scripts/env.sh
exec run_stack "$@"

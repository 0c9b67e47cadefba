#!/usr/bin/env bash
# The test command: set up from nothing (scripts/bootstrap.sh), then run the whole suite.
# Extra arguments go to pytest (e.g. scripts/test.sh -k planner).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/bootstrap.sh
# shellcheck source=/dev/null
. scripts/env.sh
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
set +e
python -m pytest test "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "test: no tests were collected; that is a failure" >&2
    exit 1
fi
exit "$rc"

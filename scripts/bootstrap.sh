#!/usr/bin/env bash
# Create the project environment from nothing, or bring it up to date in seconds:
#   1. .venv with the packages of requirements.txt, every dependency held to constraints.txt
#      (skipped when neither file changed);
#   2. `colcon build --symlink-install` of this ament_python package into install/.
# Source scripts/env.sh afterwards (the run and test scripts do) to use the result.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
python="${PYTHON:-python3}"
venv="$root/.venv"
stamp="$venv/.requirements.sha256"
want="$(cat requirements.txt constraints.txt | sha256sum | cut -d' ' -f1)"

if [ ! -x "$venv/bin/python" ]; then
    echo "bootstrap: creating $venv with $("$python" --version)"
    "$python" -m venv "$venv"
fi
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "bootstrap: installing pinned packages (requirements.txt, constraints.txt)"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip==24.3.1
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.txt \
        -c constraints.txt
    echo "$want" > "$stamp"
fi

# shellcheck source=/dev/null
. "$venv/bin/activate"
export AMENT_PREFIX_PATH="$venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
echo "bootstrap: colcon build"
colcon --log-base log build --symlink-install --base-paths "$root" \
    --event-handlers console_cohesion- status- summary- >/dev/null \
    || { echo "bootstrap: colcon build failed; see log/latest_build" >&2; exit 1; }
echo "bootstrap: ready (source scripts/env.sh)"

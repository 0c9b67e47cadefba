# Source me: activates .venv and the colcon install/ overlay built by scripts/bootstrap.sh.
_rsr_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=/dev/null
. "$_rsr_root/.venv/bin/activate"
export AMENT_PREFIX_PATH="$_rsr_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# shellcheck source=/dev/null
. "$_rsr_root/install/setup.bash"
# The package's executables (what `ros2 run ros_sphere_robot <exe>` starts) as plain commands.
export PATH="$_rsr_root/install/ros_sphere_robot/lib/ros_sphere_robot:$PATH"
unset _rsr_root
# Small matrices only: one BLAS thread avoids oversubscribing the 2 cores (nodes do the same).
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"

# Source me: activates .venv and the colcon install/ overlay built by scripts/bootstrap.sh.
_rsr_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# colcon's setup scripts read unset variables: allow that while sourcing, then restore.
case $- in *u*) _rsr_nounset=1; set +u ;; *) _rsr_nounset= ;; esac
# shellcheck source=/dev/null
. "$_rsr_root/.venv/bin/activate"
export AMENT_PREFIX_PATH="$_rsr_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# shellcheck source=/dev/null
. "$_rsr_root/install/setup.bash"
# The package's executables (what `ros2 run ros_sphere_robot <exe>` starts) as plain commands.
export PATH="$_rsr_root/install/ros_sphere_robot/lib/ros_sphere_robot:$PATH"
[ -n "$_rsr_nounset" ] && set -u
unset _rsr_root _rsr_nounset
# Small matrices only: one BLAS thread avoids oversubscribing the 2 cores (nodes do the same).
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"

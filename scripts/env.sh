# Source this file to get the project's ROS 2 environment in a shell:
#   source scripts/env.sh
# It activates .venv (rclpy and the ros-jazzy wheels), points the ament index at the venv,
# sources the colcon workspace and keeps DDS discovery on this machine.
# The sourced ROS setup scripts read unset variables: relax `set -u` while sourcing.
case $- in *u*) _tt_nounset=1; set +u ;; *) _tt_nounset= ;; esac
_tt_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck disable=SC1091
. "$_tt_root/.venv/bin/activate"
export AMENT_PREFIX_PATH="$_tt_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$_tt_root/.venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export MPLBACKEND="${MPLBACKEND:-Agg}"
# Several processes share two cores: one BLAS thread each is 5-10x faster than oversubscribing.
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
if [ -f "$_tt_root/ros2_ws/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  . "$_tt_root/ros2_ws/install/setup.bash"
  # Without the ros2 CLI, put each package's executables (install/<pkg>/lib/<pkg>, where
  # `ros2 run` looks) on PATH so every node starts with its own name.
  for _tt_bin in "$_tt_root"/ros2_ws/install/*/lib/*/; do
    case ":$PATH:" in *":${_tt_bin%/}:"*) ;; *) PATH="${_tt_bin%/}:$PATH" ;; esac
  done
  export PATH
  unset _tt_bin
fi
unset _tt_root
if [ -n "$_tt_nounset" ]; then set -u; fi
unset _tt_nounset

#!/usr/bin/env bash
# Run a command inside the BIRS environment: the venv first on PATH, the catkin
# devel space sourced, ROS logs kept inside the build tree, tests/ on the package path.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -f "$root/devel/setup.bash" ]; then
  echo "with_ros: $root/devel/setup.bash missing — run 'make setup' first" >&2
  exit 1
fi
# catkin's setup.bash hands its positional arguments to _setup_util.py, which would swallow
# e.g. a --help meant for the command: source it with none.
cmd_args=("$@")
set --
# shellcheck disable=SC1091
source "$root/devel/setup.bash"
export PATH="$root/.venv/bin:$PATH"
export ROS_HOME="${ROS_HOME:-$root/build/ros_home}"
export ROS_PACKAGE_PATH="$root/tests:$ROS_PACKAGE_PATH"
# bytecode in one tree under build/ (as the Makefile): faster node starts, a clean src/
unset PYTHONDONTWRITEBYTECODE
export PYTHONPYCACHEPREFIX="${PYTHONPYCACHEPREFIX:-$root/build/pycache}"
# roslaunch imports distutils: the standard one, not setuptools' stand-in (0.2 s per roslaunch)
export SETUPTOOLS_USE_DISTUTILS=stdlib
exec "${cmd_args[@]}"

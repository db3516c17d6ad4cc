#!/bin/bash
# roslaunch <machine> env-loader of launch/fleet.launch: on each computer of the fleet, the BIRS
# workspace's environment (its devel space and, when present, its .venv), then the node's command.
# ROS_MASTER_URI and ROS_IP come from the computer's own environment (see the README, "A fleet").
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$here/devel/setup.bash"
if [ -d "$here/.venv/bin" ]; then
    export PATH="$here/.venv/bin:$PATH"
fi
exec "$@"

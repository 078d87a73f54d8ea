# Source this to use the workspace by hand:  source setup/env.sh
# (the workspace's devel space on top of Debian's ROS, and the venv's python3 first on PATH)
AGSIM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export AGSIM_ROOT
# shellcheck disable=SC1091
source "$AGSIM_ROOT/devel/setup.bash"
export PATH="$AGSIM_ROOT/.venv/bin:$PATH"
export ROS_PACKAGE_PATH="${ROS_PACKAGE_PATH:-$AGSIM_ROOT/src}:/usr/share"
export ROSCONSOLE_FORMAT='[${severity}] [${node}]: ${message}'
export PYTHONDONTWRITEBYTECODE=1
# ROS nodes advertise $ROS_HOSTNAME (or $ROS_IP, else the host name). Where the host name does not
# resolve (a container, a build step) nodes cannot reach each other: default to localhost then.
# Set ROS_HOSTNAME or ROS_IP to a reachable name/address for several machines or containers.
if [ -z "${ROS_HOSTNAME:-}${ROS_IP:-}" ] && ! getent hosts "$(uname -n)" >/dev/null 2>&1; then
  export ROS_HOSTNAME=localhost
fi

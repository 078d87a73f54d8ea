#!/usr/bin/env bash
# The image's entrypoint: the workspace environment (setup/env.sh: the devel space, the venv, and a
# ROS_HOSTNAME that resolves when neither ROS_HOSTNAME nor ROS_IP is given), then the command.
# shellcheck disable=SC1091
source /agsim/setup/env.sh
exec "$@"

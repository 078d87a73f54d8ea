#!/usr/bin/env bash
# make demo: the thesis' arm experiments end to end in the simulator (agsim_bringup's orchestrator).
# Runs inside the workspace environment (tools/in_env.sh). Arguments go to the orchestrator, e.g.
#   make demo ARGS="--out /tmp/demo --quick"      (see: rosrun agsim_bringup demo --help)
# A bare folder name is taken as the output folder:  make demo ARGS=out2
set -uo pipefail
args=("$@")
if [ ${#args[@]} -eq 1 ] && [ "${args[0]#-}" = "${args[0]}" ]; then
  args=(--out "${args[0]}")
fi
exec rosrun agsim_bringup demo "${args[@]}"

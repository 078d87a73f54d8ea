#!/usr/bin/env bash
# Build the catkin workspace (Release); incremental, so a second run does no work.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export PATH="$ROOT/.venv/bin:$PATH"
JOBS="${AGSIM_JOBS:-$(nproc)}"
# one build at a time in this workspace (several shells or agents may ask at once)
exec 9>/tmp/agsim-build.lock
flock 9
if [ -f build/CMakeCache.txt ] && [ -f devel/setup.bash ]; then
  echo "[build] catkin_make (incremental)"
  catkin_make -j"$JOBS" > build/catkin_make.log 2>&1 || { tail -50 build/catkin_make.log; exit 1; }
else
  echo "[build] catkin_make (first build, Release)"
  mkdir -p build
  catkin_make -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE="$ROOT/.venv/bin/python3" \
    -DCATKIN_ENABLE_TESTING=ON -j"$JOBS" > build/catkin_make.log 2>&1 \
    || { tail -80 build/catkin_make.log; exit 1; }
fi
echo "[build] ok ($(grep -c 'Built target' build/catkin_make.log || true) targets)"

#!/usr/bin/env bash
# One-time, idempotent set-up of a Debian 12 machine (run as root): Debian packages from
# setup/debian-packages.txt, a venv with pybullet that sees Debian's ROS Python, then the
# catkin workspace build. Each step is skipped when already done.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
say() { printf '[setup] %s\n' "$*"; }

# 1. Debian packages --------------------------------------------------------------------
mapfile -t PKGS < <(grep -v '^\s*#' setup/debian-packages.txt | sed '/^\s*$/d')
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${#missing[@]} Debian packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  say "Debian packages: all ${#PKGS[@]} present"
fi

# 2. venv with pybullet reaching Debian's Python -----------------------------------------
REQ_SUM="$(sha256sum setup/requirements.txt | cut -d' ' -f1)"
if [ ! -x .venv/bin/python3 ] || [ "$(cat .venv/.requirements.sha 2>/dev/null)" != "$REQ_SUM" ]; then
  say "creating venv .venv (Debian python3, system site packages) and installing setup/requirements.txt"
  [ -x .venv/bin/python3 ] || /usr/bin/python3 -m venv --system-site-packages .venv
  .venv/bin/pip install -q --disable-pip-version-check -r setup/requirements.txt
  echo "$REQ_SUM" > .venv/.requirements.sha
else
  say "venv: up to date"
fi
.venv/bin/python3 -c "import pybullet, rospy, PyKDL" >/dev/null 2>&1 \
  || { echo "[setup] venv cannot import pybullet/rospy/PyKDL" >&2; exit 1; }

# 3. build --------------------------------------------------------------------------------
bash setup/build.sh

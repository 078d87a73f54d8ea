#!/usr/bin/env bash
# Run a command inside the workspace environment (devel space + venv).
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/setup/env.sh"
cd "$ROOT" && exec "$@"

#!/usr/bin/env bash
# List the project's Python files (modules, scripts without .py, tests, tools) for the linter.
# In a git checkout: git's list (tracked and untracked, not ignored). Without git (a container's
# build context has no .git): a search of the tree that skips what .gitignore and .dockerignore
# leave out (build, devel, install, .venv, out, hidden directories, __pycache__).
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 1
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  py() { git ls-files --cached --others --exclude-standard -- '*.py'; }
  scripts() { git ls-files --cached --others --exclude-standard -- 'src/*/scripts/*' 'src/*/nodes/*'; }
else
  tree() {
    find . -mindepth 1 \( -path ./build -o -path ./devel -o -path ./install -o -path ./.venv -o -path ./out \
      -o -name '.*' -o -name __pycache__ \) -prune -o -type f "$@" -print | sed 's|^\./||'
  }
  py() { tree -name '*.py'; }
  scripts() { tree \( -path './src/*/scripts/*' -o -path './src/*/nodes/*' \); }
fi
{
  py
  for f in $(scripts); do
    head -1 "$f" | grep -q python && echo "$f"
  done
} | sort -u | while read -r f; do [ -f "$f" ] && echo "$f"; done

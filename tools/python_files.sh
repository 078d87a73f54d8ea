#!/usr/bin/env bash
# List the project's Python files (modules, scripts without .py, tests, tools) for the linter.
cd "$(dirname "${BASH_SOURCE[0]}")/.." || exit 1
{
  git ls-files --cached --others --exclude-standard -- '*.py'
  for f in $(git ls-files --cached --others --exclude-standard -- 'src/*/scripts/*' 'src/*/nodes/*'); do
    head -1 "$f" | grep -q python && echo "$f"
  done
} | sort -u | while read -r f; do [ -f "$f" ] && echo "$f"; done

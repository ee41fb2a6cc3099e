#!/usr/bin/env bash
# Style that checks itself.
#   tools/lint.sh           ruff's lint rules on every Python file (pyproject.toml [tool.ruff.lint])
#   tools/lint.sh --format  also the formatting: ruff format (pyproject.toml [tool.ruff], 120 columns;
#                           Markdown excluded) and clang-format (.clang-format: Google style, 120
#                           columns) on every file; tools/test.sh runs this first and fails on any drift
#   tools/lint.sh --fix     rewrite in place: ruff check --fix, ruff format, clang-format -i
# ruff and clang-format are pinned in tools/requirements-dev.txt; tools/setup.sh installs them into .venv.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
BIN="${BRDFMIX_LINT_BIN:-$ROOT/.venv/bin}"
RUFF="$BIN/ruff"
CLANG_FORMAT="$BIN/clang-format"
for tool in "$RUFF" "$CLANG_FORMAT"; do
  if [ ! -x "$tool" ]; then
    echo "lint: $tool not found; run tools/setup.sh (it installs tools/requirements-dev.txt into .venv)" >&2
    exit 2
  fi
done
mapfile -t CXX < <(git ls-files -- 'native/*.h' 'native/*.cpp')
mode="${1:-}"
case "$mode" in
  "" | --format | --fix) ;;
  *) echo "usage: tools/lint.sh [--format | --fix]" >&2; exit 2 ;;
esac
if [ "$mode" = "--fix" ]; then
  "$RUFF" check --fix .
  "$RUFF" format .
  "$CLANG_FORMAT" -i --style=file "${CXX[@]}"
  exit 0
fi
status=0
echo "== ruff check"
"$RUFF" check . || status=1
if [ "$mode" = "--format" ]; then
  echo "== ruff format --check"
  "$RUFF" format --check . || status=1
  echo "== clang-format (${#CXX[@]} files)"
  "$CLANG_FORMAT" --dry-run --Werror --style=file "${CXX[@]}" || status=1
fi
[ $status -eq 0 ] || echo "lint: findings above; tools/lint.sh --fix rewrites what can be rewritten" >&2
exit $status

#!/usr/bin/env bash
# One entry point that sets itself up: creates .venv (Python >= 3.10) and installs the
# package with its test extras the first time, or when pyproject.toml changed, then runs
#   bash dev.sh test [pytest args]     the test suite (what CI runs)
#   bash dev.sh <command> [args]       any spherebot-mj command, e.g. validate, simulate
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
VENV=${SPHEREBOT_VENV:-.venv}
if ! "$PY" -c 'import sys; sys.exit(sys.version_info < (3, 10))' 2>/dev/null; then
  echo "error: $PY is not Python >= 3.10; set PYTHON=/path/to/python3.11" >&2
  exit 2
fi
if [ ! -x "$VENV/bin/python" ]; then
  echo "setting up $VENV (first run only) ..." >&2
  "$PY" -m venv "$VENV"
fi
stamp="$VENV/.spherebot-installed"
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  "$VENV/bin/python" -m pip install --quiet --upgrade pip
  "$VENV/bin/python" -m pip install --quiet -e ".[test]"
  touch "$stamp"
fi
cmd=${1:-}
case "$cmd" in
  test) shift; exec "$VENV/bin/python" -m pytest -n auto "$@" ;;
  "") exec "$VENV/bin/spherebot-mj" --help ;;
  *) exec "$VENV/bin/spherebot-mj" "$@" ;;
esac

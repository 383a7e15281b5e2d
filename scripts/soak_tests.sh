#!/usr/bin/env bash
# Run the test suite N times (default 20) in random order, a new seed each time; stop at
# the first failure and print its seed. Rerun that order with:
#   .venv/bin/python -m pytest -n auto --randomly-seed=SEED
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-20}
PY=${PYTHON:-.venv/bin/python}
"$PY" -c "import pytest_randomly" 2>/dev/null || "$PY" -m pip install --quiet "pytest-randomly>=3.15"
for i in $(seq 1 "$N"); do
  seed=$((RANDOM * 32768 + RANDOM))
  if ! "$PY" -m pytest -q -n auto -p no:cacheprovider --randomly-seed="$seed" > /tmp/soak-$i.log 2>&1; then
    tail -30 /tmp/soak-$i.log
    echo "run $i of $N FAILED with seed $seed (log /tmp/soak-$i.log)"
    exit 1
  fi
  echo "run $i of $N passed (seed $seed): $(tail -1 /tmp/soak-$i.log)"
done

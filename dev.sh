#!/usr/bin/env bash
# One entry point that sets itself up, then runs
#   bash dev.sh test [pytest args]            the test suite (what CI runs), on the locked versions
#   bash dev.sh test --latest [pytest args]   the suite on the newest versions pyproject.toml allows
#   bash dev.sh <command> [args]              any spherebot-mj command, e.g. validate, simulate
#
# Set-up: the exact versions in uv.lock are installed into .venv with uv (`uv sync --frozen`),
# so two clones get the same MuJoCo, NumPy, ... whenever they are made. Commands other than
# `test` need only the runtime dependencies; `test` adds the `test` extra (JAX, mkdocs, Dask,
# Jupyter). A stamp in the venv remembers what was synced from which uv.lock, so later runs
# start at once. Environment:
#   PYTHON=/path/to/python3.12   the interpreter for the venv (default python3; 3.11+)
#   SPHEREBOT_VENV=DIR           the venv (default .venv; test --latest uses DIR-latest)
#   SPHEREBOT_EXTRAS="dev mjx"   more extras of pyproject.toml to install (kept from then on)
#   UV=/path/to/uv               the uv to use (default: uv on PATH if 0.8+, else one that
#                                dev.sh installs into .venv-uv/)
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
VENV=${SPHEREBOT_VENV:-.venv}
UV_PIN=0.13.15  # the uv that dev.sh installs when it finds none; any uv >= 0.8 reads uv.lock
# uv is to use the interpreter it is given, never to download one of its own (unless asked).
export UV_PYTHON_DOWNLOADS=${UV_PYTHON_DOWNLOADS:-never}

if [ ! -f uv.lock ]; then
  echo "error: uv.lock is missing; restore it (git checkout uv.lock) or run 'uv lock'" >&2
  exit 2
fi
# One interpreter start: is it new enough (mujoco>=4.0 needs 3.11), where does it really live
# (pyenv shims, aliases), and a key for the set-up: uv.lock, pyproject.toml and the interpreter.
py_info=$("$PY" - uv.lock pyproject.toml 2>/dev/null <<'EOF'
import sys
if sys.version_info < (3, 11):
    sys.exit(3)
import hashlib
h = hashlib.sha256(sys.executable.encode())
for name in sys.argv[1:]:
    with open(name, "rb") as f:
        h.update(f.read())
print(sys.executable)
print(h.hexdigest())
EOF
) || { echo "error: $PY is not Python >= 3.11; set PYTHON=/path/to/python3.11" >&2; exit 2; }
{ read -r PY_EXE; read -r KEY; } <<<"$py_info"

cmd=${1:-}
latest=""
if [ "$cmd" = test ] && [ "${2:-}" = --latest ]; then latest=1; fi

# uv on PATH (or $UV) when it is recent enough, else a pinned one in a small venv of its own:
# `pip install --user` is refused by "externally managed" system Pythons (PEP 668), a venv is not.
uv_ok() {  # uv_ok EXE: is EXE a uv >= 0.8?
  local v major minor
  v=$("$1" --version 2>/dev/null) || return 1
  v=${v#uv }; v=${v%% *}
  IFS=. read -r major minor _ <<<"$v"
  [[ "$major" =~ ^[0-9]+$ && "$minor" =~ ^[0-9]+$ ]] || return 1
  [ "$major" -gt 0 ] || [ "$minor" -ge 8 ]
}
find_uv() {
  if [ -n "${UV:-}" ]; then
    uv_ok "$UV" || { echo "error: UV=$UV is not uv 0.8 or newer" >&2; exit 2; }
    return
  fi
  if command -v uv >/dev/null 2>&1 && uv_ok uv; then UV=uv; return; fi
  UV=.venv-uv/bin/uv
  if [ "$("$UV" --version 2>/dev/null | cut -d' ' -f2)" != "$UV_PIN" ]; then
    echo "installing uv $UV_PIN into .venv-uv/ (once) ..." >&2
    if ! { "$PY" -m venv .venv-uv && .venv-uv/bin/python -m pip install -qq \
             --disable-pip-version-check "uv==$UV_PIN"; } >&2; then
      echo "error: could not install uv with $PY -m venv and pip (on Debian/Ubuntu: apt install" \
           "python3-venv; PyPI must be reachable); or install uv and put it on PATH" >&2
      exit 2
    fi
  fi
}

if [ -n "$latest" ]; then
  # The newest versions pyproject.toml allows, resolved now into a venv made afresh each time
  # (nothing kept from the last run): finds a breaking upstream release on purpose, without
  # touching uv.lock or .venv.
  shift 2
  LATEST="$VENV-latest"
  find_uv
  echo "installing the newest allowed versions into $LATEST ..." >&2
  "$UV" venv --quiet --clear --python "$PY_EXE" "$LATEST"
  "$UV" pip install --quiet --compile-bytecode --python "$LATEST/bin/python" -e ".[test]"
  # What this run is made of (compare with uv.lock), so that a failure can be pinned on a release.
  "$UV" pip list --python "$LATEST/bin/python" 2>/dev/null \
    | awk 'BEGIN {printf "newest allowed:"} $1 ~ /^(mujoco|mujoco-mjx|numpy|scipy|numba|jax|matplotlib)$/ {
             printf " %s %s", $1, $2} END {print ""}' >&2
  exec "$LATEST/bin/python" -m pytest -n auto "$@"
fi

# Which extras this command needs. The venv only ever gains extras (the union of all asked
# for, recorded in the stamp), so `validate` after `test` keeps the test stack, and every sync
# is exact for that union: nothing is left over from an older uv.lock.
want=${SPHEREBOT_EXTRAS:-}
want=${want//,/ }
if [ "$cmd" = test ]; then want="test $want"; fi
stamp="$VENV/.spherebot-sync"
have_key=""; have=""
if [ -f "$stamp" ]; then
  { read -r have_key; read -r have; } <"$stamp" || true
elif [ -f "$VENV/.spherebot-installed" ]; then
  have="test"  # made by the pip-based dev.sh, which always installed the test extras
fi
need=$(printf '%s\n' $have $want | LC_ALL=C sort -u | tr '\n' ' ')
need=${need% }
if [ "$have_key" != "$KEY" ] || [ "$need" != "$have" ]; then
  find_uv
  if [ -z "$have_key" ]; then what="setting up"; else what="updating"; fi
  echo "$what $VENV from uv.lock (extras: ${need:-none}) ..." >&2
  extra_args=()
  for e in $need; do extra_args+=(--extra "$e"); done
  # --compile-bytecode: every package's .pyc written once here, so no process compiles numba's,
  # SciPy's or MuJoCo's sources again on import (where PYTHONDONTWRITEBYTECODE is set, as on some
  # CI machines, every process did: 2-3 s each; docs/performance.md)
  UV_PROJECT_ENVIRONMENT="$VENV" "$UV" sync --quiet --frozen --compile-bytecode --python "$PY_EXE" \
    ${extra_args[@]+"${extra_args[@]}"}
  printf '%s\n%s\n' "$KEY" "$need" >"$stamp"
fi

case "$cmd" in
  test) shift; exec "$VENV/bin/python" -m pytest -n auto "$@" ;;
  "")
    echo "bash dev.sh test [--latest] [pytest args] | bash dev.sh COMMAND [args]; COMMAND is one of:" >&2
    exec "$VENV/bin/spherebot-mj" --help ;;
  *) exec "$VENV/bin/spherebot-mj" "$@" ;;
esac

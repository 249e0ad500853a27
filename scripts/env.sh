# Sourced by scripts/demo and scripts/test: a virtualenv in .venv with the
# ddmr wheel built by maturin and installed into it, as a user would have.
# Set DDMR_VENV to use another folder.
#
# scripts/test installs every Python test and build dependency at the exact
# versions of requirements/test.lock (refresh it with scripts/lock), so that
# a run next month installs what today's run installed. DDMR_UNLOCKED=1
# installs instead the newest versions the wheel's own ranges allow.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${DDMR_VENV:-$ROOT/.venv}"
PY="${PYTHON:-python3}"
LOCK="$ROOT/requirements/test.lock"

if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
# shellcheck disable=SC1091
source "$VENV/bin/activate"

unlocked() { [ "${DDMR_UNLOCKED:-0}" = 1 ]; }

# The build tool before the build. For tests, every locked test dependency
# too: the locked maturin first, then the rest in the background while the
# wheel compiles (pip's install is mostly one core's work, and the build has
# long stretches on one core); wait_deps waits for it.
deps_pid=""
install_tools() {
  local mode="${1:-}"
  if [ "$mode" = test ] && ! unlocked; then
    python -m pip install -q --disable-pip-version-check "$(grep -i '^maturin==' "$LOCK")"
    deps_out="$(mktemp)"
    python -m pip install -q --disable-pip-version-check -r "$LOCK" >"$deps_out" 2>&1 &
    deps_pid=$!
  else
    python -m pip install -q --disable-pip-version-check --upgrade "maturin>=1.7,<2"
  fi
}
wait_deps() {
  [ -n "$deps_pid" ] || return 0
  local rc=0
  wait "$deps_pid" || rc=$?
  deps_pid=""
  cat "$deps_out" >&2
  rm -f "$deps_out"
  if [ "$rc" != 0 ]; then
    echo "ddmr: installing requirements/test.lock failed (pip's output above)" >&2
    return "$rc"
  fi
}

# Build the wheel (release, abi3) and install it. `build_and_install test`
# installs it over the locked test dependencies (or, with DDMR_UNLOCKED=1,
# with its `dev` extra at the newest versions); `build_and_install EXTRA`
# installs it with that extra, and plain `build_and_install` with its base
# dependencies, as `pip install` of the wheel would.
build_and_install() {
  local mode="${1:-}"
  # A first build compiles the Rust core in release (a minute or more on two
  # cores): outside the test command cargo's own progress shows that it is
  # building and how far it has got.
  local quiet=()
  if [ "$mode" = test ]; then
    quiet=(--quiet)
  else
    echo "ddmr: installing the build tool (maturin) into $VENV" >&2
  fi
  install_tools "$mode"
  rm -rf "$ROOT/dist"
  [ "$mode" = test ] || echo "ddmr: building the ddmr wheel (Rust, release); cargo's progress follows" >&2
  if ! (cd "$ROOT" && maturin build --release ${quiet[@]+"${quiet[@]}"} --out dist); then
    wait_deps || true
    return 1
  fi
  wait_deps
  [ "$mode" = test ] || echo "ddmr: installing the wheel and its dependencies" >&2
  local wheel
  wheel="$(ls "$ROOT"/dist/ddmr-*.whl)"
  python -m pip install -q --disable-pip-version-check --force-reinstall --no-deps "$wheel"
  if [ "$mode" != test ]; then
    python -m pip install -q --disable-pip-version-check "${wheel}${mode:+[$mode]}"
  elif unlocked; then
    python -m pip install -q --disable-pip-version-check --upgrade --upgrade-strategy eager "${wheel}[dev]"
  fi
  # The lock and the wheel's own ranges must agree: pip check says where not.
  python -m pip check --disable-pip-version-check >/dev/null
}

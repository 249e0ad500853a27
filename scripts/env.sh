# Sourced by scripts/demo and scripts/test: a virtualenv in .venv with the
# ddmr wheel built by maturin and installed into it, as a user would have.
# Set DDMR_VENV to use another folder.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${DDMR_VENV:-$ROOT/.venv}"
PY="${PYTHON:-python3}"

if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
# shellcheck disable=SC1091
source "$VENV/bin/activate"
python -m pip install -q --upgrade pip >/dev/null
python -m pip install -q "maturin>=1.7,<2"

# Build the wheel (release, abi3) and install it with the extras asked for.
build_and_install() {
  local extras="${1:-}"
  rm -rf "$ROOT/dist"
  (cd "$ROOT" && maturin build --release --quiet --out dist)
  local wheel
  wheel="$(ls "$ROOT"/dist/ddmr-*.whl)"
  python -m pip install -q --force-reinstall --no-deps "$wheel"
  python -m pip install -q "${wheel}${extras:+[$extras]}"
}

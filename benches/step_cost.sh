#!/usr/bin/env bash
# Instructions per step, counted by callgrind (repeatable, unlike time).
#   step_cost:  one control step + RK4 plant step of the core (ddmr.simulate's
#               loop): the difference between 2000 and 1000 steps, over 1000
#   batch_cost: one run-step of a batch group (run_batch's loop, scored),
#               over the group's 16 runs too
#   --python [ddmr numba jax]: also the whole ddmr.simulate call from Python,
#               and the Numba and JAX loops of benches/peers.py (needs the
#               bench extra), or only those named: 20 calls of peers.py's
#               6 000-step loop less 10 calls, over 60 010 steps, so that
#               start-up, imports and JIT compilation cancel (each call's
#               fixed cost stays in, a 6000th of it a step)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p ddmr-core --example step_cost --example batch_cost
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 \
    | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
for t in f64 f32; do
  a=$(count target/release/examples/step_cost "$t" 1000)
  b=$(count target/release/examples/step_cost "$t" 2000)
  echo "$t: $(( (b - a) / 1000 )) instructions per step"
done
for t in f64 f32; do
  a=$(count target/release/examples/batch_cost "$t" 1000)
  b=$(count target/release/examples/batch_cost "$t" 2000)
  echo "$t: $(( (b - a) / 16000 )) instructions per batch run-step"
done
if [ "${1:-}" = --python ]; then
  shift
  py="${PYTHON:-.venv/bin/python}"
  whos=("$@")
  [ ${#whos[@]} -gt 0 ] || whos=(ddmr numba jax)
  for who in "${whos[@]}"; do
    a=$(count "$py" benches/peers.py --once "$who" --steps 6000 --calls 10)
    b=$(count "$py" benches/peers.py --once "$who" --steps 6000 --calls 20)
    echo "$who (Python call): $(( (b - a) / 60010 )) instructions per step"
  done
fi

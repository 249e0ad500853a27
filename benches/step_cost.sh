#!/usr/bin/env bash
# Instructions per step of ddmr-core on this CPU, counted by callgrind
# (repeatable, unlike time): the difference between 2000 and 1000 steps,
# over 1000 (and over the group's 16 runs for a batch run-step).
#   step_cost:  one control step + RK4 plant step (ddmr.simulate's loop)
#   batch_cost: one run-step of a batch group (run_batch's loop, scored)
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

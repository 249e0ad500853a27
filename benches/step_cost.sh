#!/usr/bin/env bash
# Instructions per control step + RK4 plant step of ddmr-core on this CPU,
# counted by callgrind (repeatable, unlike time): the difference between
# 2000 and 1000 steps, over 1000.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p ddmr-core --example step_cost
bin=target/release/examples/step_cost
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 \
    | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
for t in f64 f32; do
  a=$(count "$t" 1000)
  b=$(count "$t" 2000)
  echo "$t: $(( (b - a) / 1000 )) instructions per step"
done

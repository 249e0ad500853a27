#!/usr/bin/env bash
# Instructions per step, counted by callgrind (repeatable, unlike time).
#   step_cost:  one control step + RK4 plant step of the core (ddmr.simulate's
#               loop): the difference between 2000 and 1000 steps, over 1000;
#               plain, and with the reference sampled 8 steps ahead in lanes
#               (ddmr_core::lookahead, the lookahead_cost example), baseline
#               x86-64 (SSE2) and compiled for AVX2 (what ddmr.simulate runs
#               on a CPU with AVX2)
#   batch_cost: one run-step of a batch group (run_batch's loop, scored),
#               over the group's 16 runs too; plain, and stepped with the
#               runs' sines and cosines 8 at a time (ddmr_core::sim::
#               step_lanes, the batch_lanes_cost example), baseline
#               x86-64 and compiled for AVX2 (what ddmr.simulate_batch runs
#               on a CPU with AVX2)
#   --python [ddmr numba jax step fixed]: also, from Python, the whole
#               ddmr.simulate call and the Numba and JAX loops of
#               benches/peers.py (needs the bench extra), per step of its
#               6 000-step call: 50 calls less 10, over 40·6001 steps, so
#               that start-up, imports and JIT compilation cancel (each
#               call's fixed cost stays in, a 6001st of it a step); and
#               `step`, one Controller.step call with a tuple pose (10 loops
#               of 10 000 calls less 10 of 1 000); and `fixed`, a one-step
#               ddmr.simulate call (5 000 calls less 1 000), its fixed
#               cost; and `batch` and `prange`, a run-step of
#               ddmr.simulate_batch and of Numba's prange over runs, from
#               Python (200 runs × 500 steps a call, 10 calls less 2, over
#               8·200·500 run-steps; every thread's instructions counted,
#               callgrind running them one at a time). PYTHONHASHSEED=0 keeps
#               start-up alike between two runs (to a few million
#               instructions: ±20 a step here).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p ddmr-core --example step_cost --example lookahead_cost --example batch_cost --example batch_lanes_cost
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 \
    | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
for t in f64 f32; do
  a=$(count target/release/examples/step_cost "$t" 1000)
  b=$(count target/release/examples/step_cost "$t" 2000)
  echo "$t: $(( (b - a) / 1000 )) instructions per step"
  for how in baseline avx2; do
    if [ "$how" = avx2 ] && ! grep -qw avx2 /proc/cpuinfo; then continue; fi
    a=$(count target/release/examples/lookahead_cost "$t" 1000 "$how")
    b=$(count target/release/examples/lookahead_cost "$t" 2000 "$how")
    echo "$t: $(( (b - a) / 1000 )) instructions per step, reference sampled 8 ahead ($how)"
  done
done
for t in f64 f32; do
  a=$(count target/release/examples/batch_cost "$t" 1000)
  b=$(count target/release/examples/batch_cost "$t" 2000)
  echo "$t: $(( (b - a) / 16000 )) instructions per batch run-step"
  for how in lanes avx2; do
    if [ "$how" = avx2 ] && ! grep -qw avx2 /proc/cpuinfo; then continue; fi
    a=$(count target/release/examples/batch_lanes_cost "$t" 1000 "$how")
    b=$(count target/release/examples/batch_lanes_cost "$t" 2000 "$how")
    echo "$t: $(( (b - a) / 16000 )) instructions per batch run-step, the runs' sines and cosines 8 at a time ($how)"
  done
done
if [ "${1:-}" = --python ]; then
  shift
  py="${PYTHON:-.venv/bin/python}"
  export PYTHONHASHSEED=0
  whos=("$@")
  [ ${#whos[@]} -gt 0 ] || whos=(ddmr numba jax step fixed)
  for who in "${whos[@]}"; do
    if [ "$who" = step ]; then
      a=$(count "$py" benches/peers.py --once step --steps 1000 --calls 10)
      b=$(count "$py" benches/peers.py --once step --steps 10000 --calls 10)
      echo "Controller.step (Python call): $(( (b - a) / 90000 )) instructions per call"
      continue
    fi
    if [ "$who" = fixed ]; then
      a=$(count "$py" benches/peers.py --once ddmr --steps 1 --calls 1000)
      b=$(count "$py" benches/peers.py --once ddmr --steps 1 --calls 5000)
      echo "ddmr.simulate, one step (Python call): $(( (b - a) / 4000 )) instructions per call"
      continue
    fi
    if [ "$who" = batch ] || [ "$who" = prange ]; then
      a=$(count "$py" benches/peers.py --once "$who" --steps 500 --runs 200 --calls 2)
      b=$(count "$py" benches/peers.py --once "$who" --steps 500 --runs 200 --calls 10)
      echo "$who (Python call): $(( (b - a) / 800000 )) instructions per run-step"
      continue
    fi
    a=$(count "$py" benches/peers.py --once "$who" --steps 6000 --calls 10)
    b=$(count "$py" benches/peers.py --once "$who" --steps 6000 --calls 50)
    echo "$who (Python call): $(( (b - a) / 240040 )) instructions per step"
  done
fi

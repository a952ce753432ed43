#!/usr/bin/env bash
# The late states of `lbdem bench channel --state` (issue 16), made once, reproducibly, at the
# paper's stiffness (E* = 6.5 MPa, φ = 15 000: the paper decks as they are):
#   aggregated.h5  inputs/paper/2d_A4.toml at t = 2.0 s (≈ 700 particles, most of them in
#                  aggregates carried by the flow or held by the deposits)
#   clogged.h5     inputs/paper/2d_C4.toml at t = 1.0 s (the inlet's cross-section sealed since
#                  t ≈ 0.85 s: ≈ 200 particles at rest in the clog, 17 frozen)
# Each run writes its checkpoint at its end (output.checkpoint_at_end); the same binary, deck and
# seed give the same bits on any thread count. Then:
#   lbdem bench channel --state DIR/aggregated.h5 --state DIR/clogged.h5 --threads 1 2
# Usage: tools/bench_states.sh [DIR (default out/bench_states)] [THREADS (default 2)]
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-out/bench_states}
threads=${2:-2}
lbdem=${LBDEM:-build/release/lbdem}
[ -x "$lbdem" ] || tools/build.sh release lbdem >/dev/null
mkdir -p "$dir"
make_state() {  # name deck end_time
  local name=$1 deck=$2 end=$3
  local run="$dir/run_$name"
  "$lbdem" run "$deck" --threads "$threads" --out "$run" --quiet \
    --set simulation.end_time="$end" --set output.checkpoint_at_end=true \
    --set output.vtk=false
  cp "$run/checkpoint.h5" "$dir/$name.h5"
  echo "$dir/$name.h5: $deck at t = $end s"
}
make_state aggregated inputs/paper/2d_A4.toml 2.0
make_state clogged inputs/paper/2d_C4.toml 1.0

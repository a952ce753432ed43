#!/usr/bin/env bash
# Throughput of lbdem's DEM against LAMMPS on the same system (../shared/bench/lammps/in.bench_jkr:
# periodic box, simple-cubic start, 0.2 m/s rms velocities, JKR + Mindlin + Tsuji, d = 10 µm,
# dt = 4e-8 s, skin 0.1 d). LAMMPS runs with `mpirun -np 2 lmp` (its best 2-core figure: the
# Debian build has no OPENMP package), lbdem with 2 OpenMP threads, one after the other in this
# same command, each REPEATS times; medians are compared.
#
# Usage: tools/bench_vs_lammps.sh [REPEATS] [SYSTEMS]
#   REPEATS  repeats per code and system (default 3)
#   SYSTEMS  space-separated n:phi:steps triples (default "22:0.05:2000 22:0.3:2000 46:0.05:300
#            46:0.3:300 9:0.05:20000 21:0.05:2000": the last two are the paper's particle counts,
#            729 ≈ the 2D channel's 640 and 9261 ≈ the 3D pipe's 9400, at its 3D volume fraction)
# Env: LBDEM (path of the lbdem binary; default: build/release/lbdem), LAMMPS_INPUT, SEED,
#   LBDEM_PROC_BIND (OMP_PROC_BIND for lbdem, default true: mpirun binds LAMMPS' two ranks to
#   one core each, `mpirun --report-bindings`, so lbdem's two threads are pinned the same way).
# Output: one line per run, then per system:
#   ratio N=<n³> fraction=<phi> lbdem/lammps=<ratio>  (lbdem=<rate> lammps=<rate> particle-steps/s)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
repeats="${1:-3}"
systems="${2:-22:0.05:2000 22:0.3:2000 46:0.05:300 46:0.3:300 9:0.05:20000 21:0.05:2000}"
input="${LAMMPS_INPUT:-$here/../shared/bench/lammps/in.bench_jkr}"
[[ -f "$input" ]] || input=/work/shared/bench/lammps/in.bench_jkr
lbdem="${LBDEM:-$here/build/release/lbdem}"
seed="${SEED:-12345}"
command -v lmp >/dev/null || { echo "lmp not found (Debian package lammps)"; exit 1; }
[[ -x "$lbdem" ]] || { echo "lbdem binary not found; set LBDEM=path"; exit 1; }
mpiflags=()
[[ "$(id -u)" == 0 ]] && mpiflags+=(--allow-run-as-root)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

median() { sort -g | awk '{a[NR]=$1} END {if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }

echo "# lbdem: $lbdem ($("$lbdem" --version 2>/dev/null || true)); LAMMPS: $(command -v lmp); $(nproc) cores; $(date -u +%FT%TZ)"
for sys in $systems; do
  IFS=: read -r n phi steps <<<"$sys"
  N=$((n * n * n))
  lrates=()
  brates=()
  for ((r = 0; r < repeats; ++r)); do
    # LAMMPS: "Loop time of T on 2 procs for S steps with N atoms".
    (cd "$work" && mpirun "${mpiflags[@]}" -np 2 lmp -in "$input" -var n "$n" -var phi "$phi" \
      -var nsteps "$steps" -var seed "$seed" -log none -screen lammps.out >/dev/null 2>&1) || true
    t=$(awk '/^Loop time of/ {print $4}' "$work/lammps.out" | tail -1)
    rate=$(awk -v t="$t" -v n="$N" -v s="$steps" 'BEGIN {printf "%.6g", n * s / t}')
    echo "lammps N=$N fraction=$phi steps=$steps loop_s=$t particle_steps_per_s=$rate"
    lrates+=("$rate")
    # lbdem: the same system through `lbdem bench dem` (2 OpenMP threads).
    line=$(LBDEM_BENCH_DEM_SIZES="$n" LBDEM_BENCH_DEM_FRACTIONS="$phi" LBDEM_BENCH_DEM_STEPS="$steps" \
      OMP_NUM_THREADS=2 OMP_PROC_BIND="${LBDEM_PROC_BIND:-true}" "$lbdem" bench dem --json --threads 2 | grep '"bench": "dem"' | tail -1)
    rate=$(sed -E 's/.*"particle_steps_per_s": ([0-9.eE+-]+).*/\1/' <<<"$line")
    echo "lbdem  N=$N fraction=$phi steps=$steps $line"
    brates+=("$rate")
  done
  lm=$(printf '%s\n' "${lrates[@]}" | median)
  bm=$(printf '%s\n' "${brates[@]}" | median)
  lb=$(printf '%s\n' "${lrates[@]}" | sort -g | tail -1)
  bb=$(printf '%s\n' "${brates[@]}" | sort -g | tail -1)
  ratio=$(awk -v a="$bm" -v b="$lm" 'BEGIN {printf "%.3f", a / b}')
  best=$(awk -v a="$bb" -v b="$lb" 'BEGIN {printf "%.3f", a / b}')
  # On a shared machine the best repeat is the better estimate of the uncontended speed.
  echo "ratio N=$N fraction=$phi lbdem/lammps=$ratio best_of_$repeats=$best (medians lbdem=$bm lammps=$lm; best lbdem=$bb lammps=$lb particle-steps/s)"
done

#!/usr/bin/env bash
# ASan + UBSan: build the asan preset (-O1 -g1, -fno-sanitize-recover=all) for the unit suite and
# a selection of the restart, coupling and DEM validation tests, and run them; any sanitizer
# report fails (halt_on_error, a non-zero exit). Leaks: LeakSanitizer is on, with no suppression
# file: libgomp, HDF5 and VTK report nothing here (measured: the unit suite and the restart tests
# run clean without one), so every leak reported is a finding. Should a third-party leak appear,
# suppress it by that library's frame only (leak:libhdf5...), never by an lbdem function.
#   tools/test_sanitizers.sh [--build-only] [extra ctest args]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_only=0
if [[ "${1:-}" == --build-only ]]; then build_only=1; shift; fi

export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=0:print_summary=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:report_error_type=1"

# The unit suite's executables (ctest -L unit) and lbdem (test_cli, test_paper_decks), plus the
# validation subset below. A unit test added later and not listed here shows up as "Not Run".
unit_targets=(lbdem make_sample_run
  test_deck test_bandwidth test_progress test_io test_checkpoint
  test_fluid_lattice test_fluid_kernels test_fluid_boundary
  test_dem_contact_kernels test_dem_neighbor_list test_dem_drag_integrator test_dem_injector
  test_coupling_interpolation test_coupling_drag test_coupling_stress
  test_analysis_kernels test_analysis_module)
# Validation under the sanitizers: the restart tests (checkpoint write/read, SIGTERM path), the
# coupling's conservation and one-way/two-way cases, the DEM's two-body and contact-event cases:
# about 3 min on 2 cores (README, "Fuzzing and sanitizers"), chosen to fit CI's budget.
# Plus the implicit aggregates' solver-level guards and their 1-vs-2-thread bits (issue 16).
validation_targets=(test_restart test_restart_signal test_coupling_conservation test_one_way
  test_two_way test_dem_two_body test_dem_contact_events test_dem_islands test_dem_multirate)
validation_regex='^(Restart|RestartSignal|CouplingConservation|CouplingOneWay|CouplingTwoWayEps|TwoWayValidation|DemValidation|ContactEvents|Islands)\.|^Multirate\.IslandsGive'

start=$(date +%s)
"$root/tools/build.sh" asan "${unit_targets[@]}" "${validation_targets[@]}"
echo "sanitizers: build $(( $(date +%s) - start )) s"
((build_only)) && exit 0
cd "$root/build/asan"
t=$(date +%s)
ctest --output-on-failure --timeout 1800 -L unit "$@"
echo "sanitizers: unit suite $(( $(date +%s) - t )) s"
t=$(date +%s)
ctest --output-on-failure --timeout 1800 -L validation -R "$validation_regex" "$@"
echo "sanitizers: validation subset $(( $(date +%s) - t )) s"
# A short fuzz pass with the sanitized binary: a mutated deck that reaches undefined behaviour
# or a bad access shows up as a sanitizer report (class crashed).
t=$(date +%s)
/usr/bin/python3 "$root/tools/fuzz_decks.py" --lbdem "$root/build/asan/lbdem" --seed 3 --count 60 \
  --jobs 2 --timeout 60 --work "$root/build/asan/fuzz" --fail-on crashed
echo "sanitizers: fuzz pass $(( $(date +%s) - t )) s; total $(( $(date +%s) - start )) s"

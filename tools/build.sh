#!/usr/bin/env bash
# Configure and build lbdem (release preset by default): tools/build.sh [preset] [targets...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
preset=${1:-release}
shift || true
cmake --preset "$preset" -S "$root" >/dev/null
jobs=$(nproc 2>/dev/null || echo 2)
if (($# > 0)); then
  cmake --build "$root/build/$preset" -j "$jobs" --target "$@"
else
  cmake --build "$root/build/$preset" -j "$jobs"
fi

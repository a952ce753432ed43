#!/usr/bin/env bash
# Set up, build, and run every test through CTest (unit + validation).
# tools/test.sh [ctest args...], e.g. tools/test.sh -L unit
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/tools/setup.sh"
"$root/tools/build.sh" release
jobs=$(nproc 2>/dev/null || echo 2)
cd "$root/build/release"
# Validation cases use both cores themselves (OpenMP), so run tests one at a time.
ctest --output-on-failure --timeout 900 "$@"

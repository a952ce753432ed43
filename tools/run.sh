#!/usr/bin/env bash
# Set up, build, and run a deck (default: inputs/poiseuille_2d.toml). Extra arguments go to
# `lbdem run`, e.g. tools/run.sh inputs/pipe_3d.toml --threads 2 --set fluid.tau=0.7
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/tools/setup.sh"
"$root/tools/build.sh" release lbdem
deck=${1:-$root/inputs/poiseuille_2d.toml}
shift || true
name=$(basename "$deck" .toml)
out="$root/out/$name"
"$root/build/release/lbdem" run "$deck" --out "$out" "$@"
echo "output: $out (open $out/run.pvd in ParaView)"

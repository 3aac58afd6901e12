#!/usr/bin/env bash
# Bake timing on a shared machine: runs the bake 3 times (no EXR copies)
# and prints the fastest total, single-scattering and multiple-scattering
# (voxel field) seconds. Extra arguments go to sky-bake, e.g.
#   bash scripts/bake-time.sh --max-altitude-m 15000 --min-sun-elevation-deg -6
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin sky-bake
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for _ in 1 2 3; do
  target/release/sky-bake --out "$out" --no-exr "$@" 2>&1 \
    | grep -E "wrote|single scattering|multiple scattering \(v" \
    | grep -oE "[0-9]+\.[0-9]+ s" | tr '\n' ' '
  echo
done | awk '{for(i=1;i<=NF;i+=2){v=$i; if(NR==1||v<m[i])m[i]=v}}
  END{printf "fastest of 3: total %s s, single scattering %s s, multiple scattering (voxels) %s s\n", m[1], m[3], m[5]}'

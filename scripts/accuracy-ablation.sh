#!/usr/bin/env bash
# Regenerates docs/data/accuracy-ablation.txt: the default bake and its
# variants (directions, orders, spectral sampling, the flight scene)
# against the stored Monte Carlo reference (about a minute).
#   bash scripts/accuracy-ablation.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin sky-bake
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
bake() {
  local name=$1
  shift
  target/release/sky-bake --quiet --no-exr --out "$out/$name" "$@"
}
bake def
bake m8 --directions 8 --lines-per-direction 8
bake m14 --directions 14
bake m64 --directions 64
bake o1 --max-order 1
bake o2 --max-order 2
bake w41 --spectral-bins 0
bake flight --max-altitude-m 15000 --min-sun-elevation-deg -6
{
  echo "# sky-bake accuracy --stride 2 --reference-csv docs/data/accuracy-probes-default.csv, $(date +%F) (scripts/accuracy-ablation.sh)"
  echo "# def: the default; m8: --directions 8 --lines-per-direction 8; m14: --directions 14; m64: --directions 64;"
  echo "# o1: --max-order 1; o2: --max-order 2; w41: --spectral-bins 0 (the atmosphere's 41 samples);"
  echo "# flight: --max-altitude-m 15000 --min-sun-elevation-deg -6 (its own scene's probes only)"
  args=()
  for n in def m8 m14 m64 o1 o2 w41 flight; do
    args+=(--tables "$out/$n/earth.skytab")
  done
  target/release/sky-bake accuracy --stride 2 \
    --reference-csv docs/data/accuracy-probes-default.csv "${args[@]}" | sed "s|$out/||"
} > docs/data/accuracy-ablation.txt
cat docs/data/accuracy-ablation.txt

#!/usr/bin/env bash
# Bakes the six aerosol loads of issue 19 (earth, earth-hazy, aerosol x 10,
# optical depths 0.5, 1, 2) with the default resolution and prints each
# one's day luminance median / p99, twilight median, bake time and worst
# day probe (signed table_Y/ref_Y - 1) against its stored reference.
# About 1.5 min on a quiet 2-core machine.
#
#   scripts/aerosol-loads.sh OUT [extra sky-bake flags]
#
# OUT gets one folder per load and the per-probe CSVs (accuracy --csv).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/aerosol-loads.sh OUT [flags]}; shift
cargo build --release --quiet --bin sky-bake
bin=target/release/sky-bake
data=docs/data
mkdir -p "$out"
run() { # name atmosphere reference stride
  local name=$1 atm=$2 ref=$3 stride=$4
  shift 4
  local t0 t1
  t0=$(date +%s.%N)
  "$bin" --out "$out/$name" --atmosphere "$atm" --no-exr "$@" > "$out/$name.bake.log" 2>&1 \
    || { echo "$name: bake failed"; tail -3 "$out/$name.bake.log"; return; }
  t1=$(date +%s.%N)
  "$bin" accuracy --atmosphere "$atm" --tables "$out/$name"/*.skytab --stride "$stride" \
    --reference-csv "$ref" --csv "$out/$name.csv" > /dev/null 2>&1
  python3 scripts/aerosol_stats.py "$name" "$out/$name.csv" "$(echo "$t1 - $t0" | bc)"
}
extra=("$@")
run earth earth $data/accuracy-probes-default.csv 2 ${extra[@]+"${extra[@]}"}
run earth-hazy earth-hazy $data/accuracy-probes-earth-hazy.csv 2 ${extra[@]+"${extra[@]}"}
run aerosol-x10 $data/stability-haze.toml $data/accuracy-probes-stability-haze.csv 4 ${extra[@]+"${extra[@]}"}
run od0.5 $data/aerosol-od0.5.toml $data/accuracy-probes-aerosol-od0.5.csv 8 ${extra[@]+"${extra[@]}"}
run od1 $data/aerosol-od1.toml $data/accuracy-probes-aerosol-od1.csv 8 ${extra[@]+"${extra[@]}"}
run od2 $data/aerosol-od2.toml $data/accuracy-probes-aerosol-od2.csv 8 ${extra[@]+"${extra[@]}"}

#!/usr/bin/env bash
# Regenerates every picture in docs/images/ from the tables (about a minute
# on 2 cores): bakes the default atmosphere (and a single-scattering-only
# bake for Fig. 4) if needed, then renders through the runtime crate.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin sky-bake
bin=target/release/sky-bake
out=docs/images
mkdir -p "$out" target/figures
[ -f tables/earth.skytab ] || "$bin" --out tables/ --quiet
[ -f target/figures/order1/earth.skytab ] || "$bin" --out target/figures/order1 --max-order 1 --no-exr --quiet
t=tables/earth.skytab

# Fig. 4 of the paper: single scattering only against all orders (the sky
# is bluer and brighter with multiple scattering), sun 30° up, same exposure.
for kind in order1 full; do
  tab=$t; [ $kind = order1 ] && tab=target/figures/order1/earth.skytab
  "$bin" render --tables "$tab" --view fisheye --sun-elevation-deg 30 --size 256x256 \
    --exposure 0.06 --out "$out/fig4-$kind.png"
done

# Fig. 5: terrain with fog, sun at 50° and 2°, from near the ground and from 4 000 m.
for alt in 50 4000; do
  for el in 50 2; do
    pitch=$([ $alt = 50 ] && echo 2 || echo -8)
    "$bin" render --tables $t --terrain --view camera --fov-deg 70 --yaw-deg 0 --pitch-deg $pitch \
      --altitude-m $alt --sun-elevation-deg $el --sun-azimuth-deg 35 --size 480x270 \
      --out "$out/fig5-${alt}m-sun$el.png"
  done
done

# A day: the sun from 10° below the horizon to the zenith (one exposure, so
# the night is dark; fisheyes, north up, sun toward the north).
for el in -10 -4 0 4 10 30 90; do
  "$bin" render --tables $t --view fisheye --sun-elevation-deg $el --size 160x160 \
    --exposure 0.05 --out "$out/day-sun$el.png"
done

# The same sky from 0, 10 and 100 km (panoramas, sun 20° up toward the north).
for alt in 0 10000 100000; do
  "$bin" render --tables $t --view panorama --altitude-m $alt --sun-elevation-deg 20 \
    --size 512x256 --out "$out/altitude-${alt}m.png"
done


# The same fisheye from the Monte Carlo reference and from the tables, and
# the tables' relative luminance error in false colour (blue −10 %, white 0,
# red +10 %; legend strip at the bottom). 40 × 40 pixels, 128 paths per
# wavelength per pixel (about a minute; the reference's own noise is a few
# per cent per pixel at this count).
"$bin" render --tables $t --view fisheye --sun-elevation-deg 30 --size 40x40 --exposure 0.06 \
  --out "$out/compare-tables.png" --reference-out "$out/compare-reference.png" \
  --error-out "$out/compare-error.png" --samples 128
ls -l "$out"

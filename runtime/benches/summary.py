#!/usr/bin/env python3
"""Medians per query from criterion's output of the `queries` bench, and the
ratios docs/performance.md reports. Run after
`cargo bench -p skytables-runtime --features std --bench queries` (and
`cargo bench -p skytables-bake --bench direct` for the direct/* rows):

    python3 runtime/benches/summary.py [target/criterion]
"""
import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
rows = {}
for est in sorted(root.glob("*/*/new/estimates.json")):
    bench = json.loads((est.parent / "benchmark.json").read_text())
    median_ns = json.loads(est.read_text())["median"]["point_estimate"]
    tp = bench.get("throughput") or {}
    n = tp.get("Elements", 1)
    rows[bench["full_id"]] = median_ns / n

def fmt(ns):
    if ns >= 1e6:
        return f"{ns / 1e6:.2f} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.2f} µs"
    return f"{ns:.1f} ns"

print("| bench | median per query |")
print("|---|---:|")
for k, v in rows.items():
    print(f"| `{k}` | {fmt(v)} |")

def ratio(a, b):
    if a in rows and b in rows:
        print(f"| `{a}` / `{b}` | {rows[a] / rows[b]:.2f}× |")

print()
print("| ratio | value |")
print("|---|---:|")
ratio("sky/hosek_wilkie_rgb_scanline", "sky/radiance_scanline")
ratio("sky/hosek_wilkie_rgb_scanline", "sky/radiance_batch_scanline")
ratio("direct/paper_single_through_shadow_table", "sky/radiance_scanline")
ratio("direct/reference_single_quadrature", "sky/radiance_scanline")
ratio("direct/reference_single_quadrature", "direct/paper_single_through_shadow_table")
ratio("sky/radiance_random", "sky/radiance_scanline")
ratio("sky/radiance_scanline", "sky/radiance_batch_scanline")
ratio("sky/hosek_wilkie_rgb_scanline", "sky/sky_view_scanline")
ratio("sky/radiance_scanline", "sky/sky_view_scanline")
ratio("sky/hosek_wilkie_rgb_scanline", "sky/sky_lut_scanline")
ratio("sky/sky_view_scanline", "sky/sky_lut_scanline")
ratio("fog/fog_scanline", "fog/fog_batch_scanline")
ratio("fog/fog_scanline", "fog/fog_view_scanline")
ratio("fog/fog_view_scanline", "sky/hosek_wilkie_rgb_scanline")
ratio("fog/fog_view_scanline", "fog/fog_lut_scanline")
ratio("fog/fog_lut_scanline", "sky/hosek_wilkie_rgb_scanline")

#!/usr/bin/env python3
"""Compares the tables' fog (`sky-bake query-fog --json --batch SET.csv`)
with a reference (`sky-bake probe-fog --json --batch SET.csv`, the Monte
Carlo or `--method single`) row by row: median, p90 and worst of
|tables / reference - 1| for the in-scatter's Y and Z and the
transmittance's Y, in groups by segment length and sun zenith. Rows whose
reference Y has a relative standard error above --max-se (default 5 %) or
whose reference in-scatter is below 1e-9 W m^-2 sr^-1 are left out and
counted.

    python3 scripts/fog_compare.py TABLES.jsonl REFERENCE.jsonl [--max-se 0.05]
"""
import json
import sys


def pick(values, q):
    values = sorted(values)
    if not values:
        return float("nan")
    return values[int(round(q * (len(values) - 1)))]


def load(path):
    return [json.loads(line) for line in open(path) if line.strip()]


def main():
    args = sys.argv[1:]
    max_se = 0.05
    if "--max-se" in args:
        i = args.index("--max-se")
        max_se = float(args[i + 1])
        del args[i : i + 2]
    tables, reference = load(args[0]), load(args[1])
    assert len(tables) == len(reference), "the two files have different row counts"
    groups = {
        "all": lambda g: True,
        "within 100 km": lambda g: g["distance_m"] <= 100_000,
        "beyond 100 km": lambda g: g["distance_m"] > 100_000,
        "sun 0-80 deg": lambda g: g["sun_zenith_deg"] <= 80,
        "sun 85-92 deg": lambda g: 85 <= g["sun_zenith_deg"] <= 92,
        "sun 94-96 deg": lambda g: g["sun_zenith_deg"] >= 94,
    }
    rows = []
    skipped = 0
    for t, r in zip(tables, reference):
        g = r["geometry"]
        y = r["xyz"][1]
        se = r.get("xyz_std_error", [0, 0, 0])[1]
        if y < 1e-9 or se > max_se * y:
            skipped += 1
            continue
        ey = t["xyz"][1] / y - 1
        ez = t["xyz"][2] / r["xyz"][2] - 1 if r["xyz"][2] > 0 else 0.0
        et = t["transmittance_xyz"][1] / r["transmittance_xyz"][1] - 1
        rows.append((g, ey, ez, et))
    print(f"{len(rows)} rows compared, {skipped} left out (reference dark or its standard error > {max_se:.0%})")
    print(f"{'group':15s} {'n':>4s}  {'Y median / p90 / worst':>26s}  {'Z median / p90':>16s}  {'T median / worst':>18s}")
    for name, keep in groups.items():
        sel = [x for x in rows if keep(x[0])]
        if not sel:
            continue
        ay = [abs(x[1]) * 100 for x in sel]
        az = [abs(x[2]) * 100 for x in sel]
        at = [abs(x[3]) * 100 for x in sel]
        worst = max(sel, key=lambda x: abs(x[1]))
        wg = worst[0]
        print(
            f"{name:15s} {len(sel):4d}  {pick(ay, .5):6.2f} / {pick(ay, .9):6.2f} / {worst[1] * 100:+7.1f} %"
            f"  {pick(az, .5):6.2f} / {pick(az, .9):6.2f}  {pick(at, .5):7.3f} / {max(at):6.3f}"
            f"   worst at cam {wg['camera_altitude_m']:.0f} m, {wg['distance_m'] / 1000:.0f} km, sun {wg['sun_zenith_deg']:.0f}, az {wg['azimuth_deg']:.0f}"
        )


if __name__ == "__main__":
    main()

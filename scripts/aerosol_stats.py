#!/usr/bin/env python3
"""One line per load from an `accuracy --csv` file: day luminance median and
p99 of |table_Y/ref_Y - 1| (the same order statistic as `sky-bake
accuracy`), the twilight median, the bake's seconds and the worst day probe
(altitude, sun zenith, view zenith, azimuth: signed error).

    python3 scripts/aerosol_stats.py NAME FILE.csv SECONDS
"""
import csv
import sys


def pick(values, q):
    values = sorted(values)
    if not values:
        return float("nan")
    return values[int(round(q * (len(values) - 1)))]


name, path, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
rows = list(csv.DictReader(open(path)))
err = lambda r: float(r["table_Y"]) / float(r["ref_Y"]) - 1
day = [r for r in rows if float(r["sun_zenith_deg"]) <= 90]
twilight = [r for r in rows if float(r["sun_zenith_deg"]) > 90]
d = [abs(err(r)) * 100 for r in day]
t = [abs(err(r)) * 100 for r in twilight]
w = max(day, key=lambda r: abs(err(r)))
print(
    f"{name:11s} day {pick(d, .5):5.2f} / p99 {pick(d, .99):5.2f} %  twilight {pick(t, .5):5.2f} %  "
    f"probes {len(day)}+{len(twilight)}  bake {seconds:5.1f} s  worst {w['altitude_m']},"
    f"{w['sun_zenith_deg']},{float(w['view_zenith_deg']):.1f},{float(w['azimuth_deg']):.1f} "
    f"{err(w) * 100:+.1f} %"
)

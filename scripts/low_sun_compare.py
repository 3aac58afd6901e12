#!/usr/bin/env python3
"""Luminance of baked tables against the low-sun reference (issue 16 item 3).

Usage: scripts/low_sun_compare.py REF.jsonl TABLES.jsonl [TABLES2.jsonl ...] [--rows]

REF.jsonl: `sky-bake probe --json --batch docs/data/low-sun-probes.csv` output
(docs/data/low-sun-reference.jsonl); TABLES.jsonl: `sky-bake query --json
--batch docs/data/low-sun-probes.csv --tables FILE` output. The set: viewers
at 0, 1, 10, 40 and 100 km; the sun 5, 2 and 0.5 deg above the horizon and 1
and 2 deg below; views along the horizontal, 1 deg below the geometric
horizon (on the ground; 3 deg above the horizontal from the ground) and 30
deg below the horizontal, toward, across and away from the sun. Prints the
median and largest relative luminance error per altitude and per sun, the
largest as |error| - 2 standard errors of the reference (what the tables
can be held to), and the whole set's; with --rows, every probe's signed
error.
"""
import sys

from twilight_compare import key, percentile, runs


def summary(label, errs):
    if not errs:
        return
    e = [a for a, _ in errs]
    net = [max(a - 2.0 * s, 0.0) for a, s in errs]
    print("  %-22s n=%3d median %5.2f %% p90 %5.2f %% worst %5.2f %% (worst beyond 2 se %5.2f %%)"
          % (label, len(e), percentile(e, 50), percentile(e, 90), max(e), max(net)))


def main():
    ref, rows, tables_files = runs(sys.argv)
    for path, tables in tables_files:
        print(path)
        everything, by_alt, by_sun = [], {}, {}
        for r in ref:
            y = r["luminance_cd_m2"]
            if y <= 0:
                continue
            t = tables[key(r)]["luminance_cd_m2"]
            err = 100.0 * (t / y - 1.0)
            se = 100.0 * r["luminance_std_error_cd_m2"] / y
            h, sun = key(r)[0], key(r)[1]
            item = (abs(err), se)
            everything.append(item)
            by_alt.setdefault(h, []).append(item)
            by_sun.setdefault(sun, []).append(item)
            if rows:
                print("  %6.0f m sun %5.1f view %8.4f az %5.1f: ref %.4e (se %.2f %%) tables %+.2f %%"
                      % (key(r) + (y, se, err)))
        for h in sorted(by_alt):
            summary("%.0f km" % (h / 1000.0), by_alt[h])
        for s in sorted(by_sun):
            summary("sun %+.1f deg" % (90.0 - s), by_sun[s])
        summary("all", everything)


if __name__ == "__main__":
    main()

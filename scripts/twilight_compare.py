#!/usr/bin/env python3
"""Luminance of baked tables against the twilight reference, by the sun's depression.

Usage: scripts/twilight_compare.py REF.jsonl TABLES.jsonl [TABLES2.jsonl ...] [--rows]

REF.jsonl: `sky-bake probe --json --batch docs/data/twilight-probes.csv` output
(docs/data/twilight-reference.jsonl); TABLES.jsonl: `sky-bake query --json
--batch docs/data/twilight-probes.csv --tables FILE` output. Prints, per band
of the sun's depression (0-6, 6-12, 12-18 deg), the median, p90 and largest
relative error of the luminance; with --rows, every probe's error.
"""
import json
import sys


def key(d):
    g = d["geometry"]
    return (g["altitude_m"], g["sun_zenith_deg"], g["view_zenith_deg"], g["azimuth_deg"])


def percentile(v, p):
    v = sorted(v)
    k = (len(v) - 1) * p / 100.0
    i = int(k)
    j = min(i + 1, len(v) - 1)
    return v[i] + (v[j] - v[i]) * (k - i)


def runs(argv):
    """The reference rows, whether --rows was given, and each tables file's
    rows by geometry: (path, {key: row})."""
    args = [a for a in argv[1:] if not a.startswith("--")]
    ref = [json.loads(line) for line in open(args[0])]
    tables = [(p, {key(d): d for d in map(json.loads, open(p))}) for p in args[1:]]
    return ref, "--rows" in argv, tables


def main():
    ref, rows, runs_ = runs(sys.argv)
    for path, tables in runs_:
        print(path)
        for lo, hi in [(0, 6), (6, 12), (12, 18)]:
            errors = []
            for r in ref:
                depression = r["geometry"]["sun_zenith_deg"] - 90.0
                y = r["luminance_cd_m2"]
                if not (lo <= depression < hi or (hi == 18 and depression == 18)) or y <= 0:
                    continue
                t = tables[key(r)]["luminance_cd_m2"]
                errors.append(abs(t / y - 1.0) * 100.0)
                if rows:
                    se = 100.0 * r["luminance_std_error_cd_m2"] / y
                    print("  %6.0f m sun %5.1f view %5.1f az %5.1f: ref %.3e (se %.1f %%) tables %+.1f %%"
                          % (key(r) + (y, se, 100.0 * (t / y - 1.0))))
            if errors:
                print("  sun %2d-%2d deg below: n=%d median %.1f %% p90 %.1f %% worst %.1f %%"
                      % (lo, hi, len(errors), percentile(errors, 50), percentile(errors, 90), max(errors)))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The tables' error by scattering order against a reference's per-order tallies.

Usage: scripts/twilight_orders.py REF.jsonl ONE.jsonl TWO.jsonl ALL.jsonl [--fog]

REF.jsonl: `sky-bake probe --json --batch SET.csv` output (or `probe-fog`
with --fog), whose `orders` hold the Monte Carlo's radiance per order ("1",
"2", then the rest) per wavelength. ONE, TWO, ALL: `sky-bake query --json
--batch SET.csv` (or `query-fog`) of bakes made with `--max-order 1`,
`--max-order 2` and no limit. The reference's orders are folded to Y with
the weights of a least-squares fit of its Y on its radiances over all rows
(exact: the fold is linear). Prints per row the reference's shares of order
1, 2 and >= 3 and the tables' error in each (order 2 = TWO - ONE, >= 3 = ALL
- TWO), then the medians.
"""
import json
import sys

import numpy as np


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    fog = "--fog" in sys.argv
    if len(args) != 4:
        sys.exit(__doc__)
    ref = [json.loads(line) for line in open(args[0]) if line.strip()]
    spectrum = "inscatter" if fog else "radiance"
    y_of = (lambda d: d["xyz"][1]) if fog else (lambda d: d["luminance_cd_m2"])
    a = np.array([r[spectrum] for r in ref])
    y = np.array([y_of(r) for r in ref])
    w, *_ = np.linalg.lstsq(a, y, rcond=None)
    fit = np.max(np.abs(a @ w - y) / np.maximum(np.abs(y), 1e-300))
    print("fold fit: largest relative residual %.1e" % fit)
    tables = [[y_of(json.loads(line)) for line in open(p) if line.strip()] for p in args[1:]]
    errors = [[], [], [], []]

    def pc(t, r):
        return "%+7.1f" % (100.0 * (t / r - 1.0)) if r > 0 else "      ."

    for i, r in enumerate(ref):
        total = y[i]
        if not total > 0:
            continue
        p1 = float(np.dot(w, r["orders"]["1"]))
        p2 = float(np.dot(w, r["orders"]["2"]))
        p3 = total - p1 - p2
        t1, t2, t3 = tables[0][i], tables[1][i] - tables[0][i], tables[2][i] - tables[1][i]
        g = r["geometry"]
        print("%s | shares %3.0f %3.0f %3.0f %% | order 1 %s  2 %s  >=3 %s  all %s"
              % (" ".join("%s=%g" % (k, v) for k, v in sorted(g.items())),
                 100 * p1 / total, 100 * p2 / total, 100 * p3 / total,
                 pc(t1, p1) if p1 > 0.03 * total else "      .", pc(t2, p2), pc(t3, p3),
                 pc(tables[2][i], total)))
        for k, (t, p) in enumerate([(t1, p1), (t2, p2), (t3, p3), (tables[2][i], total)]):
            if p > 0.03 * total:
                errors[k].append(t / p - 1.0)
    names = ["order 1", "order 2", "orders >= 3", "all"]
    print("medians (rows where the order carries > 3 %): " + ", ".join(
        "%s %+.1f %%" % (n, 100 * float(np.median(e))) for n, e in zip(names, errors) if e))


if __name__ == "__main__":
    main()

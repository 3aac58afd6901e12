#!/usr/bin/env python3
"""The tables' error by scattering order against a reference's per-order tallies.

Usage: scripts/twilight_orders.py REF.jsonl ONE.jsonl TWO.jsonl ALL.jsonl [--fog] [--fit MORE.jsonl ...]

REF.jsonl: `sky-bake probe --json --batch SET.csv` output (or `probe-fog`
with --fog), whose `orders` hold the Monte Carlo's radiance per order ("1",
"2", then the rest) per wavelength. ONE, TWO, ALL: `sky-bake query --json
--batch SET.csv` (or `query-fog`) of bakes made with `--max-order 1`,
`--max-order 2` and no limit. The reference's orders are folded to Y with
the weights of a least-squares fit of its Y on its radiances over all rows
(exact: the fold is linear). The fit needs at least as many independent
rows as wavelengths (41 for the reference solver): with fewer it is
underdetermined, fits exactly with the wrong weights and splits the
orders wrongly (session 22: a 12-row set read order 1 as -8 to -14 % where
it was +0.3 %). So it refuses; `--fit MORE.jsonl` (repeatable) adds the
rows of other references on the same wavelengths to the fit only (for
example docs/data/low-sun-reference.jsonl). Prints per row the reference's shares of order
1, 2 and >= 3 and the tables' error in each (order 2 = TWO - ONE, >= 3 = ALL
- TWO), then the medians.
"""
import json
import sys

import numpy as np


def main():
    argv = sys.argv[1:]
    extra = [argv[i + 1] for i, a in enumerate(argv) if a == "--fit" and i + 1 < len(argv)]
    args = [a for i, a in enumerate(argv)
            if not a.startswith("--") and not (i > 0 and argv[i - 1] == "--fit")]
    fog = "--fog" in sys.argv
    if len(args) != 4:
        sys.exit(__doc__)
    ref = [json.loads(line) for line in open(args[0]) if line.strip()]
    spectrum = "inscatter" if fog else "radiance"
    y_of = (lambda d: d["xyz"][1]) if fog else (lambda d: d["luminance_cd_m2"])
    a = np.array([r[spectrum] for r in ref])
    y = np.array([y_of(r) for r in ref])
    fit_rows = [r for p in extra for r in (json.loads(line) for line in open(p) if line.strip())
                if r.get("wavelengths_nm") == ref[0].get("wavelengths_nm") and spectrum in r]
    a_fit = np.vstack([a] + [np.array([r[spectrum] for r in fit_rows])] if fit_rows else [a])
    y_fit = np.concatenate([y, np.array([y_of(r) for r in fit_rows])]) if fit_rows else y
    rank = np.linalg.matrix_rank(a_fit)
    if rank < a.shape[1]:
        sys.exit("the fold fit is underdetermined: %d independent rows for %d wavelengths; "
                 "add rows with --fit MORE.jsonl (a reference on the same wavelengths)"
                 % (rank, a.shape[1]))
    w, *_ = np.linalg.lstsq(a_fit, y_fit, rcond=None)
    fit = np.max(np.abs(a_fit @ w - y_fit) / np.maximum(np.abs(y_fit), 1e-300))
    print("fold fit: %d rows, largest relative residual %.1e" % (len(y_fit), fit))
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

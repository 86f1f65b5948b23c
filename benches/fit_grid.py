#!/usr/bin/env python3
"""Brute-force check of `adsm fit`: r on a log-spaced grid over the default bounds.

Solves every (k, c, alpha) of the grid cold with the `adsm` binary and prints the
best r against the reference, to compare with fit.json's r. Standard library only.

    python3 benches/fit_grid.py --speed 1.0 [--adsm target/release/adsm] [--n 6]
        [--fit-json fit-1.0/fit.json]

The grid: k at N log-spaced values in [1e3, 2e5]; c at 0 and N-1 log-spaced values in
[10, 1e5]; alpha at 0 and N-1 log-spaced values in [1e-6, 1e-2].
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile


def logspace(lo, hi, n):
    return [lo * (hi / lo) ** (i / (n - 1)) for i in range(n)]


def read_reference(path):
    pct, mean = [], []
    header = None
    for line in open(path):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if header is None:
            header = fields
            continue
        row = dict(zip(header, fields))
        pct.append(float(row["stance_pct"]))
        mean.append(float(row["mean_bw"]))
    return pct, mean


def resample(xs, ys, at):
    out = []
    for a in at:
        if a <= xs[0]:
            out.append(ys[0])
        elif a >= xs[-1]:
            out.append(ys[-1])
        else:
            j = next(i for i in range(1, len(xs)) if xs[i] >= a)
            t = (a - xs[j - 1]) / (xs[j] - xs[j - 1])
            out.append(ys[j - 1] + t * (ys[j] - ys[j - 1]))
    return out


def pearson(a, b):
    n = len(a)
    ma, mb = sum(a) / n, sum(b) / n
    sab = sum((x - ma) * (y - mb) for x, y in zip(a, b))
    saa = sum((x - ma) ** 2 for x in a)
    sbb = sum((y - mb) ** 2 for y in b)
    return sab / math.sqrt(saa * sbb)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, required=True)
    ap.add_argument("--adsm", default="target/release/adsm")
    ap.add_argument("--n", type=int, default=6, help="grid values per parameter")
    ap.add_argument("--fit-json", help="a fit.json whose r is compared")
    a = ap.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    ref_path = os.path.join(here, "..", "data", "wbds", f"vgrf_{a.speed}.csv")
    ref = resample(*read_reference(ref_path), list(range(101)))
    ks = logspace(1e3, 2e5, a.n)
    cs = [0.0] + logspace(10.0, 1e5, a.n - 1)
    alphas = [0.0] + logspace(1e-6, 1e-2, a.n - 1)
    best = (-2.0, None)
    solved = failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "s.json")
        for k in ks:
            for c in cs:
                for al in alphas:
                    p = subprocess.run(
                        [a.adsm, "solve", "--speed", str(a.speed), "--k", repr(k),
                         "--c", repr(c), "--alpha", repr(al), "--out", out],
                        capture_output=True, text=True)
                    if p.returncode != 0:
                        failed += 1
                        continue
                    solved += 1
                    s = json.load(open(out))
                    r = pearson(s["vgrf_101"], ref)
                    if r > best[0]:
                        best = (r, (k, c, al))
    r, (k, c, al) = best
    print(f"speed {a.speed}: grid {len(ks)}x{len(cs)}x{len(alphas)}, {solved} converged, "
          f"{failed} not; best r {r:.4f} at k {k:.4g}, c {c:.4g}, alpha {al:.4g}")
    if a.fit_json:
        fr = json.load(open(a.fit_json))["r"]
        verdict = "no grid point above the fit" if r <= fr else "A GRID POINT BEATS THE FIT"
        print(f"fit r {fr:.4f}: {verdict}")
        return 0 if r <= fr else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Brute-force check of `adsm fit`: r on a log-spaced grid over the default bounds.

Solves every (k, c, alpha) of the grid cold with the `adsm` binary and prints the
best r against the reference, to compare with fit.json's r. Standard library only.

    python3 benches/fit_grid.py --speed 1.0 [--adsm target/release/adsm] [--n 6]
        [--fit-json fit-1.0/fit.json] [--k LO:HI] [--c LO:HI] [--alpha LO:HI]
        [--starts S] [--top 5]

The grid (default bounds): k at N log-spaced values in [1e3, 2e5]; c at 0 and N-1
log-spaced values in [10, 1e5]; alpha at 0 and N-1 log-spaced values in [1e-6, 1e-2].
`--k/--c/--alpha LO:HI` refine: N log-spaced values in [LO, HI] (with 0 first where
LO is 0, then N-1 log-spaced values from the floor 10 resp. 1e-6); a single value
V holds the parameter at V. `--starts S` passes
`--starts S` to every `adsm solve` (the inner problem's multi-start). The exit status
is 1 where a grid point beats the fit's r.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time


def logspace(lo, hi, n):
    if n == 1:
        return [lo]
    return [lo * (hi / lo) ** (i / (n - 1)) for i in range(n)]


def axis(spec, floor, n):
    if ":" not in spec:
        return [float(spec)]
    lo, hi = (float(x) for x in spec.split(":"))
    if not (0 <= lo < hi):
        raise SystemExit(f"bad range {spec!r}: want 0 <= LO < HI")
    if lo == 0:
        return [0.0] + logspace(floor, hi, n - 1)
    return logspace(lo, hi, n)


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
    ap.add_argument("--k", default="1e3:2e5", help="k range LO:HI (N/m)")
    ap.add_argument("--c", default="0:1e5", help="c range LO:HI (N*s/m^2)")
    ap.add_argument("--alpha", default="0:1e-2", help="alpha range LO:HI")
    ap.add_argument("--starts", type=int, default=1, help="inner multi-start of each solve")
    ap.add_argument("--timeout", type=float, help="seconds per solve; a slower solve counts "
                    "as not converged (a converging solve takes 0.2-3 s)")
    ap.add_argument("--progress", action="store_true", help="every point on stderr")
    ap.add_argument("--top", type=int, default=5, help="best grid points printed")
    a = ap.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    ref_path = os.path.join(here, "..", "data", "wbds", f"vgrf_{a.speed}.csv")
    ref = resample(*read_reference(ref_path), list(range(101)))
    if a.n < 2:
        raise SystemExit("--n must be at least 2")
    ks = axis(a.k, 1.0, a.n)
    cs = axis(a.c, 10.0, a.n)
    alphas = axis(a.alpha, 1e-6, a.n)
    results = []
    t0 = time.time()
    solved = failed = timed_out = 0
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "s.json")
        for k in ks:
            for c in cs:
                for al in alphas:
                    try:
                        p = subprocess.run(
                            [a.adsm, "solve", "--speed", str(a.speed), "--k", repr(k),
                             "--c", repr(c), "--alpha", repr(al), "--starts", str(a.starts),
                             "--out", out],
                            capture_output=True, text=True, timeout=a.timeout)
                    except subprocess.TimeoutExpired:
                        timed_out += 1
                        failed += 1
                        continue
                    if p.returncode != 0:
                        failed += 1
                        continue
                    solved += 1
                    s = json.load(open(out))
                    results.append((pearson(s["vgrf_101"], ref), k, c, al))
                    if a.progress:
                        print(f"  r {results[-1][0]:.5f} at k {k:.4g}, c {c:.4g}, "
                              f"alpha {al:.4g}", file=sys.stderr, flush=True)
    results.sort(reverse=True)
    print(f"speed {a.speed}: grid {len(ks)}x{len(cs)}x{len(alphas)} (k {a.k}, c {a.c}, "
          f"alpha {a.alpha}, starts {a.starts}), {solved} converged, {failed} not "
          f"({timed_out} over --timeout), "
          f"{time.time() - t0:.0f} s")
    if not results:
        print("no grid point converged")
        return 1
    for r, k, c, al in results[: a.top]:
        print(f"  r {r:.5f} at k {k:.4g}, c {c:.4g}, alpha {al:.4g}")
    r = results[0][0]
    if a.fit_json:
        fr = json.load(open(a.fit_json))["r"]
        verdict = "no grid point above the fit" if r <= fr else "A GRID POINT BEATS THE FIT"
        print(f"fit r {fr:.5f}, best grid r {r:.5f}: {verdict}")
        return 0 if r <= fr else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

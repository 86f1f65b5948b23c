#!/usr/bin/env python3
"""Warm against cold solves of the Table 1 points from one fixed set of starts.

A change to the solver changes which local optimum each warm solve of a sweep chain
ends in, and so the start of every later point: two chains compared point by point
mostly measure where their paths went (at alpha = 0 the stiffness sweep has several
local optima per point). This script removes the path: it runs each sweep's
continuation chain once (``adsm.sweep``, default policy) and keeps its solutions as
the starts, then solves every point cold (default guess) and warm from the chain's
kept solution of the previous point. The totals (SQP iterations, time, failures) and
the J comparison of warm against cold are then a property of the solver on that
fixed set, and the warm/cold ratios are the per-solve part of a sweep's cost (the
chain adds the guard's cold retries and the backward pass).

Save the starts once and reuse them to compare two builds on the same set:

    python3 benches/warm_starts.py --save-starts starts.json --out build_a.csv
    python3 benches/warm_starts.py --starts starts.json --out build_b.csv

Solves run one at a time by default (``--jobs``): on a 2-core machine two solves
side by side each run 15-30 % slower, which would blur the times (iteration counts
and J do not depend on it).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Dict, List, Optional, Tuple

import adsm

PARAMS = ("k", "c", "alpha")
REL_TOL = 1e-6


def chain_starts(param: str) -> List[adsm.Solution]:
    """The kept solutions of the default continuation chain over Table 1's values."""
    return list(adsm.sweep(param=param, warm=True, threads=1).solutions)


def solve_point(s: adsm.Solution, init: Optional[adsm.Solution]) -> Tuple[adsm.Solution, float]:
    p = s.params
    mesh = p["mesh"]
    t0 = time.perf_counter()
    out = adsm.solve(
        speed=p["speed"],
        k=p["k"],
        c=p["c"],
        alpha=p["alpha"],
        step_length=p["step_length"],
        n_ds=mesh["n_ds"],
        n_ss=mesh["n_ss"],
        init=init,
    )
    return out, time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", default="k,c,alpha", help="sweeps, comma separated (k, c, alpha)")
    ap.add_argument("--starts", help="JSON of saved starts (from --save-starts) instead of running the chains")
    ap.add_argument("--save-starts", help="write the chains' solutions here for a later --starts")
    ap.add_argument("--jobs", type=int, default=1, help="solves run side by side (default 1)")
    ap.add_argument("--out", help="per-case CSV")
    a = ap.parse_args()
    params = [p.strip() for p in a.params.split(",") if p.strip()]
    bad = [p for p in params if p not in PARAMS]
    if bad:
        ap.error(f"--params: {bad} not among {PARAMS}")

    starts: Dict[str, List[adsm.Solution]] = {}
    if a.starts:
        with open(a.starts) as fh:
            saved = json.load(fh)
        for p in params:
            if p not in saved:
                ap.error(f"--starts {a.starts}: no starts for sweep {p!r}")
            starts[p] = [adsm.Solution.from_json(t) for t in saved[p]]
    else:
        for p in params:
            t0 = time.perf_counter()
            starts[p] = chain_starts(p)
            print(f"# chain {p}: {len(starts[p])} points in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    if a.save_starts:
        with open(a.save_starts, "w") as fh:
            json.dump({p: [s.to_json() for s in v] for p, v in starts.items()}, fh)

    cases = []
    for p in params:
        sols = starts[p]
        for i, s in enumerate(sols):
            cases.append((p, i, "cold", s, None))
            if i > 0:
                cases.append((p, i, "warm", s, sols[i - 1]))
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
        results = list(ex.map(lambda c: solve_point(c[3], c[4]), cases))

    rows = []
    for (p, i, mode, s, _), (out, t) in zip(cases, results):
        rows.append(
            dict(
                sweep=p,
                index=i,
                value=s.params[p],
                mode=mode,
                status=out.status,
                iterations=out.iterations,
                J=out.J,
                time_s=t,
            )
        )
    if a.out:
        with open(a.out, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)

    print(f"{'sweep':6} {'mode':5} {'n':>3} {'SQP it':>7} {'time s':>8} {'failed':>6}   warm vs cold (points 1..n-1)")
    for p in params:
        by = {(r["index"], r["mode"]): r for r in rows if r["sweep"] == p}
        n = max(i for i, _ in by) + 1
        pts = range(1, n)
        line = {}
        for mode in ("cold", "warm"):
            sel = [by[(i, mode)] for i in pts]
            line[mode] = (
                sum(r["iterations"] for r in sel),
                sum(r["time_s"] for r in sel),
                sum(r["status"] not in ("Converged", "Acceptable") for r in sel),
            )
        above = sum(by[(i, "warm")]["J"] > by[(i, "cold")]["J"] * (1 + REL_TOL) + 1e-12 for i in pts)
        below = sum(by[(i, "warm")]["J"] < by[(i, "cold")]["J"] * (1 - REL_TOL) - 1e-12 for i in pts)
        for mode in ("cold", "warm"):
            it, t, f = line[mode]
            extra = ""
            if mode == "warm":
                ci, ct, _ = line["cold"]
                extra = (
                    f"   cold/warm: {ci / max(it, 1):.2f}x iterations, {ct / max(t, 1e-9):.2f}x time;"
                    f" warm J above cold at {above}, below at {below}, equal at {len(pts) - above - below}"
                )
            print(f"{p:6} {mode:5} {len(pts):3d} {it:7d} {t:8.1f} {f:6d}{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Markdown tables from the CSV written by ``compare_ipopt.py --out``.

    python3 benches/compare_ipopt_report.py results.csv --md docs/benchmarks/compare_ipopt.md

prints the per-subset summary (the README's table) and, with ``--md``, writes the
per-case table (atomically). Ratio = IPOPT time / adsm time (> 1: adsm faster); warm
medians are over the points that started warm; "lower J" counts only converged and
feasible solutions, gaps within 1e-6 relative are ties (the ``winner`` column).
"""
import argparse
import csv
import os
import statistics
import sys
from typing import Dict, List

SUBSETS = [("stiffness sweep", "k"), ("damping sweep", "c"), ("weight sweep", "alpha"), ("Fig. 4", "fig4")]


def load(path: str) -> List[Dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def subset(rows: List[Dict[str, str]], chain: str) -> List[Dict[str, str]]:
    return [r for r in rows if chain == "all" or r["chain"] == chain]


def wins(rows: List[Dict[str, str]]) -> str:
    c = {w: sum(r["winner"] == w for r in rows) for w in ("adsm", "ipopt", "tie")}
    return f"{c['adsm']} / {c['ipopt']} / {c['tie']}"


def med(rows: List[Dict[str, str]], key: str) -> float:
    vals = [float(r[key]) for r in rows]
    return statistics.median(vals) if vals else float("nan")


def summary(rows: List[Dict[str, str]]) -> str:
    out = [
        "| subset | cases | median ratio cold | median ratio warm | SQP iter adsm / IPOPT (median, cold) "
        "| lower J cold (adsm / IPOPT / tie) | lower J warm (adsm / IPOPT / tie) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, chain in SUBSETS + [("**all**", "all")]:
        rs = subset(rows, chain)
        cold = [r for r in rs if r["mode"] == "cold"]
        warm = [r for r in rs if r["mode"] == "warm"]
        warm_timed = [r for r in warm if r["start"] == "warm"]
        rc, rw = med(cold, "ratio"), med(warm_timed, "ratio")
        if chain == "all":
            cell_c = f"**{rc:.2f}** ({med(cold, 'ratio_with_build'):.2f} with graph building)"
            cell_w = f"**{rw:.2f}** ({med(warm_timed, 'ratio_with_build'):.2f})"
        else:
            cell_c, cell_w = f"{rc:.2f}", f"{rw:.2f}"
        out.append(
            f"| {name} | {len(cold)} | {cell_c} | {cell_w} | {med(cold, 'iter_adsm'):g} / "
            f"{med(cold, 'iter_ipopt'):g} | {wins(cold)} | {wins(warm)} |"
        )
    cold = [r for r in rows if r["mode"] == "cold"]
    warm_timed = [r for r in rows if r["mode"] == "warm" and r["start"] == "warm"]
    out.append("")
    out.append(
        f"Median times, cold: adsm {med(cold, 't_adsm'):.2f} s, IPOPT {med(cold, 't_ipopt'):.2f} s; "
        f"warm: {med(warm_timed, 't_adsm'):.2f} s and {med(warm_timed, 't_ipopt'):.2f} s. "
        f"Converged: adsm {sum(r['status_adsm'] in ('Converged', 'Acceptable') for r in rows)} of {len(rows)}, "
        f"IPOPT {sum(r['status_ipopt'].startswith('Solve') for r in rows)} of {len(rows)}. "
        f"Largest scaled violation of an adsm solution in the CasADi NLP "
        f"{max(float(r['viol_adsm']) for r in rows):.1e}; largest relative gap between adsm's J "
        f"and its re-evaluation there {max(abs(float(r['validation_rel_gap'])) for r in rows):.1e}."
    )
    tot = {k: sum(float(r[k]) for r in cold) for k in ("t_adsm_subproblem", "t_adsm_hessian", "t_adsm_evaluation", "t_adsm_line_search", "t_adsm_info")}
    out.append(
        "Where adsm's cold time goes (sums over the cold solves): subproblems "
        f"{100 * tot['t_adsm_subproblem'] / tot['t_adsm_info']:.0f} %, Hessian and convexification "
        f"{100 * tot['t_adsm_hessian'] / tot['t_adsm_info']:.0f} %, evaluation "
        f"{100 * tot['t_adsm_evaluation'] / tot['t_adsm_info']:.1f} %, line search "
        f"{100 * tot['t_adsm_line_search'] / tot['t_adsm_info']:.1f} %."
    )
    return "\n".join(out)


def per_case(rows: List[Dict[str, str]], csv_name: str) -> str:
    out = [
        "# adsm against CasADi + IPOPT: every case",
        "",
        "Written by `benches/compare_ipopt_report.py` from the CSV of",
        "`/tmp/ipopt-venv/bin/python benches/compare_ipopt.py --cases all --modes cold,warm --out results.csv`",
        f"(one run, both solvers in the same process; raw numbers in `{csv_name}` beside this file).",
        "rel. gap = (J_IPOPT − J_adsm)/J_adsm (negative: IPOPT lower); ratio = IPOPT time / adsm time",
        "(> 1: adsm faster); t IPOPT is IPOPT's own `t_wall_total`; `start` is the start adsm's warm",
        "mode used (the first point of each sweep is cold in both solvers).",
        "",
        "| mode | case | start | J adsm | J IPOPT | rel. gap | iter adsm / IPOPT | QP iter adsm | t adsm (s) "
        "| t IPOPT (s) | ratio | lower J | status adsm / IPOPT |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        st_i = r["status_ipopt"].replace("Solve_Succeeded", "Succeeded")
        out.append(
            f"| {r['mode']} | {r['case']} | {r['start']} | {float(r['J_adsm']):.6g} | {float(r['J_ipopt']):.6g} "
            f"| {float(r['rel_gap']):+.1e} | {r['iter_adsm']} / {r['iter_ipopt']} | {r['qp_iter_adsm']} "
            f"| {float(r['t_adsm']):.2f} | {float(r['t_ipopt']):.2f} | {float(r['ratio']):.2f} | {r['winner']} "
            f"| {r['status_adsm']} / {st_i} |"
        )
    return "\n".join(out) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--md", default=None, help="write the per-case table here")
    a = ap.parse_args()
    rows = load(a.csv)
    print(summary(rows))
    if a.md:
        tmp = a.md + ".tmp"
        with open(tmp, "w") as fh:
            fh.write(per_case(rows, os.path.basename(a.csv)))
        os.replace(tmp, a.md)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Markdown tables from the CSV written by ``compare_ipopt.py --out``.

    python3 benches/compare_ipopt_report.py results.csv --md docs/benchmarks/compare_ipopt.md

prints the per-subset summary (the README's table) and, with ``--md``, writes the
per-case table (atomically). Ratio = IPOPT time / adsm time (> 1: adsm faster), each
solver's best time over the run's rounds, IPOPT at its best (its fastest converged
variant per case). "In-process" is adsm's time in the harness's process; "fresh process"
its first solve in a new ``adsm solve`` process (the solve time the CLI reports). "Lower
J" counts only converged and feasible solutions, gaps within 1e-6 relative are ties,
against the J of IPOPT's fastest variant (the ``winner`` column).
"""
import argparse
import csv
import os
import statistics
import sys
from typing import Dict, List

SUBSETS = [("stiffness sweep", "k"), ("damping sweep", "c"), ("weight sweep", "alpha"), ("Fig. 4", "fig4")]


def variants(rows: List[Dict[str, str]]) -> List[str]:
    """IPOPT's variants of these rows (the CSV's ``t_ipopt_<variant>`` columns they fill)."""
    out: List[str] = []
    for r in rows:
        out += [k[len("t_ipopt_"):] for k, v in r.items()
                if k.startswith("t_ipopt_") and v not in (None, "") and k[len("t_ipopt_"):] not in out]
    return out


def load(path: str) -> List[Dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def subset(rows: List[Dict[str, str]], chain: str) -> List[Dict[str, str]]:
    return [r for r in rows if chain == "all" or r["chain"] == chain]


def wins(rows: List[Dict[str, str]], key: str = "winner") -> str:
    c = {w: sum(r[key] == w for r in rows) for w in ("adsm", "ipopt", "tie")}
    return f"{c['adsm']} / {c['ipopt']} / {c['tie']}"


def med(rows: List[Dict[str, str]], key: str) -> float:
    vals = [float(r[key]) for r in rows if r.get(key) not in (None, "")]
    return statistics.median(vals) if vals else float("nan")


def converged_adsm(r: Dict[str, str]) -> bool:
    return r["status_adsm"] in ("Converged", "Acceptable")


def summary(rows: List[Dict[str, str]]) -> str:
    out = [
        "| subset | cases | median ratio cold, in-process | cold, fresh process | median ratio warm "
        "| iter adsm / IPOPT cold (median) | iter adsm / IPOPT warm (median) "
        "| lower J cold (adsm / IPOPT / tie) | lower J warm (adsm / IPOPT / tie) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, chain in SUBSETS + [("**all**", "all")]:
        rs = subset(rows, chain)
        cold = [r for r in rs if r["mode"] == "cold"]
        warm = [r for r in rs if r["mode"] == "warm"]
        if not cold and not warm:
            continue
        cells = [f"{med(cold, 'ratio'):.2f}", f"{med(cold, 'ratio_fresh'):.2f}", f"{med(warm, 'ratio'):.2f}"]
        if chain == "all":
            cells = [f"**{c}**" for c in cells]
        out.append(
            f"| {name} | {max(len(cold), len(warm))} | {' | '.join(cells)} | {med(cold, 'iter_adsm'):g} / "
            f"{med(cold, 'iter_ipopt'):g} | {med(warm, 'iter_adsm'):g} / {med(warm, 'iter_ipopt'):g} "
            f"| {wins(cold)} | {wins(warm)} |"
        )
    out.append("")
    for mode in ("cold", "warm"):
        rs = [r for r in rows if r["mode"] == mode]
        if not rs:
            continue
        vs = variants(rs)
        n = len(rs)
        line = (
            f"{mode.capitalize()}: median time adsm {med(rs, 't_adsm'):.3f} s in-process"
            + (f", {med(rs, 't_adsm_fresh'):.3f} s in a fresh process ({med(rs, 't_adsm_fresh_process'):.3f} s "
               f"the whole process)" if mode == "cold" else "")
            + f", IPOPT at its best {med(rs, 't_ipopt'):.3f} s. Per IPOPT variant, median time / ratio / "
            "converged / fastest in: "
            + "; ".join(
                f"{v} {med(rs, 't_ipopt_' + v):.3f} s / {med(rs, 'ratio_' + v):.2f} / "
                f"{sum(r['ok_ipopt_' + v] == 'True' for r in rs)} / {sum(r['ipopt_best'] == v for r in rs)}"
                for v in vs
            )
            + f". Converged: adsm {sum(converged_adsm(r) for r in rs)} of {n}"
            + (f" (fresh process {sum(r.get('status_adsm_fresh') in ('Converged', 'Acceptable') for r in rs)})"
               if mode == "cold" else "")
            + f", IPOPT's fastest variant {sum(r['status_ipopt'].startswith('Solve') for r in rs)} of {n}. "
            f"adsm's J equal or lower: {sum(r['winner'] in ('adsm', 'tie') for r in rs)} of {n} against the "
            f"fastest variant, {sum(r['winner_min'] in ('adsm', 'tie') for r in rs)} of {n} against the lowest "
            "J of any converged variant."
        )
        out.append(line)
        out.append("")
    out.append(
        f"Largest scaled violation of an adsm solution in the CasADi NLP "
        f"{max(float(r['viol_adsm']) for r in rows):.1e}; largest relative gap between adsm's J "
        f"and its re-evaluation there {max(abs(float(r['validation_rel_gap'])) for r in rows):.1e}; "
        f"fresh-process J identical to in-process: "
        f"{sum(r['J_adsm_fresh'] == r['J_adsm'] for r in rows if r.get('J_adsm_fresh'))} of "
        f"{sum(1 for r in rows if r.get('J_adsm_fresh'))}."
    )
    return "\n".join(out)


def per_case(rows: List[Dict[str, str]], csv_name: str) -> str:
    out = [
        "# adsm against CasADi + IPOPT: every case",
        "",
        "Written by `benches/compare_ipopt_report.py` from the CSV of `benches/compare_ipopt.py`",
        f"(one run, rounds alternated; raw numbers, every IPOPT variant's, in `{csv_name}` beside this",
        "file). Times are each solver's best over the rounds; IPOPT's is its fastest converged variant",
        "(named in `IPOPT best`). rel. gap = (J_IPOPT − J_adsm)/J_adsm (negative: IPOPT lower);",
        "ratio = IPOPT time / adsm time (> 1: adsm faster); t IPOPT is IPOPT's own `t_wall_total`;",
        "t adsm fresh is the solve time `adsm solve` reports as the first solve of a new process.",
        "A warm case is the case with k × 1.01, started from the solver's own cold solution.",
        "",
        "| mode | case | J adsm | J IPOPT | rel. gap | iter adsm / IPOPT | t adsm (s) | t adsm fresh (s) "
        "| t IPOPT (s) | IPOPT best | ratio | ratio fresh | lower J | status adsm / IPOPT |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        st_i = r["status_ipopt"].replace("Solve_Succeeded", "Succeeded")
        fr = f"{float(r['t_adsm_fresh']):.3f}" if r.get("t_adsm_fresh") else ""
        rf = f"{float(r['ratio_fresh']):.2f}" if r.get("ratio_fresh") else ""
        out.append(
            f"| {r['mode']} | {r['case']} | {float(r['J_adsm']):.6g} | {float(r['J_ipopt']):.6g} "
            f"| {float(r['rel_gap']):+.1e} | {r['iter_adsm']} / {r['iter_ipopt']} "
            f"| {float(r['t_adsm']):.3f} | {fr} | {float(r['t_ipopt']):.3f} | {r['ipopt_best']} "
            f"| {float(r['ratio']):.2f} | {rf} | {r['winner']} | {r['status_adsm']} / {st_i} |"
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

"""Wall time of a 64-point grid (4 × 4 × 4 around the Fig. 4 point, 1.25 m/s, default
mesh) on a Dask LocalCluster of 2 workers against 1 worker (threads_per_worker=1, one
core per chain task), and the check that both give identical rows.

    python benches/grid_scaling.py [--n-ds 20 --n-ss 40] [--repeat 1] [--write]

Needs the package with its dask extra: pip install "./crates/adsm-py[dask]".
Prints one line per run and the speed-up (with --write also into
docs/benchmarks/grid_scaling.md); exits 1 if the rows differ.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import time
from typing import Any, Dict, List

import adsm
from distributed import Client, LocalCluster

K = [4e4, 4.5e4, 5e4, 5.5e4]
C = [1.5e4, 2e4, 2.5e4, 3e4]
ALPHA = [1e-4, 2.2e-4, 5e-4, 1e-3]


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _machine_busy() -> float:
    """CPU seconds the whole machine has been busy (Linux /proc/stat; 0 elsewhere)."""
    try:
        with open("/proc/stat", encoding="ascii") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except OSError:
        return 0.0
    idle = v[3] + (v[4] if len(v) > 4 else 0)
    return (sum(v[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def run(n_workers: int, mesh: Dict[str, int]) -> "tuple[float, float, float, adsm.GridResult]":
    """Wall time, CPU time of the workers, CPU time of the whole machine (s), result."""
    with LocalCluster(
        n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, Client(cluster) as client:
        client.run(lambda: adsm.solve(n_ds=3, n_ss=4, max_iter=5))  # import and warm up
        cpu0 = sum(client.run(_cpu).values())
        busy0 = _machine_busy()
        t0 = time.perf_counter()
        res = adsm.grid(k=K, c=C, alpha=ALPHA, speed=1.25, **mesh, client=client)
        wall = time.perf_counter() - t0
        busy = _machine_busy() - busy0
        return wall, sum(client.run(_cpu).values()) - cpu0, busy, res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-ds", type=int, default=20)
    ap.add_argument("--n-ss", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--write", action="store_true", help="write docs/benchmarks/grid_scaling.md")
    a = ap.parse_args()
    mesh = dict(n_ds=a.n_ds, n_ss=a.n_ss)
    lines: List[str] = []

    def say(line: str) -> None:
        print(line, flush=True)
        lines.append(line)

    say(
        f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.2f}; 64 points, mesh ({a.n_ds}, {a.n_ss})"
    )
    times: Dict[int, List[float]] = {1: [], 2: []}
    results: Dict[int, Any] = {}
    for _ in range(a.repeat):
        for n in (1, 2):
            t, cpu, busy, res = run(n, mesh)
            times[n].append(t)
            results[n] = res
            say(
                f"{n} worker(s): {t:7.2f} s wall, {cpu:7.2f} s worker CPU "
                f"({cpu / t:.2f} cores), machine busy {busy / t:.2f} of "
                f"{os.cpu_count()} cores (others: {(busy - cpu) / t:.2f}), {res.failed} failed"
            )
    one, two = results[1].columns, results[2].columns
    same = all(one[c] == two[c] for c in one if c != "time")
    t1, t2 = min(times[1]), min(times[2])
    say(
        f"speed-up 2 workers / 1 worker: {t1 / t2:.2f}x (best of {a.repeat}); "
        f"rows identical: {same}"
    )
    if a.write:
        path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs",
                            "benchmarks", "grid_scaling.md")
        body = "\n".join(lines)
        with open(path, "w", encoding="utf-8") as f:
            f.write(
                "# Grid scaling: 2 Dask workers against 1\n\n"
                "Written by `python benches/grid_scaling.py --write` (4 × 4 × 4 grid around "
                "the Fig. 4 point, 1.25 m/s; LocalCluster, threads_per_worker=1; wall time "
                "of `adsm.grid(..., client=client)`; worker CPU from getrusage).\n\n"
                f"```\n{body}\n```\n"
            )
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())

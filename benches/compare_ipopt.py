#!/usr/bin/env python3
"""adsm against CasADi + IPOPT on the same transcription (SPEC v2).

The NLP below replicates ``crates/adsm-core/src/transcription.rs`` exactly: mesh
(N_DS, N_SS) = (20, 40), the variable layout (node states, leg-2 states,
interval-constant controls, T_DS, power slacks at nodes and interval midpoints), the
fixed values s1(0) = ṡ1(0) = 0 and s2(T_DS) = ṡ2(T_DS) = 0, trapezoidal defects,
Simpson J_w with Hermite midpoint states, J_f from second divided differences with
ε = 1, periodicity, path constraints once per physical node, the T_DS and safety
bounds, the variable / row scales of ``Scales`` and the objective divided by J0.
The default initial guess is guess.rs's ``default_guess``; warm starts copy the
neighbour's node trajectory, clamp it into the bounds and refill the slacks
(guess.rs's ``warm_start`` on the same mesh).

The NLP is built once per structure (slacks for alpha < 1, none at alpha = 1) with
(k, c, alpha, speed, step length) as CasADi parameters, so graph building is timed
separately from the solves.

IPOPT (MUMPS, exact Hessian, tol 1e-8) is given its best: every case is solved by
several variants and the fastest converged one is the published time. Cold, from the
default guess: ``mu_strategy`` adaptive and monotone. Warm (the case with k × 1.01,
re-solved from the solver's own cold solution of the case; each μ strategy from its
own cold solve): primal only, and with that solve's multipliers (lam_g, lam_x) and
``warm_start_init_point yes``, the warm-start pushes and fractions and ``mu_init`` at
each ``--warm-push`` value.

adsm (default settings): in this process through its Python bindings (its warm start
from its cold solution carries the multipliers), and cold in a fresh process, the
first solve of a new ``adsm solve`` process (no symbolic analysis kept from an earlier
solve), its reported solve time and the whole process's wall time.

Timing: ``--rounds`` rounds over all cases; per case the order of the two solvers
alternates from round to round and case to case, and each solver's (each variant's)
best time over the rounds is kept.

Every adsm solution is also evaluated in this NLP (constraint violation and J), which
validates the CasADi transcription against adsm's on every case.

    python3 benches/compare_ipopt.py --cases fig4 --modes cold,warm --out fig4.csv
    python3 benches/compare_ipopt.py --cases all --modes cold,warm --out results.csv
    python3 benches/compare_ipopt.py --optima tests/data/ipopt_optima.csv
    python3 benches/compare_ipopt.py --model family --rounds 3 --out models.csv

``--model kelvin-voigt|minimal-biped|slip|family`` compares another model of the family
(or each in turn), cold, on its Fig. 4-like case: ``compare_ipopt_models.py --part
speed``, which builds that model's NLP in CasADi.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import statistics
import sys
import subprocess
import time
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

# Both solvers single-threaded (an adsm solve is): BLAS threads inside MUMPS only
# fight over a shared 2-core machine (Fig. 4 cold under load: IPOPT 0.75 s with the
# default threads, 0.34 s with one). Set before NumPy and CasADi load BLAS.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

import adsm

# ----- constants (params.rs defaults, docs/formulation.md §1) -----
MASS, GRAV, LMAX = 69.7, 9.81, 1.21
B_POS, B_NEG = 0.25, 1.20
JF_EPS = 1.0
N_DS, N_SS = 20, 40
TDS_FRACTION = 0.2
STEP_LENGTHS = {1.00: 0.53, 1.25: 0.62, 1.50: 0.69}
TIE_REL = 1e-6
FEAS_TOL = 1e-6  # scaled constraint violation for a solution to count as feasible


# ----- cases (docs/formulation.md §7; sweep.rs table1_values / FIG4_CASES) -----
@dataclass
class Case:
    name: str
    chain: str  # warm-start chain ("k", "c", "alpha", or "fig4")
    speed: float
    step: float
    k: float
    c: float
    alpha: float


def table1_cases() -> List[Case]:
    c_vals = [0.0, 1e3] + [2.5e3 * i for i in range(1, 17)] + [5e4, 6e4]
    a_vals = [0.0, 1e-6, 5e-6, 1e-5, 2.5e-5, 5e-5, 7.5e-5, 1e-4, 2.5e-4, 5e-4, 7.5e-4,
              1e-3, 2.5e-3, 5e-3, 7.5e-3, 1e-2, 5e-2, 1e-1, 5e-1, 1.0]
    out = [Case(f"k={5e3 * i:g}", "k", 1.25, 0.62, 5e3 * i, 100.0, 0.0) for i in range(1, 21)]
    out += [Case(f"c={c:g}", "c", 1.25, 0.62, 2e4, c, 0.0) for c in c_vals]
    out += [Case(f"alpha={a:g}", "alpha", 1.25, 0.62, 5e4, 100.0, a) for a in a_vals]
    return out


def fig4_cases() -> List[Case]:
    return [Case(f"fig4 v={v:.2f}", "fig4", v, STEP_LENGTHS[v], k, c, a)
            for v, k, c, a in [(1.00, 4e4, 1e4, 2.2e-4), (1.25, 5e4, 2e4, 2.2e-4),
                               (1.50, 7e4, 4.2e4, 1.9e-4)]]


# ----- layout (transcription.rs Layout) -----
class Layout:
    def __init__(self, n_ds: int, n_ss: int, has_slacks: bool):
        self.n_ds, self.n_ss, self.has_slacks = n_ds, n_ss, has_slacks
        n = self.n = n_ds + n_ss
        self.off_z2 = 6 * (n + 1)
        self.off_u1 = self.off_z2 + 2 * (n_ds + 1)
        self.off_u2 = self.off_u1 + n
        self.tds = self.off_u2 + n_ds
        self.off_p1 = self.tds + 1
        if has_slacks:
            self.off_p2 = self.off_p1 + 2 * (2 * n + 1)
            self.n_var = self.off_p2 + 2 * (2 * n_ds + 1)
        else:
            self.off_p2 = self.n_var = self.off_p1
        self.n_core = self.tds + 1

    def z1(self, node: int, k: int) -> int:
        return 6 * node + k

    def z2(self, node: int, k: int) -> int:
        return self.off_z2 + 2 * node + k

    def u1(self, j: int) -> int:
        return self.off_u1 + j

    def u2(self, j: int) -> int:
        return self.off_u2 + j

    def p(self, leg: int, pt: int, neg: bool) -> int:
        return (self.off_p1 if leg == 1 else self.off_p2) + 2 * pt + int(neg)

    def is_ds(self, j: int) -> bool:
        return j < self.n_ds

    def ds_state(self, node: int) -> List[int]:
        return [self.z1(node, k) for k in range(6)] + [self.z2(node, 0), self.z2(node, 1)]

    def ss_state(self, node: int) -> List[int]:
        return [self.z1(node, k) for k in range(6)]

    def n_force_samples(self) -> int:
        return self.n + 1 + self.n_ds

    def force_sample(self, q: int) -> Tuple[int, int]:
        if q <= self.n:
            return self.z1(q, 4), self.z1(q, 5)
        return self.z2(q - self.n, 0), self.z2(q - self.n, 1)

    def gap_is_ds(self, g: int) -> bool:
        return self.is_ds(g) if g < self.n else True


# ----- scales (transcription.rs Scales); works on floats and CasADi expressions -----
def scales(k, alpha, speed, step):
    t = step / speed
    w = MASS * GRAV
    s = w / k
    return dict(pos=0.1, vel=0.1, s=s, sd=5.0 * s / t, u=25.0 * s / (t * t), tds=0.1 * t,
                power=w * 0.1, force=w, obj=(1.0 - alpha) * w * 0.01 + alpha * w / t ** 1.5)


def var_scale_list(lay: Layout, sc) -> list:
    vs = [1.0] * lay.n_var
    st = [sc["pos"], sc["pos"], sc["vel"], sc["vel"], sc["s"], sc["sd"]]
    for node in range(lay.n + 1):
        for k in range(6):
            vs[lay.z1(node, k)] = st[k]
    for node in range(lay.n_ds + 1):
        vs[lay.z2(node, 0)] = sc["s"]
        vs[lay.z2(node, 1)] = sc["sd"]
    for j in range(lay.n):
        vs[lay.u1(j)] = sc["u"]
    for j in range(lay.n_ds):
        vs[lay.u2(j)] = sc["u"]
    vs[lay.tds] = sc["tds"]
    for i in range(lay.off_p1, lay.n_var):
        vs[i] = sc["power"]
    return vs


def row_scale_list(lay: Layout, sc) -> list:
    cs = [sc["pos"], sc["pos"], sc["vel"], sc["vel"], sc["s"], sc["sd"], sc["s"], sc["sd"]]
    rows = []
    for j in range(lay.n):
        rows += cs[: 8 if lay.is_ds(j) else 6]
    rows += cs[:6]
    if lay.has_slacks:
        rows += [sc["power"]] * (2 * lay.n + 1 + 2 * lay.n_ds + 1)
    rows += [sc["pos"]] * (lay.n + 1 + lay.n_ds)
    rows += [sc["force"]] * (lay.n + lay.n_ds - 1)
    return rows


def bounds(lay: Layout, step: float, speed: float) -> Tuple[np.ndarray, np.ndarray]:
    """Physical bounds (transcription.rs Transcription::new)."""
    lo = np.full(lay.n_var, -np.inf)
    hi = np.full(lay.n_var, np.inf)
    for node in range(lay.n + 1):
        lo[lay.z1(node, 1)], hi[lay.z1(node, 1)] = 0.3 * LMAX, LMAX
        lo[lay.z1(node, 4)], hi[lay.z1(node, 4)] = -0.5 * LMAX, 0.0
    for node in range(lay.n_ds + 1):
        lo[lay.z2(node, 0)], hi[lay.z2(node, 0)] = -0.5 * LMAX, 0.0
    for i in [lay.z1(0, 4), lay.z1(0, 5), lay.z2(lay.n_ds, 0), lay.z2(lay.n_ds, 1)]:
        lo[i] = hi[i] = 0.0
    lo[lay.tds], hi[lay.tds] = 0.005, 0.9 * step / speed
    lo[lay.off_p1:] = 0.0
    return lo, hi


# ----- model (model.rs), symbolic -----
def leg_force(s, sd, k, c):
    return -s * (k - c * sd)


def leg_length(x, y, foot):
    return ca.sqrt((x - foot) ** 2 + y ** 2)


def leg_power(com, s, sd, foot, k, c):
    x, y, vx, vy = com
    ldot = ((x - foot) * vx + y * vy) / leg_length(x, y, foot)
    return leg_force(s, sd, k, c) * (ldot - sd)


def com_accel(x, y, legs, k, c):
    fx, fy = 0.0, -MASS * GRAV
    for s, sd, foot in legs:
        f = leg_force(s, sd, k, c)
        ll = leg_length(x, y, foot)
        fx = fx + f * (x - foot) / ll
        fy = fy + f * y / ll
    return fx / MASS, fy / MASS


def rhs_ds(z, u1, u2, k, c, step):
    ax, ay = com_accel(z[0], z[1], [(z[4], z[5], 0.0), (z[6], z[7], -step)], k, c)
    return [z[2], z[3], ax, ay, z[5], u1, z[7], u2]


def rhs_ss(z, u1, k, c):
    ax, ay = com_accel(z[0], z[1], [(z[4], z[5], 0.0)], k, c)
    return [z[2], z[3], ax, ay, z[5], u1]


def hermite_mid(a, b, da, db, h):
    return (a + b) * 0.5 + h * (da - db) * 0.125


def default_guess_samples(case, n_ds: int, n_ss: int) -> dict:
    """guess.rs default_guess's node trajectory (physical, mesh (n_ds, n_ss)): z1 rows
    (x, y, ẋ, ẏ, s1, ṡ1) at nodes 0..N, z2 rows (s2, ṡ2) at nodes 0..N_DS, the controls
    s̈1 per interval and s̈2 per DS interval, and T_DS. ``case`` needs speed, step, k."""
    t = case.step / case.speed
    tds = TDS_FRACTION * t
    v = case.speed
    s_static = -MASS * GRAV / case.k
    x_at = lambda tm: -0.5 * case.step + v * (tm - 0.5 * tds)  # noqa: E731
    x0 = x_at(0.0)
    y0 = (0.99 * LMAX) ** 2 - x0 * x0
    y0 = math.sqrt(y0) if y0 > 0.0 else 0.5 * LMAX
    w = math.pi / tds
    s1 = lambda tm: 0.5 * s_static * (1.0 - math.cos(w * tm)) if tm < tds else s_static  # noqa: E731
    sd1 = lambda tm: 0.5 * s_static * w * math.sin(w * tm) if tm < tds else 0.0  # noqa: E731
    u1 = lambda tm: 0.5 * s_static * w * w * math.cos(w * tm) if tm < tds else 0.0  # noqa: E731
    h_ds = tds / n_ds
    h_ss = (t - tds) / n_ss
    n = n_ds + n_ss
    t_node = lambda nd: nd * h_ds if nd <= n_ds else tds + (nd - n_ds) * h_ss  # noqa: E731
    t_mid = lambda j: 0.5 * (t_node(j) + t_node(j + 1))  # noqa: E731
    z1 = [[x_at(t_node(nd)), y0, v, 0.0, s1(t_node(nd)), sd1(t_node(nd))] for nd in range(n + 1)]
    z2 = [[s_static - s1(t_node(nd)), -sd1(t_node(nd))] for nd in range(n_ds + 1)]
    return dict(z1=z1, z2=z2, u1=[u1(t_mid(j)) for j in range(n)],
                u2=[-u1(t_mid(j)) for j in range(n_ds)], tds=tds, s_static=s_static)


class Structure:
    """One NLP (mesh and slack structure) with parameters p = (k, c, alpha, speed, step)."""

    def __init__(self, n_ds: int, n_ss: int, has_slacks: bool, ipopt_opts: dict):
        t0 = time.perf_counter()
        lay = self.lay = Layout(n_ds, n_ss, has_slacks)
        xs = ca.SX.sym("xs", lay.n_var)
        p = ca.SX.sym("p", 5)
        k, c, alpha, speed, step = (p[i] for i in range(5))
        T = step / speed
        sc = scales(k, alpha, speed, step)
        vs = ca.vertcat(*var_scale_list(lay, sc))
        rs = ca.vertcat(*row_scale_list(lay, sc))
        x = xs * vs
        X = [x[i] for i in range(lay.n_var)]
        tds = X[lay.tds]
        h_ds = tds / n_ds
        h_ss = (T - tds) / n_ss
        hj = lambda j: h_ds if lay.is_ds(j) else h_ss  # noqa: E731
        n = lay.n
        g = []
        # collocation defects
        for j in range(n):
            if lay.is_ds(j):
                za = [X[i] for i in lay.ds_state(j)]
                zb = [X[i] for i in lay.ds_state(j + 1)]
                u1, u2 = X[lay.u1(j)], X[lay.u2(j)]
                fa = rhs_ds(za, u1, u2, k, c, step)
                fb = rhs_ds(zb, u1, u2, k, c, step)
                g += [zb[q] - za[q] - h_ds * 0.5 * (fa[q] + fb[q]) for q in range(8)]
            else:
                za = [X[i] for i in lay.ss_state(j)]
                zb = [X[i] for i in lay.ss_state(j + 1)]
                u1 = X[lay.u1(j)]
                fa, fb = rhs_ss(za, u1, k, c), rhs_ss(zb, u1, k, c)
                g += [zb[q] - za[q] - h_ss * 0.5 * (fa[q] + fb[q]) for q in range(6)]
        # periodicity
        a0 = [X[lay.z1(0, q)] for q in range(4)] + [X[lay.z2(0, 0)], X[lay.z2(0, 1)]]
        aN = [X[lay.z1(n, q)] for q in range(6)]
        per = [aN[q] - a0[q] for q in range(6)]
        per[0] = per[0] - step
        g += per
        # powers at nodes and midpoints (the slack definitions)
        powers = []
        for leg, n_int in [(1, n), (2, n_ds)]:
            foot = 0.0 if leg == 1 else -step
            for pt in range(2 * n_int + 1):
                if pt % 2 == 0:
                    node = pt // 2
                    com = [X[lay.z1(node, q)] for q in range(4)]
                    if leg == 1:
                        s, sd = X[lay.z1(node, 4)], X[lay.z1(node, 5)]
                    else:
                        s, sd = X[lay.z2(node, 0)], X[lay.z2(node, 1)]
                else:
                    j = pt // 2
                    h = hj(j)
                    if lay.is_ds(j):
                        za = [X[i] for i in lay.ds_state(j)]
                        zb = [X[i] for i in lay.ds_state(j + 1)]
                        fa = rhs_ds(za, 0.0, 0.0, k, c, step)
                        fb = rhs_ds(zb, 0.0, 0.0, k, c, step)
                    else:
                        za = [X[i] for i in lay.ss_state(j)]
                        zb = [X[i] for i in lay.ss_state(j + 1)]
                        fa, fb = rhs_ss(za, 0.0, k, c), rhs_ss(zb, 0.0, k, c)
                    com = [hermite_mid(za[q], zb[q], fa[q], fb[q], h) for q in range(4)]
                    i_s, i_sd = (4, 5) if leg == 1 else (6, 7)
                    s = hermite_mid(za[i_s], zb[i_s], za[i_sd], zb[i_sd], h)
                    sd = (za[i_sd] + zb[i_sd]) * 0.5
                powers.append((leg, pt, leg_power(com, s, sd, foot, k, c)))
        if has_slacks:
            for leg, pt, pw in powers:
                g.append(pw - X[lay.p(leg, pt, False)] + X[lay.p(leg, pt, True)])
        self.n_eq = len(g)
        # path constraints, once per physical node
        for node in range(n + 1):
            g.append(leg_length(X[lay.z1(node, 0)], X[lay.z1(node, 1)], 0.0) - LMAX)
        for node in range(1, n_ds + 1):
            g.append(leg_length(X[lay.z1(node, 0)], X[lay.z1(node, 1)], -step) - LMAX)
        for node in range(1, n + 1):
            g.append(-leg_force(X[lay.z1(node, 4)], X[lay.z1(node, 5)], k, c))
        for node in range(1, n_ds):
            g.append(-leg_force(X[lay.z2(node, 0)], X[lay.z2(node, 1)], k, c))
        gs = ca.vertcat(*g) / rs
        self.n_g = len(g)
        # J_w (Simpson over slacks) and J_f (second divided differences)
        def simpson(pp, pm):
            total = 0.0
            for leg, n_int in [(1, n), (2, n_ds)]:
                for j in range(n_int):
                    acc = 0.0
                    for pt, wt in [(2 * j, 1.0), (2 * j + 1, 4.0), (2 * j + 2, 1.0)]:
                        acc = acc + wt * (pp(leg, pt) / B_POS + pm(leg, pt) / B_NEG)
                    total = total + hj(j) / 6.0 * acc
            return total

        pw_of = {(leg, pt): pw for leg, pt, pw in powers}
        jw_traj = simpson(lambda leg, pt: ca.fmax(pw_of[leg, pt], 0.0),
                          lambda leg, pt: ca.fmax(-pw_of[leg, pt], 0.0))
        ksamp = lay.n_force_samples()
        forces = [leg_force(X[a], X[b], k, c) for a, b in map(lay.force_sample, range(ksamp))]
        gap_h = [h_ds if lay.gap_is_ds(q) else h_ss for q in range(ksamp - 1)]
        r2 = 0.0
        for i in range(1, ksamp - 1):
            h0, h1 = gap_h[i - 1], gap_h[i]
            d2 = ((forces[i + 1] - forces[i]) / h1 - (forces[i] - forces[i - 1]) / h0) * 2.0 / (h0 + h1)
            r2 = r2 + (h0 + h1) * 0.5 * d2 ** 2
        jf = ca.sqrt(r2 + JF_EPS)
        if has_slacks:
            jw = simpson(lambda leg, pt: X[lay.p(leg, pt, False)],
                         lambda leg, pt: X[lay.p(leg, pt, True)])
            f = ((1.0 - alpha) * jw + alpha * jf) / sc["obj"]
        else:
            f = alpha * jf / sc["obj"]
        self.f_fn = ca.Function("f", [xs, p], [f])
        self.g_fn = ca.Function("g", [xs, p], [gs])
        # J recomputed from the trajectory (J_w from |P| itself, not from the slacks)
        self.parts_fn = ca.Function("parts", [xs, p], [jw_traj, jf])
        self.power_fn = ca.Function("powers", [xs, p], [ca.vertcat(*[pw for _, _, pw in powers])])
        self.nlp = {"x": xs, "p": p, "f": f, "g": gs}
        self.base_opts = ipopt_opts
        self.solvers: Dict[str, object] = {}
        self.build_time = time.perf_counter() - t0
        self.solver_build_times: Dict[str, float] = {}
        self.lbg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_g - self.n_eq, -np.inf)])
        self.ubg = np.zeros(self.n_g)

    # --- numeric helpers ---
    def scale_vec(self, case: Case) -> np.ndarray:
        return np.array(var_scale_list(self.lay, scales(case.k, case.alpha, case.speed, case.step)),
                        dtype=float)

    def pvec(self, case: Case) -> np.ndarray:
        return np.array([case.k, case.c, case.alpha, case.speed, case.step])

    def fill_slacks(self, x_phys: np.ndarray, case: Case) -> np.ndarray:
        """guess.rs fill_slacks: P⁺ = max(P, 0), P⁻ = max(−P, 0) of the trajectory."""
        x = x_phys.copy()
        lay = self.lay
        if not lay.has_slacks:
            return x
        vs = self.scale_vec(case)
        pw = np.array(self.power_fn(x / vs, self.pvec(case))).ravel()
        pts = [(1, pt) for pt in range(2 * lay.n + 1)] + [(2, pt) for pt in range(2 * lay.n_ds + 1)]
        for (leg, pt), v in zip(pts, pw):
            x[lay.p(leg, pt, False)] = max(v, 0.0)
            x[lay.p(leg, pt, True)] = max(-v, 0.0)
        return x

    def default_guess(self, case: Case) -> np.ndarray:
        """guess.rs default_guess, physical."""
        lay = self.lay
        g = default_guess_samples(case, lay.n_ds, lay.n_ss)
        x = np.zeros(lay.n_var)
        for nd in range(lay.n + 1):
            for q, val in enumerate(g["z1"][nd]):
                x[lay.z1(nd, q)] = val
        for nd in range(lay.n_ds + 1):
            x[lay.z2(nd, 0)], x[lay.z2(nd, 1)] = g["z2"][nd]
        for j in range(lay.n):
            x[lay.u1(j)] = g["u1"][j]
        for j in range(lay.n_ds):
            x[lay.u2(j)] = g["u2"][j]
        x[lay.tds] = g["tds"]
        return self.fill_slacks(x, case)

    def warm_guess(self, core_phys: np.ndarray, case: Case) -> np.ndarray:
        """guess.rs warm_start on the same mesh: copy, clamp into bounds, refill slacks."""
        x = np.zeros(self.lay.n_var)
        x[: self.lay.n_core] = core_phys[: self.lay.n_core]
        lo, hi = bounds(self.lay, case.step, case.speed)
        x = np.clip(x, lo, hi)
        return self.fill_slacks(x, case)

    def from_adsm(self, sol) -> np.ndarray:
        """Physical variable vector of an adsm Solution (slacks recomputed from the power)."""
        lay = self.lay
        x = np.zeros(lay.n_var)
        st, l2, u = np.asarray(sol.states), np.asarray(sol.leg2_states), np.asarray(sol.controls)
        for nd in range(lay.n + 1):
            for q in range(6):
                x[lay.z1(nd, q)] = st[nd, q]
        for nd in range(lay.n_ds + 1):
            x[lay.z2(nd, 0)], x[lay.z2(nd, 1)] = l2[nd, 0], l2[nd, 1]
        for j in range(lay.n):
            x[lay.u1(j)] = u[j, 0]
        for j in range(lay.n_ds):
            x[lay.u2(j)] = u[j, 1]
        x[lay.tds] = sol.T_DS
        p = sol.params
        case = Case("", "", p["speed"], p["step_length"], p["k"], p["c"], p["alpha"])
        return self.fill_slacks(x, case)

    def var_bounds(self, case: Case) -> Tuple[np.ndarray, np.ndarray]:
        """Physical variable bounds of ``case`` (a subclass's NLP has its own)."""
        return bounds(self.lay, case.step, case.speed)

    def evaluate(self, x_phys: np.ndarray, case: Case) -> Dict[str, float]:
        """Scaled max violation (rows and bounds), J from the slacks and from the trajectory."""
        vs = self.scale_vec(case)
        xs = x_phys / vs
        pv = self.pvec(case)
        gv = np.array(self.g_fn(xs, pv)).ravel()
        viol_eq = float(np.max(np.abs(gv[: self.n_eq]))) if self.n_eq else 0.0
        viol_in = float(max(0.0, np.max(gv[self.n_eq:])))
        lo, hi = bounds(self.lay, case.step, case.speed)
        viol_b = float(max(0.0, np.max((lo - x_phys) / vs), np.max((x_phys - hi) / vs)))
        j0 = scales(case.k, case.alpha, case.speed, case.step)["obj"]
        f = float(self.f_fn(xs, pv))
        jw, jf = (float(v) for v in self.parts_fn(xs, pv))
        a = case.alpha
        j_traj = (1.0 - a) * jw + a * jf if a > 0 else jw
        return dict(viol=max(viol_eq, viol_in, viol_b), viol_eq=viol_eq, viol_ineq=viol_in,
                    viol_bounds=viol_b, J_obj=f * j0, J=j_traj, J_w=jw, J_f=jf)

    def solver(self, variant: str, opts: dict):
        """The IPOPT solver of one option set (built once per structure and variant)."""
        if variant not in self.solvers:
            t0 = time.perf_counter()
            name = "ipopt_" + "_".join(w for w in re.split(r"[^A-Za-z0-9]+", variant) if w)
            self.solvers[variant] = ca.nlpsol(name, "ipopt", self.nlp,
                                              {**self.base_opts, **opts})
            self.solver_build_times[variant] = time.perf_counter() - t0
        return self.solvers[variant]

    def solve(self, x0_phys: np.ndarray, case: Case, variant: str = "adaptive",
              opts: Optional[dict] = None, lam: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> dict:
        """One IPOPT solve; ``lam`` = (lam_g, lam_x) of an earlier solve (scaled NLP) for a
        multiplier warm start."""
        solver = self.solver(variant, opts if opts is not None else VARIANT_OPTS[variant])
        vs = self.scale_vec(case)
        lo, hi = self.var_bounds(case)
        kw = dict(x0=x0_phys / vs, p=self.pvec(case), lbx=lo / vs, ubx=hi / vs,
                  lbg=self.lbg, ubg=self.ubg)
        if lam is not None:
            kw["lam_g0"], kw["lam_x0"] = lam
        t0 = time.perf_counter()
        res = solver(**kw)
        t_call = time.perf_counter() - t0
        st = solver.stats()
        x = np.array(res["x"]).ravel() * vs
        t_eval = sum(v for kk, v in st.items() if kk.startswith("t_wall_nlp_"))
        its = st.get("iterations") or {}
        last = lambda key: float(its[key][-1]) if its.get(key) else float("nan")  # noqa: E731
        return dict(x=x, lam=(np.array(res["lam_g"]).ravel(), np.array(res["lam_x"]).ravel()),
                    inf_pr=last("inf_pr"), inf_du=last("inf_du"),
                    status=st["return_status"], iters=st["iter_count"], t_eval=t_eval,
                    t_wall=st.get("t_wall_total", float("nan")), t_call=t_call,
                    success=bool(st["success"]))

# ----- IPOPT's variants -----
# Every variant: MUMPS, exact Hessian, tol 1e-8 (IPOPT's defaults otherwise, so
# acceptable termination on). Cold (from the default guess): the adaptive and the
# monotone μ. Warm (the case with k × 1.01, from the solver's own cold solution of the
# case): each μ strategy from its own cold solve, primal only (the cold options), or
# with that solve's multipliers (lam_g, lam_x) and IPOPT's warm-start options, the
# pushes and fractions and μ_init set to each of WARM_PUSHES. The fastest converged
# variant per case is "IPOPT at its best".
MU = ("adaptive", "monotone")
WARM_PUSHES = (1e-6, 1e-9)


def warm_mult_opts(push: float) -> dict:
    return {"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": push,
            "ipopt.warm_start_bound_frac": push, "ipopt.warm_start_slack_bound_push": push,
            "ipopt.warm_start_slack_bound_frac": push, "ipopt.warm_start_mult_bound_push": push,
            "ipopt.mu_init": push}


VARIANT_OPTS: Dict[str, dict] = {}
COLD_VARIANTS: List[str] = list(MU)
WARM_VARIANTS: List[str] = []


def set_variants(pushes) -> None:
    """The option set of every variant; a warm "MU-primal" variant uses MU's."""
    VARIANT_OPTS.clear()
    WARM_VARIANTS.clear()
    for mu in MU:
        VARIANT_OPTS[mu] = {"ipopt.mu_strategy": mu}
        WARM_VARIANTS.append(mu + "-primal")
        for push in pushes:
            name = f"{mu}-mult{push:g}"
            VARIANT_OPTS[name] = {"ipopt.mu_strategy": mu, **warm_mult_opts(push)}
            WARM_VARIANTS.append(name)


def warm_solver_variant(v: str) -> str:
    mu, how = v.split("-", 1)
    return mu if how == "primal" else v


def ipopt_options(max_wall: float, extra: Optional[dict] = None) -> dict:
    """Every IPOPT solve's options: MUMPS, exact Hessian, tol 1e-8, quiet, timed."""
    return {"ipopt.tol": 1e-8, "ipopt.print_level": 0, "print_time": False,
            "record_time": True, "ipopt.sb": "yes",
            "ipopt.linear_solver": "mumps", "ipopt.max_wall_time": max_wall,
            **(extra or {})}


class Ipopt:
    def __init__(self, n_ds: int, n_ss: int, max_wall: float, extra: Optional[dict] = None):
        self.n_ds, self.n_ss = n_ds, n_ss
        self.opts = ipopt_options(max_wall, extra)
        self.structs: Dict[bool, Structure] = {}

    def get(self, alpha: float) -> Structure:
        key = alpha < 1.0
        if key not in self.structs:
            self.structs[key] = Structure(self.n_ds, self.n_ss, key, self.opts)
            s = self.structs[key]
            print(f"# built CasADi NLP (slacks={key}): {s.lay.n_var} variables, {s.n_g} rows "
                  f"({s.n_eq} equalities), graph building {s.build_time:.2f} s", flush=True)
        return self.structs[key]


def versions() -> Dict[str, str]:
    """CasADi's version and those of the IPOPT and MUMPS libraries its wheel bundles."""
    import glob
    import re
    d = os.path.dirname(ca.__file__)
    out = {"casadi": ca.__version__, "ipopt": "?", "mumps": "?"}
    for f in glob.glob(os.path.join(d, "libipopt.so.*.*.*")) + glob.glob(os.path.join(d, "libipopt.*.dylib")):
        m = re.search(r"(\d+\.\d+\.\d+)", os.path.basename(f))
        if m:
            out["ipopt"] = m.group(1)
    for f in glob.glob(os.path.join(d, "libcoinmumps.so*")):
        try:
            data = open(f, "rb").read()
        except OSError:
            continue
        m = re.search(rb"\x00(5\.\d+\.\d+)\x00", data)
        if m:
            out["mumps"] = m.group(1).decode()
            break
    return out


def rel_gap(a: float, b: float) -> float:
    return (a - b) / max(abs(b), 1e-300)


def winner(ad_ok: bool, ad_j: float, ip_ok: bool, ip_j: float) -> str:
    if ad_ok and ip_ok:
        g = rel_gap(ip_j, ad_j)
        return "tie" if abs(g) <= TIE_REL else ("adsm" if ad_j < ip_j else "ipopt")
    return "adsm" if ad_ok else ("ipopt" if ip_ok else "none")


# ----- adsm in a fresh process (the CLI) -----
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def adsm_fresh(binary: str, case: Case, n_ds: int, n_ss: int, method: str, tmpdir: str) -> dict:
    """``adsm solve`` as a subprocess: its first solve in a new process (no symbolic
    analysis kept), the solve time it reports (info.times.total) and the process's wall."""
    import json
    import subprocess
    out = os.path.join(tmpdir, "fresh.json")
    cmd = [binary, "solve", "--speed", repr(case.speed), "--step-length", repr(case.step),
           "--k", repr(case.k), "--c", repr(case.c), "--alpha", repr(case.alpha),
           "--n-ds", str(n_ds), "--n-ss", str(n_ss), "--method", method, "--out", out]
    t0 = time.perf_counter()
    cp = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t_proc = time.perf_counter() - t0
    if cp.returncode not in (0, 2) or not os.path.exists(out):
        raise RuntimeError(f"{' '.join(cmd)}: exit {cp.returncode}\n{cp.stderr}")
    with open(out) as fh:
        sol = json.load(fh)
    os.remove(out)
    info = sol["info"]
    return dict(t=float(info["times"]["total"]), t_proc=t_proc, J=float(sol["j"]),
                iters=int(info["iterations"]), status=str(sol["status"]))


# ----- the timed comparison -----
def run_compare(args) -> int:
    """The timed comparison, in a scratch directory (the fresh-process solves' output)
    that is removed when it ends, also on an error."""
    import tempfile
    with tempfile.TemporaryDirectory(prefix="adsm-fresh-") as tmpdir:
        return _run_compare(args, tmpdir)


def _run_compare(args, tmpdir: str) -> int:
    pushes = [float(x) for x in args.warm_push.split(",") if x.strip()]
    set_variants(pushes)
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    cases = {"table1": table1_cases(), "fig4": fig4_cases(),
             "all": table1_cases() + fig4_cases()}[args.cases]
    if args.limit is not None:
        cases = cases[: args.limit]
    ip = Ipopt(args.n_ds, args.n_ss, args.max_wall)
    for a in sorted({c.alpha < 1.0 for c in cases}, reverse=True):
        st = ip.get(0.0 if a else 1.0)
        for v in VARIANT_OPTS:
            st.solver(v, VARIANT_OPTS[v])
    binary = args.adsm_bin
    fresh = "cold" in modes and not args.no_fresh
    if fresh and not os.path.exists(binary):
        print(f"# {binary} not found (cargo build --release -p adsm-cli): no fresh-process column",
              file=sys.stderr)
        fresh = False
    ver = versions()
    print(f"# adsm {adsm.__version__}, casadi {ver['casadi']}, IPOPT {ver['ipopt']}, MUMPS "
          f"{ver['mumps']}; mesh ({args.n_ds}, {args.n_ss}); {len(cases)} cases, modes {modes}, "
          f"{args.rounds} rounds, adsm method {args.method}; IPOPT variants cold {COLD_VARIANTS}, "
          f"warm {WARM_VARIANTS}", flush=True)
    # runs[(mode, case)] -> {"adsm": [...], "fresh": [...], variant: [...]}, one entry per round
    runs: Dict[Tuple[str, str], Dict[str, list]] = {}
    meta: Dict[Tuple[str, str], Tuple[Case, Case]] = {}

    def put(mode, case, key, val):
        runs.setdefault((mode, case.name), {}).setdefault(key, []).append(val)

    for rnd in range(args.rounds):
        print(f"\n## round {rnd + 1} of {args.rounds}", flush=True)
        for ci, case in enumerate(cases):
            st = ip.get(case.alpha)
            wcase = Case(case.name + " k+1%", case.chain, case.speed, case.step,
                         case.k * 1.01, case.c, case.alpha)
            meta[("cold", case.name)] = (case, case)
            meta[("warm", case.name)] = (case, wcase)

            def adsm_block():
                t0 = time.perf_counter()
                sol = adsm.solve(speed=case.speed, step_length=case.step, k=case.k, c=case.c,
                                 alpha=case.alpha, n_ds=args.n_ds, n_ss=args.n_ss,
                                 max_time=args.max_wall, method=args.method)
                t = time.perf_counter() - t0
                ev = st.evaluate(st.from_adsm(sol), case)
                put("cold", case, "adsm", dict(t=t, sol=sol, ev=ev))
                if fresh:
                    put("cold", case, "fresh", adsm_fresh(binary, case, args.n_ds, args.n_ss,
                                                          args.method, tmpdir))
                if "warm" in modes:
                    t0 = time.perf_counter()
                    w = adsm.solve(speed=wcase.speed, step_length=wcase.step, k=wcase.k,
                                   c=wcase.c, alpha=wcase.alpha, n_ds=args.n_ds, n_ss=args.n_ss,
                                   init=sol, max_time=args.max_wall, method=args.method)
                    t = time.perf_counter() - t0
                    put("warm", case, "adsm", dict(t=t, sol=w, ev=st.evaluate(st.from_adsm(w), wcase)))

            def ipopt_block():
                colds = {}
                for v in COLD_VARIANTS:
                    r = st.solve(st.default_guess(case), case, v)
                    r["ev"] = st.evaluate(r["x"], case)
                    colds[v] = r
                    put("cold", case, v, r)
                if "warm" in modes:
                    for v in WARM_VARIANTS:
                        mu, how = v.split("-", 1)
                        c0 = colds[mu]
                        x0 = st.warm_guess(c0["x"], wcase)
                        r = st.solve(x0, wcase, warm_solver_variant(v),
                                     lam=None if how == "primal" else c0["lam"])
                        r["ev"] = st.evaluate(r["x"], wcase)
                        put("warm", case, v, r)

            blocks = [adsm_block, ipopt_block]
            if (rnd + ci) % 2:
                blocks.reverse()
            for b in blocks:
                b()
            for mode in modes:
                rr = runs[(mode, case.name)]
                a = rr["adsm"][-1]
                vs = COLD_VARIANTS if mode == "cold" else WARM_VARIANTS
                ts = " ".join(f"{v} {rr[v][-1]['t_wall']:.3f}/{rr[v][-1]['iters']}" for v in vs)
                fr = f" fresh {rr['fresh'][-1]['t']:.3f}" if mode == "cold" and fresh else ""
                print(f"{mode:4} {case.name:16} adsm {a['t']:.3f}/{a['sol'].iterations}{fr} "
                      f"J {a['sol'].J:.8g} | IPOPT {ts}", flush=True)
        if args.out:
            write_csv(args.out, aggregate(runs, meta, modes, cases, fresh))
    rows = aggregate(runs, meta, modes, cases, fresh)
    if args.out:
        write_csv(args.out, rows)
    print_summary(rows, modes)
    return 0


def ok_ipopt(r: dict) -> bool:
    return r["success"] and r["ev"]["viol"] <= FEAS_TOL


def aggregate(runs, meta, modes, cases, fresh) -> List[dict]:
    """One row per (mode, case): each solver's best time over the rounds; IPOPT at its
    best is its fastest converged variant."""
    rows = []
    for mode in modes:
        for case in cases:
            rr = runs.get((mode, case.name))
            if not rr or "adsm" not in rr:
                continue
            base, c = meta[(mode, case.name)]
            a0 = rr["adsm"][0]
            sol, ev_a = a0["sol"], a0["ev"]
            ad_ok = sol.converged and ev_a["viol"] <= FEAS_TOL
            t_ad = min(x["t"] for x in rr["adsm"])
            row = dict(mode=mode, case=c.name, chain=c.chain, speed=c.speed, k=c.k, c=c.c,
                       alpha=c.alpha, start="warm" if mode == "warm" else "cold",
                       rounds=len(rr["adsm"]), J_adsm=sol.J, iter_adsm=sol.iterations,
                       status_adsm=sol.status, solved_by_adsm=sol.info.get("solved_by", ""),
                       t_adsm=t_ad, t_adsm_rounds=";".join(f"{x['t']:.4f}" for x in rr["adsm"]),
                       adsm_J_same_all_rounds=all(x["sol"].J == sol.J for x in rr["adsm"]),
                       viol_adsm=ev_a["viol"], validation_rel_gap=rel_gap(ev_a["J"], sol.J))
            if mode == "cold" and fresh and "fresh" in rr:
                fr = rr["fresh"]
                row.update(t_adsm_fresh=min(x["t"] for x in fr),
                           t_adsm_fresh_process=min(x["t_proc"] for x in fr),
                           J_adsm_fresh=fr[0]["J"], iter_adsm_fresh=fr[0]["iters"],
                           status_adsm_fresh=fr[0]["status"])
            variants = COLD_VARIANTS if mode == "cold" else WARM_VARIANTS
            best_v, best_t, min_j = None, math.inf, math.inf
            for v in variants:
                rs = rr[v]
                r0 = rs[0]
                t = min(x["t_wall"] for x in rs)
                ok = ok_ipopt(r0)
                row.update({f"t_ipopt_{v}": t, f"iter_ipopt_{v}": r0["iters"],
                            f"J_ipopt_{v}": r0["ev"]["J"], f"status_ipopt_{v}": r0["status"],
                            f"ok_ipopt_{v}": ok})
                if ok and t < best_t:
                    best_v, best_t = v, t
                if ok:
                    min_j = min(min_j, r0["ev"]["J"])
            if best_v is None:  # none converged: the fastest, for the record
                best_v = min(variants, key=lambda v: min(x["t_wall"] for x in rr[v]))
                best_t = row[f"t_ipopt_{best_v}"]
            rb = rr[best_v][0]
            ip_ok = ok_ipopt(rb)
            row.update(ipopt_best=best_v, t_ipopt=best_t, iter_ipopt=rb["iters"],
                       J_ipopt=rb["ev"]["J"], status_ipopt=rb["status"], viol_ipopt=rb["ev"]["viol"],
                       rel_gap=rel_gap(rb["ev"]["J"], sol.J), ratio=best_t / t_ad,
                       winner=winner(ad_ok, sol.J, ip_ok, rb["ev"]["J"]),
                       J_ipopt_min=min_j,
                       winner_min=winner(ad_ok, sol.J, math.isfinite(min_j), min_j))
            if "t_adsm_fresh" in row:
                row["ratio_fresh"] = best_t / row["t_adsm_fresh"]
                row["ratio_fresh_process"] = best_t / row["t_adsm_fresh_process"]
            for v in variants:
                row[f"ratio_{v}"] = row[f"t_ipopt_{v}"] / t_ad
            rows.append(row)
    return rows


def print_summary(rows: List[dict], modes: List[str]) -> None:
    print("\n## summary (ratio = IPOPT time / adsm time, each solver's best over the rounds; "
          "IPOPT its faster converged variant)")
    for mode in modes:
        rs = [r for r in rows if r["mode"] == mode]
        if not rs:
            continue
        med = lambda key: statistics.median([r[key] for r in rs if key in r])  # noqa: E731
        wins = {w: sum(r["winner"] == w for r in rs) for w in ("adsm", "ipopt", "tie", "none")}
        wmin = sum(r["winner_min"] in ("adsm", "tie") for r in rs)
        conv_a = sum(r["status_adsm"] in ("Converged", "Acceptable") for r in rs)
        conv_i = sum(r["status_ipopt"].startswith("Solve") for r in rs)
        line = (f"{mode}: {len(rs)} cases; median t_adsm {med('t_adsm'):.4f} s, IPOPT at its best "
                f"{med('t_ipopt'):.4f} s; median ratio {med('ratio'):.2f}")
        if mode == "cold" and any("ratio_fresh" in r for r in rs):
            line += (f" (adsm in a fresh process {med('ratio_fresh'):.2f}: median {med('t_adsm_fresh'):.4f} s"
                     f", whole process {med('t_adsm_fresh_process'):.4f} s)")
        vs = COLD_VARIANTS if mode == "cold" else WARM_VARIANTS
        line += "; per IPOPT variant " + ", ".join(f"{v} {med('ratio_' + v):.2f}" for v in vs)
        line += ("; fastest variant: " + ", ".join(f"{v} {sum(r['ipopt_best'] == v for r in rs)}" for v in vs))
        line += (f"; converged adsm {conv_a}, IPOPT (best variant) {conv_i}; lower J against the "
                 f"fastest variant: adsm {wins['adsm']}, IPOPT {wins['ipopt']}, tie {wins['tie']}, "
                 f"none {wins['none']} (adsm equal or lower {wins['adsm'] + wins['tie']}/{len(rs)}; "
                 f"against the lowest J of any converged variant {wmin}/{len(rs)}); median adsm "
                 f"iterations {med('iter_adsm'):g}; max adsm viol in CasADi "
                 f"{max(r['viol_adsm'] for r in rs):.1e}")
        print(line)


# ----- the optima table (tests/data/ipopt_optima.csv) -----
def optima_cases() -> List[Case]:
    return fig4_cases() + [c for c in table1_cases() if c.chain == "alpha" and c.alpha >= 1e-4]


def run_optima(args) -> int:
    """IPOPT at tol 1e-10 (the acceptable-iterates heuristic off, the original bounds
    unrelaxed), both μ strategies, from the default guess and from adsm's own solution;
    the lowest converged, feasible J. Where no solve converges at a tolerance, the next
    looser one of ``--optima-tol`` is tried."""
    import datetime
    tols = [float(t) for t in args.optima_tol.split(",") if t.strip()]
    ips: Dict[float, Ipopt] = {}

    def tight(tol: float) -> Ipopt:
        if tol not in ips:
            ips[tol] = Ipopt(args.n_ds, args.n_ss, args.max_wall, {
                "ipopt.tol": tol, "ipopt.acceptable_iter": 0,
                "ipopt.acceptable_tol": max(args.optima_acceptable_tol, tol),
                "ipopt.bound_relax_factor": 0.0, "ipopt.max_iter": 3000})
        return ips[tol]

    ver = versions()
    out_rows = []
    for case in optima_cases():
        sol = adsm.solve(speed=case.speed, step_length=case.step, k=case.k, c=case.c,
                         alpha=case.alpha, n_ds=args.n_ds, n_ss=args.n_ss, method=args.method)
        best = None
        for tol in tols:
            st = tight(tol).get(case.alpha)
            starts = {"default": st.default_guess(case), "adsm": st.from_adsm(sol)}
            for sname, x0 in starts.items():
                for mu in MU:
                    r = st.solve(x0, case, mu, {"ipopt.mu_strategy": mu})
                    ev = st.evaluate(r["x"], case)
                    ok = (r["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
                          and ev["viol"] <= args.optima_feas)
                    print(f"{case.name:16} tol {tol:g} start {sname:7} {mu:8} {r['status']:26} "
                          f"it {r['iters']:4d} J {ev['J']:.12g} viol {ev['viol']:.1e} inf_pr "
                          f"{r['inf_pr']:.1e} inf_du {r['inf_du']:.1e} (adsm {sol.J:.12g})", flush=True)
                    if ok and (best is None or ev["J"] < best["J"]):
                        best = dict(J=ev["J"], start=sname, mu=mu, iters=r["iters"], viol=ev["viol"],
                                    status=r["status"], inf_pr=r["inf_pr"], inf_du=r["inf_du"], tol=tol)
            if best is not None:
                break
        if best is None:
            print(f"# {case.name}: no converged IPOPT solve, left out", file=sys.stderr)
            continue
        out_rows.append((case, best, sol))
    cmd = "python benches/compare_ipopt.py " + " ".join(sys.argv[1:])
    hdr = [
        "# IPOPT's optimal J on the default mesh, for tests/ipopt_optima.rs.",
        f"# Produced by: {cmd}",
        f"# Date: {datetime.date.today().isoformat()}; CasADi {ver['casadi']}, IPOPT {ver['ipopt']}, "
        f"linear solver MUMPS {ver['mumps']}, exact Hessian.",
        f"# NLP: benches/compare_ipopt.py's CasADi copy of the transcription, mesh "
        f"({args.n_ds}, {args.n_ss}).",
        f"# IPOPT options: tol {tols[0]:g} (where no solve converged there, the next of "
        f"{', '.join(f'{t:g}' for t in tols[1:])}: column tol), acceptable_iter 0 (the "
        "acceptable-iterates heuristic off),",
        f"# acceptable_tol max({args.optima_acceptable_tol:g}, tol),",
        "# bound_relax_factor 0 (the original bounds, unrelaxed), max_iter 3000, mu_strategy "
        "adaptive and monotone, otherwise IPOPT's defaults.",
        "# Starts: the default guess (guess.rs default_guess) and adsm's own solution (adsm "
        f"{adsm.__version__}, default settings, method {args.method}, primal only);",
        "# per case the lowest J of the four solves (2 starts x 2 mu strategies) that ended "
        "Solve_Succeeded, or Solved_To_Acceptable_Level",
        f"# (IPOPT's error <= acceptable_tol, no progress to tol), with scaled violation "
        f"<= {args.optima_feas:g} in the NLP. J = (1 - alpha) J_w + alpha J_f, from the trajectory.",
        "# Columns: start, mu_strategy, status, iterations and last inf_pr / inf_du of the kept "
        "solve; J_adsm is adsm's J when",
        "# the table was made (for the record; the test solves again).",
    ]
    tmp = args.optima + ".tmp"
    with open(tmp, "w", newline="") as fh:
        fh.write("\n".join(hdr) + "\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["case", "speed", "step_length", "k", "c", "alpha", "J_ipopt", "start",
                    "tol", "mu_strategy", "status", "iter_ipopt", "inf_pr", "inf_du", "J_adsm"])
        for case, b, sol in out_rows:
            w.writerow([case.name, repr(case.speed), repr(case.step), repr(case.k), repr(case.c),
                        repr(case.alpha), repr(b["J"]), b["start"], f"{b['tol']:g}", b["mu"],
                        b["status"], b["iters"],
                        f"{b['inf_pr']:.2e}", f"{b['inf_du']:.2e}", repr(sol.J)])
    os.replace(tmp, args.optima)
    print(f"wrote {args.optima}: {len(out_rows)} cases")
    for case, b, sol in out_rows:
        g = rel_gap(sol.J, b["J"])
        print(f"{case.name:16} J_ipopt {b['J']:.12g} ({b['start']}, {b['mu']}) J_adsm {sol.J:.12g} "
              f"rel {g:+.2e} {'ok' if g <= 1e-6 else 'ABOVE'}")
    return 0


def run_family_speed(args: argparse.Namespace) -> int:
    """The model family's cold speed part (compare_ipopt_models.py, which builds each
    model's NLP in CasADi), with this script's rounds, mesh, limit and output."""
    cmd = [sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                        "compare_ipopt_models.py"),
           "--part", "speed", "--rounds", str(args.rounds), "--n-ds", str(args.n_ds),
           "--n-ss", str(args.n_ss), "--max-wall", str(args.max_wall)]
    if args.model != "family":
        cmd += ["--only", args.model]
    if args.out:
        cmd += ["--out", args.out]
    return subprocess.call(cmd)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", choices=["table1", "fig4", "all"], default="all")
    ap.add_argument("--modes", default="cold,warm")
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds, the two solvers' order alternating; each one's best time is kept")
    ap.add_argument("--limit", type=int, default=None, help="first N cases only")
    ap.add_argument("--out", default=None, help="CSV of the per-case results")
    ap.add_argument("--n-ds", type=int, default=N_DS)
    ap.add_argument("--n-ss", type=int, default=N_SS)
    ap.add_argument("--max-wall", type=float, default=300.0, help="per-solve limit (s), both solvers")
    ap.add_argument("--method", choices=["sqp", "interior-point"], default="interior-point",
                    help="adsm's NLP solver (adsm.solve's method)")
    ap.add_argument("--warm-push", default=",".join(f"{p:g}" for p in WARM_PUSHES),
                    help="IPOPT's warm_start_*_push / _frac and mu_init of the multiplier warm "
                         "starts, one variant per value (comma-separated)")
    ap.add_argument("--adsm-bin", default=os.path.join(REPO, "target", "release", "adsm"),
                    help="the CLI for the fresh-process column")
    ap.add_argument("--no-fresh", action="store_true", help="no fresh-process column")
    ap.add_argument("--optima", default=None, metavar="CSV",
                    help="instead: write IPOPT's tight optima (tests/data/ipopt_optima.csv)")
    ap.add_argument("--optima-tol", default="1e-10,1e-9,1e-8",
                    help="IPOPT's tol for the optima, then the looser ones where none converges")
    ap.add_argument("--optima-acceptable-tol", type=float, default=1e-9)
    ap.add_argument("--optima-feas", type=float, default=1e-8)
    ap.add_argument("--model", default="adsm",
                    choices=["adsm", "kelvin-voigt", "minimal-biped", "slip", "family"],
                    help="another model of the family (or all of them, 'family'): its cold "
                         "speed comparison by compare_ipopt_models.py --part speed")
    args = ap.parse_args()
    if args.model != "adsm":
        return run_family_speed(args)
    if any(m.strip() not in ("cold", "warm") for m in args.modes.split(",") if m.strip()):
        ap.error("--modes: cold, warm")
    if args.optima:
        return run_optima(args)
    return run_compare(args)


def write_csv(path: str, rows: List[dict]) -> None:
    if not rows:
        return
    keys: List[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())

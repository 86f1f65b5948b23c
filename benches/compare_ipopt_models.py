#!/usr/bin/env python3
"""adsm's model family against CasADi + IPOPT on the same transcription.

For each model of docs/formulation.md §8 (kelvin-voigt with the contact rate fixed or
free, minimal-biped, slip with k and L0 fixed or free; the ADSM as the reference) this
builds, in CasADi, the NLP that adsm's generic path transcribes
(``transcription/generic.rs``, ``element_list.rs``, ``problem.rs``'s ``new_generic``):

- variables in adsm's layout (``Layout::with_shape``): per node the CoM (x, y, ẋ, ẏ)
  and leg 1's variables, leg 2's variables at the DS nodes, each leg's controls per
  interval, T_DS, the free model parameters, the power slacks (P⁺, P⁻) of leg 1 at the
  2N + 1 nodes and midpoints and of leg 2 at the 2N_DS + 1 points of double support
  (where the model does work and alpha < 1);
- rows in adsm's order: trapezoidal defects of the CoM and of the legs' state variables
  per interval, periodicity (the model's CoM components, x shifted by the step; leg 1's
  variables at N = leg 2's at 0), the power definitions P − P⁺ + P⁻ = 0 at nodes and
  Hermite midpoints (algebraic variables by their mean), the model's boundary
  equalities, L ≤ Lmax at every stance node once, −F ≤ 0 where the model imposes it,
  the model's boundary inequalities;
- the objective ((1 − alpha)·J_w + alpha·J_f)/J0: J_w by Simpson's rule over the
  slacks, J_f = sqrt(Σ w_i·D2_i² + ε) (ε = 1) from the second divided differences of
  one leg's force through a stance;
- adsm's bounds (y in [0.3, 1]·Lmax, the model's variable bounds and fixed contact
  values, 0.005 ≤ T_DS ≤ 0.9·T, a free k in [1e3, 2e5], a free L0 in [0.5, Lmax],
  slacks ≥ 0) and adsm's scaling of variables, rows and objective (§5.6, with the
  double-support control factor 1); IPOPT's own gradient-based scaling stays on top.

The model's equations are written once below, each mirroring its file in
``crates/adsm-core/src/model/``. The ADSM written the same way is checked against
``compare_ipopt.py``'s independent ADSM NLP (``--check``: objective and rows equal at
random points), which validates the generic builder.

adsm solves by ``examples/solve_model.rs`` (a fresh process per solve; it prints the
solve's wall time and writes the solution as JSON). Every adsm solution is evaluated
in the CasADi NLP (max scaled violation of rows and bounds; J recomputed).

Two parts:

``--part agreement``: at each case, IPOPT (tol 1e-8, otherwise as compare_ipopt.py)
with both μ strategies from the default guess and from adsm's solution (primal), the
lowest J of the solves that converged (Solve_Succeeded or Solved_To_Acceptable_Level,
scaled violation ≤ 1e-6) against adsm's J, T_DS, peak vGRF and number of peaks.

``--part speed``: each model's Fig. 4-like case cold, ``--rounds`` rounds with the two
solvers' order alternating, each one's best time: adsm's solve wall time in a fresh
process (and of a second solve in the same process), IPOPT at its best (its faster
converged μ strategy, ``t_wall_total``).

    /tmp/ipopt-venv/bin/python benches/compare_ipopt_models.py --check
    /tmp/ipopt-venv/bin/python benches/compare_ipopt_models.py --part agreement,speed \\
        --out docs/benchmarks/models.csv
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_ipopt as ci  # noqa: E402  (sets the BLAS threads before CasADi loads)
from compare_ipopt import (  # noqa: E402
    B_NEG, B_POS, FEAS_TOL, GRAV, JF_EPS, LMAX, MASS, MU, N_DS, N_SS, REPO,
    default_guess_samples, hermite_mid, ipopt_options, rel_gap, scales, versions, write_csv,
)

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

WEIGHT = MASS * GRAV
COM_NAMES = ("x", "y", "xdot", "ydot")
FREE_K_RANGE = (1e3, 2e5)  # walking.rs FREE_K_RANGE
PEAK_PROMINENCE = 0.02  # solution.rs
AGREE_REL = 1e-6
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


# ----- the models (crates/adsm-core/src/model/*.rs), generic over float / SX -----
@dataclass
class LegVar:
    """walking.rs LegVar: scale, bounds, State (a defect) or algebraic, contact values."""
    name: str
    scale: object
    lo: float
    hi: float
    state: bool
    at_touchdown: Optional[float] = None
    at_toe_off: Optional[float] = None


@dataclass
class Boundary:
    """walking.rs BoundaryRow: id, leg (1 touchdown at node 0, 2 toe-off at N_DS)."""
    id: int
    leg: int
    equality: bool
    scale: float


class LegAt:
    """walking.rs LegAt: the CoM, the foot, the leg's variables."""

    def __init__(self, com, foot, vars_):
        self.com, self.foot, self.vars = com, foot, vars_

    def length(self):
        dx = self.com[0] - self.foot
        return ca.sqrt(dx * dx + self.com[1] * self.com[1])

    def length_rate(self):
        dx = self.com[0] - self.foot
        return (dx * self.com[2] + self.com[1] * self.com[3]) / self.length()


def spring_vars(msc, at_rest, rate_at_rest) -> List[LegVar]:
    """adsm.rs spring_vars: (s, ṡ) scaled by M·g/k and 5·(M·g/k)/T."""
    fix = lambda b: 0.0 if b else None  # noqa: E731
    return [LegVar("s", msc["s_static"], -0.5 * LMAX, 0.0, True, fix(at_rest[0]), fix(at_rest[1])),
            LegVar("sdot", 5.0 * msc["s_static"] / msc["step_time"], -math.inf, math.inf, True,
                   fix(rate_at_rest[0]), fix(rate_at_rest[1]))]


def spring_control(msc) -> List[LegVar]:
    """adsm.rs spring_control: s̈ scaled by 25·(M·g/k)/T²."""
    return [LegVar("sddot", 25.0 * msc["s_static"] / msc["step_time"] ** 2, -math.inf, math.inf, True)]


class Model:
    """walking.rs WalkingModel's defaults."""
    key = name = ""
    has_power = True
    periodic_com = (True, True, True, True)
    force_row = True
    free: Tuple[str, ...] = ()
    uses_k, uses_c = True, True

    def boundary_rows(self, msc) -> List[Boundary]:
        return []

    def theta_kc(self, k, c):
        return k, c

    def guess_leg_vars(self, s, sd, force):
        return [s, sd]

    def guess_controls(self, u):
        return [u]

    def boundary(self, bid, th, leg: LegAt):
        return 0.0


class Adsm(Model):
    """adsm.rs (here only to check this builder against compare_ipopt.py's ADSM NLP)."""
    key = name = "adsm"

    def leg_vars(self, msc):
        return spring_vars(msc, (True, True), (True, True))

    def controls(self, msc):
        return spring_control(msc)

    def force(self, th, leg):
        s, sd = leg.vars
        return -s * (th["k"] - th["c"] * sd)

    def leg_rates(self, th, leg, u):
        return [leg.vars[1], u[0]]

    def actuator_rate(self, th, leg):
        return leg.length_rate() - leg.vars[1]


class KelvinVoigt(Model):
    """kelvin_voigt.rs: F = −(k·s + c·ṡ); s1(0) = 0 (and ṡ1(0) = 0 unless the contact
    rate is free, then −F1(0) ≤ 0); toe-off F2(T_DS) = 0 with s2(T_DS) free."""
    name = "kelvin-voigt"

    def __init__(self, contact_rate_free: bool):
        self.free_rate = contact_rate_free
        self.key = "kelvin-voigt-free" if contact_rate_free else "kelvin-voigt"

    def leg_vars(self, msc):
        return spring_vars(msc, (True, False), (not self.free_rate, False))

    def controls(self, msc):
        return spring_control(msc)

    def boundary_rows(self, msc):
        rows = [Boundary(0, 2, True, WEIGHT)]
        if self.free_rate:
            rows.append(Boundary(1, 1, False, WEIGHT))
        return rows

    def force(self, th, leg):
        return -(leg.vars[0] * th["k"] + leg.vars[1] * th["c"])

    def leg_rates(self, th, leg, u):
        return [leg.vars[1], u[0]]

    def actuator_rate(self, th, leg):
        return leg.length_rate() - leg.vars[1]

    def boundary(self, bid, th, leg):
        f = self.force(th, leg)
        return f if bid == 0 else -f


class MinimalBiped(Model):
    """minimal_biped.rs: node-valued forces F ≥ 0 (algebraic, linear between nodes),
    F1(0) = F2(T_DS) = 0, P = F·L̇, no k or c, no force rows."""
    key = name = "minimal-biped"
    force_row = False
    uses_k, uses_c = False, False

    def leg_vars(self, msc):
        return [LegVar("F", WEIGHT, 0.0, math.inf, False, 0.0, 0.0)]

    def controls(self, msc):
        return []

    def theta_kc(self, k, c):
        return 0.0, 0.0

    def guess_leg_vars(self, s, sd, force):
        return [force]

    def guess_controls(self, u):
        return []

    def force(self, th, leg):
        return leg.vars[0]

    def leg_rates(self, th, leg, u):
        return []

    def actuator_rate(self, th, leg):
        return leg.length_rate()


class Slip(Model):
    """slip.rs: F = k·(L0 − L); L1(0) = L0 and L2(T_DS) = L0 (scale 0.1 m); periodic x,
    y, ẏ; no work, J = alpha·J_f; k and/or L0 optionally free."""
    name = "slip"
    has_power = False
    periodic_com = (True, True, False, True)
    uses_c = False

    def __init__(self, free: Tuple[str, ...] = ()):
        self.free = tuple(free)
        self.key = "slip-free-" + "-".join(free) if free else "slip"

    def leg_vars(self, msc):
        return []

    def controls(self, msc):
        return []

    def boundary_rows(self, msc):
        return [Boundary(0, 1, True, 0.1), Boundary(1, 2, True, 0.1)]

    def theta_kc(self, k, c):
        return k, 0.0

    def guess_leg_vars(self, s, sd, force):
        return []

    def guess_controls(self, u):
        return []

    def force(self, th, leg):
        return (-leg.length() + th["l0"]) * th["k"]

    def leg_rates(self, th, leg, u):
        return []

    def actuator_rate(self, th, leg):
        return 0.0

    def boundary(self, bid, th, leg):
        return leg.length() - th["l0"]


def model_of(key: str) -> Model:
    return {"adsm": Adsm, "kelvin-voigt": lambda: KelvinVoigt(False),
            "kelvin-voigt-free": lambda: KelvinVoigt(True), "minimal-biped": MinimalBiped,
            "slip": Slip, "slip-free-k": lambda: Slip(("k",)),
            "slip-free-k-l0": lambda: Slip(("k", "l0"))}[key]()


# ----- cases -----
@dataclass
class ModelCase(ci.Case):
    model: str = "adsm"
    l0: float = LMAX

    @property
    def label(self) -> str:
        m = model_of(self.model)
        parts = []
        if m.uses_k:
            parts.append(f"k={self.k:g}" + (" (start)" if "k" in m.free else ""))
        if m.uses_c:
            parts.append(f"c={self.c:g}")
        parts.append(f"alpha={self.alpha:g}")
        return f"{self.model} " + " ".join(parts)


def mcase(model: str, k: float, c: float, alpha: float) -> ModelCase:
    m = model_of(model)
    k = k if m.uses_k else 5e4  # the builder's default, which the model does not read
    c = c if m.uses_c else 0.0
    c_case = ModelCase("", model, 1.25, 0.62, k, c, alpha, model=model)
    c_case.name = c_case.label
    return c_case


def agreement_cases() -> List[ModelCase]:
    out = [mcase("adsm", 5e4, 2e4, 2.2e-4)]
    for k, c, a in [(5e4, 2e4, 2.2e-4), (2e4, 1e4, 2.2e-4), (5e4, 100.0, 0.0)]:
        out += [mcase("kelvin-voigt", k, c, a), mcase("kelvin-voigt-free", k, c, a)]
    out += [mcase("minimal-biped", 0, 0, a) for a in (5e-5, 2.2e-4, 1e-3, 1e-2)]
    out += [mcase("slip", 2e4, 0, 2.2e-4), mcase("slip", 5e4, 0, 2.2e-4),
            mcase("slip-free-k", 2e4, 0, 2.2e-4), mcase("slip-free-k-l0", 2e4, 0, 2.2e-4)]
    return out


def speed_cases() -> List[ModelCase]:
    return [mcase("adsm", 5e4, 2e4, 2.2e-4), mcase("kelvin-voigt", 5e4, 2e4, 2.2e-4),
            mcase("minimal-biped", 0, 0, 2.2e-4), mcase("slip", 2e4, 0, 2.2e-4)]


# ----- layout (layout.rs Layout::with_shape) -----
class GLayout:
    def __init__(self, n_ds, n_ss, has_slacks, nl, nc, nf):
        self.n_ds, self.n_ss, self.has_slacks = n_ds, n_ss, has_slacks
        self.nl, self.nc, self.nf = nl, nc, nf
        n = self.n = n_ds + n_ss
        self.off_z2 = (4 + nl) * (n + 1)
        self.off_u1 = self.off_z2 + nl * (n_ds + 1)
        self.off_u2 = self.off_u1 + nc * n
        self.tds = self.off_u2 + nc * n_ds
        self.off_p1 = self.tds + 1 + nf
        if has_slacks:
            self.off_p2 = self.off_p1 + 2 * (2 * n + 1)
            self.n_var = self.off_p2 + 2 * (2 * n_ds + 1)
        else:
            self.off_p2 = self.n_var = self.off_p1
        self.n_core = self.tds + 1 + nf

    def z1(self, node, k):
        return (4 + self.nl) * node + k

    def z2(self, node, k):
        return self.off_z2 + self.nl * node + k

    def leg_var(self, leg, node, k):
        return self.z1(node, 4 + k) if leg == 1 else self.z2(node, k)

    def control(self, leg, j, k):
        return (self.off_u1 if leg == 1 else self.off_u2) + self.nc * j + k

    def free(self, k):
        return self.tds + 1 + k

    def p(self, leg, pt, neg):
        return (self.off_p1 if leg == 1 else self.off_p2) + 2 * pt + int(neg)

    def is_ds(self, j):
        return j < self.n_ds

    def n_force_samples(self):
        return self.n + 1 + self.n_ds

    def gap_is_ds(self, g):
        return self.is_ds(g) if g < self.n else True


def model_scales(k, speed, step) -> dict:
    """generic.rs Shape::model_scales."""
    return dict(weight=WEIGHT, s_static=WEIGHT / k, step_time=step / speed, l_max=LMAX)


class ModelNLP(ci.Structure):
    """The generic transcription of one model (its structure: mesh, slacks), with
    parameters p = (k, c, alpha, speed, step, l0). Reuses compare_ipopt.Structure's
    IPOPT plumbing (solver, solve) with this NLP's scales and bounds."""

    def __init__(self, model: Model, n_ds: int, n_ss: int, has_slacks: bool, ipopt_opts: dict):
        t0 = time.perf_counter()
        self.model = m = model
        p = ca.SX.sym("p", 6)
        k, c, alpha, speed, step, l0 = (p[i] for i in range(6))
        msc_sym = model_scales(k, speed, step)
        lv, lc = m.leg_vars(msc_sym), m.controls(msc_sym)
        has_slacks = has_slacks and m.has_power
        lay = self.lay = GLayout(n_ds, n_ss, has_slacks, len(lv), len(lc), len(m.free))
        xs = ca.SX.sym("xs", lay.n_var)
        T = step / speed
        sc = scales(k, alpha, speed, step)
        vs = ca.vertcat(*self.var_scale_list(p))
        x = xs * vs
        X = [x[i] for i in range(lay.n_var)]
        n, nl, nc = lay.n, lay.nl, lay.nc
        tds = X[lay.tds]
        h_ds, h_ss = tds / n_ds, (T - tds) / n_ss
        hj = lambda j: h_ds if lay.is_ds(j) else h_ss  # noqa: E731
        mk, mc = m.theta_kc(k, c)
        th = dict(k=mk, c=mc, step_time=T, step_length=step, l0=l0)
        for q, which in enumerate(m.free):
            th[which] = X[lay.free(q)]
        foot = lambda leg: 0.0 if leg == 1 else -step  # noqa: E731
        states = [q for q, v in enumerate(lv) if v.state]

        def node(nd, legs):
            z = [X[lay.z1(nd, q)] for q in range(4 + nl)]
            if legs == 2:
                z += [X[lay.z2(nd, q)] for q in range(nl)]
            return z

        def leg_at(leg, nd):
            return LegAt([X[lay.z1(nd, q)] for q in range(4)], foot(leg),
                         [X[lay.leg_var(leg, nd, q)] for q in range(nl)])

        def rates(z, legs, u):
            fx, fy = 0.0, -MASS * GRAV
            leg_rates = []
            for leg in range(1, legs + 1):
                at = LegAt(z[:4], foot(leg), z[4 + (leg - 1) * nl:4 + leg * nl])
                f = m.force(th, at)
                ll = at.length()
                fx = fx + f * (z[0] - at.foot) / ll
                fy = fy + f * z[1] / ll
                leg_rates += m.leg_rates(th, at, u[(leg - 1) * nc:leg * nc])
            return [z[2], z[3], fx / MASS, fy / MASS] + leg_rates

        def positions(legs):
            return list(range(4)) + [4 + leg * nl + q for leg in range(legs) for q in states]

        def midpoint(za, zb, h, legs):
            zero = [0.0] * (legs * nc)
            fa, fb = rates(za, legs, zero), rates(zb, legs, zero)
            mid = [(a + b) * 0.5 for a, b in zip(za, zb)]
            for r, i in enumerate(positions(legs)):
                mid[i] = hermite_mid(za[i], zb[i], fa[r], fb[r], h)
            return mid

        g, rs, names = [], [], []
        var_name = lambda i: COM_NAMES[i] if i < 4 else \
            f"{lv[(i - 4) % nl].name}{1 + (i - 4) // nl}"  # noqa: E731
        com_sc = [sc["pos"], sc["pos"], sc["vel"], sc["vel"]]
        # collocation defects
        for j in range(n):
            legs = 2 if lay.is_ds(j) else 1
            za, zb = node(j, legs), node(j + 1, legs)
            u = [X[lay.control(leg, j, q)] for leg in range(1, legs + 1) for q in range(nc)]
            fa, fb = rates(za, legs, u), rates(zb, legs, u)
            h = hj(j)
            for r, i in enumerate(positions(legs)):
                g.append(zb[i] - za[i] - h * 0.5 * (fa[r] + fb[r]))
                names.append(f"defect of {var_name(i)} on interval {j}")
            rs += com_sc + [lv[q].scale for _ in range(legs) for q in states]
        # periodicity
        a0 = [X[lay.z1(0, q)] for q in range(4)] + [X[lay.z2(0, q)] for q in range(nl)]
        aN = [X[lay.z1(n, q)] for q in range(4 + nl)]
        for q in range(4):
            if m.periodic_com[q]:
                g.append(aN[q] - a0[q] - (step if q == 0 else 0.0))
                rs.append(com_sc[q])
                names.append(f"periodicity of {COM_NAMES[q]}")
        for q in range(nl):
            g.append(aN[4 + q] - a0[4 + q])
            rs.append(lv[q].scale)
            names.append(f"periodicity of {lv[q].name}")
        # powers at nodes and midpoints
        powers = []
        if m.has_power:
            for leg, n_int in [(1, n), (2, n_ds)]:
                for pt in range(2 * n_int + 1):
                    if pt % 2 == 0:
                        at = leg_at(leg, pt // 2)
                    else:
                        j = pt // 2
                        legs = 2 if lay.is_ds(j) else 1
                        mid = midpoint(node(j, legs), node(j + 1, legs), hj(j), legs)
                        o = 4 + (leg - 1) * nl
                        at = LegAt(mid[:4], foot(leg), mid[o:o + nl])
                    powers.append((leg, pt, m.force(th, at) * m.actuator_rate(th, at)))
        if has_slacks:
            for leg, pt, pw in powers:
                g.append(pw - X[lay.p(leg, pt, False)] + X[lay.p(leg, pt, True)])
                rs.append(sc["power"])
                names.append(f"power of leg {leg} at point {pt}")
        bnd = m.boundary_rows(msc_sym)
        contact_node = lambda leg: 0 if leg == 1 else n_ds  # noqa: E731
        for b in (b for b in bnd if b.equality):
            g.append(m.boundary(b.id, th, leg_at(b.leg, contact_node(b.leg))))
            rs.append(b.scale)
            names.append(f"boundary row {b.id} of leg {b.leg}")
        self.n_eq = len(g)
        # inequalities: leg lengths, leg forces, the model's boundary inequalities
        for leg, nodes in [(1, range(n + 1)), (2, range(1, n_ds + 1))]:
            for nd in nodes:
                g.append(leg_at(leg, nd).length() - LMAX)
                rs.append(sc["pos"])
                names.append(f"leg {leg} length at node {nd}")
        if m.force_row:
            for leg, nodes in [(1, range(1, n + 1)), (2, range(1, n_ds))]:
                for nd in nodes:
                    g.append(-m.force(th, leg_at(leg, nd)))
                    rs.append(sc["force"])
                    names.append(f"leg {leg} force at node {nd}")
        for b in (b for b in bnd if not b.equality):
            g.append(m.boundary(b.id, th, leg_at(b.leg, contact_node(b.leg))))
            rs.append(b.scale)
            names.append(f"boundary row {b.id} of leg {b.leg} (<= 0)")
        self.n_g = len(g)
        self.row_names = names
        gs = ca.vertcat(*g) / ca.vertcat(*rs)

        # J_w (Simpson) and J_f (second divided differences)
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
                          lambda leg, pt: ca.fmax(-pw_of[leg, pt], 0.0)) if m.has_power else ca.SX(0.0)
        ksamp = lay.n_force_samples()
        sample = lambda q: leg_at(1, q) if q <= n else leg_at(2, q - n)  # noqa: E731
        forces = [m.force(th, sample(q)) for q in range(ksamp)]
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
        self.parts_fn = ca.Function("parts", [xs, p], [jw_traj, jf])
        self.power_fn = ca.Function("powers", [xs, p],
                                    [ca.vertcat(*[pw for _, _, pw in powers]) if powers else ca.SX(0, 1)])
        # per-leg vertical GRF over one stance (solution.rs generic_outputs)
        vg = []
        for q in range(ksamp):
            at = sample(q)
            vg.append(forces[q] * at.com[1] / at.length() / WEIGHT)
        self.vgrf_fn = ca.Function("vgrf", [xs, p], [ca.vertcat(*vg)])
        self.nlp = {"x": xs, "p": p, "f": f, "g": gs}
        self.base_opts = ipopt_opts
        self.solvers: Dict[str, object] = {}
        self.solver_build_times: Dict[str, float] = {}
        self.build_time = time.perf_counter() - t0
        self.lbg = np.concatenate([np.zeros(self.n_eq), np.full(self.n_g - self.n_eq, -np.inf)])
        self.ubg = np.zeros(self.n_g)

    # --- scales and bounds (problem.rs new_generic) ---
    def var_scale_list(self, p) -> list:
        k, c, alpha, speed, step, l0 = (p[i] for i in range(6))
        lay, m = self.lay, self.model
        sc = scales(k, alpha, speed, step)
        msc = model_scales(k, speed, step)
        lv, lc = m.leg_vars(msc), m.controls(msc)
        vs = [1.0] * lay.n_var
        for nd in range(lay.n + 1):
            for q, s in enumerate([sc["pos"], sc["pos"], sc["vel"], sc["vel"]]):
                vs[lay.z1(nd, q)] = s
        for leg, nodes in [(1, range(lay.n + 1)), (2, range(lay.n_ds + 1))]:
            for nd in nodes:
                for q, v in enumerate(lv):
                    vs[lay.leg_var(leg, nd, q)] = v.scale
        for leg, n_int in [(1, lay.n), (2, lay.n_ds)]:
            for j in range(n_int):
                for q, u in enumerate(lc):
                    vs[lay.control(leg, j, q)] = u.scale
        vs[lay.tds] = sc["tds"]
        for q, which in enumerate(m.free):
            vs[lay.free(q)] = k if which == "k" else 0.1
        for i in range(lay.off_p1, lay.n_var):
            vs[i] = sc["power"]
        return vs

    def scale_vec(self, case: ModelCase) -> np.ndarray:
        return np.array([float(v) for v in self.var_scale_list(self.pvec(case))], dtype=float)

    def pvec(self, case: ModelCase) -> np.ndarray:
        return np.array([case.k, case.c, case.alpha, case.speed, case.step, case.l0])

    def var_bounds(self, case: ModelCase) -> Tuple[np.ndarray, np.ndarray]:
        lay, m = self.lay, self.model
        lv = m.leg_vars(model_scales(case.k, case.speed, case.step))
        lo, hi = np.full(lay.n_var, -np.inf), np.full(lay.n_var, np.inf)
        for nd in range(lay.n + 1):
            lo[lay.z1(nd, 1)], hi[lay.z1(nd, 1)] = 0.3 * LMAX, LMAX
        for leg, nodes in [(1, range(lay.n + 1)), (2, range(lay.n_ds + 1))]:
            for nd in nodes:
                for q, v in enumerate(lv):
                    i = lay.leg_var(leg, nd, q)
                    lo[i], hi[i] = v.lo, v.hi
                    fixed = v.at_touchdown if (leg, nd) == (1, 0) else \
                        v.at_toe_off if (leg, nd) == (2, lay.n_ds) else None
                    if fixed is not None:
                        lo[i] = hi[i] = fixed
        lo[lay.tds], hi[lay.tds] = 0.005, 0.9 * case.step / case.speed
        for q, which in enumerate(m.free):
            lo[lay.free(q)], hi[lay.free(q)] = FREE_K_RANGE if which == "k" else (0.5, LMAX)
        lo[lay.off_p1:] = 0.0
        return lo, hi

    # --- points ---
    def fill_slacks(self, x_phys: np.ndarray, case: ModelCase) -> np.ndarray:
        x = x_phys.copy()
        lay = self.lay
        if not lay.has_slacks:
            return x
        pw = np.array(self.power_fn(x / self.scale_vec(case), self.pvec(case))).ravel()
        pts = [(1, pt) for pt in range(2 * lay.n + 1)] + [(2, pt) for pt in range(2 * lay.n_ds + 1)]
        for (leg, pt), v in zip(pts, pw):
            x[lay.p(leg, pt, False)] = max(v, 0.0)
            x[lay.p(leg, pt, True)] = max(-v, 0.0)
        return x

    def from_trajectory(self, z1, z2, u1, u2, tds, free_vals) -> np.ndarray:
        """guess.rs generic_vars_from_samples (trajectory rows (x, y, ẋ, ẏ, v0, v1))."""
        lay = self.lay
        x = np.zeros(lay.n_var)
        for nd, z in enumerate(z1):
            for q in range(4):
                x[lay.z1(nd, q)] = z[q]
            for q in range(min(lay.nl, 2)):
                x[lay.leg_var(1, nd, q)] = z[4 + q]
        for nd, z in enumerate(z2):
            for q in range(min(lay.nl, 2)):
                x[lay.leg_var(2, nd, q)] = z[q]
        if lay.nc > 0:
            for j, u in enumerate(u1):
                x[lay.control(1, j, 0)] = u
            for j, u in enumerate(u2):
                x[lay.control(2, j, 0)] = u
        x[lay.tds] = tds
        for q, v in enumerate(free_vals):
            x[lay.free(q)] = v
        return x

    def default_guess(self, case: ModelCase) -> np.ndarray:
        """guess.rs default_guess on the generic path: the ADSM guess mapped to the
        model's variables (to_model_guess), clamped into the bounds, slacks filled."""
        m = self.model
        g = default_guess_samples(case, self.lay.n_ds, self.lay.n_ss)
        s_static = g["s_static"]

        def pack(s, sd):
            v = m.guess_leg_vars(s, sd, WEIGHT * s / s_static)
            return [v[0] if v else 0.0, v[1] if len(v) > 1 else 0.0]

        ctl = lambda u: (m.guess_controls(u) or [0.0])[0]  # noqa: E731
        z1 = [z[:4] + pack(z[4], z[5]) for z in g["z1"]]
        z2 = [pack(z[0], z[1]) for z in g["z2"]]
        free = [case.k if w == "k" else case.l0 for w in m.free]
        x = self.from_trajectory(z1, z2, [ctl(u) for u in g["u1"]], [ctl(u) for u in g["u2"]],
                                 g["tds"], free)
        lo, hi = self.var_bounds(case)
        return self.fill_slacks(np.clip(x, lo, hi), case)

    def from_adsm(self, sol: dict, case: ModelCase) -> np.ndarray:
        """The physical variables of an adsm solution (its JSON) of ``case``, slacks refilled."""
        tr = sol["trajectory"]
        prm = sol["params"]
        free = [prm["k"] if w == "k" else prm["model"]["l0"] for w in self.model.free]
        x = self.from_trajectory(tr["z1"], tr["z2"], tr["u1"], tr["u2"], tr["t_ds"], free)
        return self.fill_slacks(x, case)

    def evaluate(self, x_phys: np.ndarray, case: ModelCase) -> Dict[str, float]:
        """Max scaled violation (rows and bounds), J from the trajectory, T_DS, vGRF."""
        vs = self.scale_vec(case)
        xs = x_phys / vs
        pv = self.pvec(case)
        gv = np.array(self.g_fn(xs, pv)).ravel()
        viol_eq = float(np.max(np.abs(gv[: self.n_eq]))) if self.n_eq else 0.0
        viol_in = float(max(0.0, np.max(gv[self.n_eq:]))) if self.n_g > self.n_eq else 0.0
        rv = np.concatenate([np.abs(gv[: self.n_eq]), np.maximum(gv[self.n_eq:], 0.0)])
        worst = self.row_names[int(np.argmax(rv))] if rv.size else ""
        lo, hi = self.var_bounds(case)
        with np.errstate(invalid="ignore"):
            viol_b = float(max(0.0, np.nanmax((lo - x_phys) / vs), np.nanmax((x_phys - hi) / vs)))
        jw, jf = (float(v) for v in self.parts_fn(xs, pv))
        a = case.alpha
        j = (1.0 - a) * jw + a * jf if self.model.has_power else a * jf
        lay = self.lay
        tds = float(x_phys[lay.tds])
        vg = np.array(self.vgrf_fn(xs, pv)).ravel()
        t_step = case.step / case.speed
        h_ds, h_ss = tds / lay.n_ds, (t_step - tds) / lay.n_ss
        t_node = [nd * h_ds if nd <= lay.n_ds else tds + (nd - lay.n_ds) * h_ss for nd in range(lay.n + 1)]
        st = t_node + [t_step + t_node[nd] for nd in range(1, lay.n_ds + 1)]
        pct = [100.0 * t / (t_step + tds) for t in st]
        v101 = resample(pct, list(vg), [float(i) for i in range(101)])
        free = {w: float(x_phys[lay.free(q)]) for q, w in enumerate(self.model.free)}
        return dict(viol=max(viol_eq, viol_in, viol_b), viol_eq=viol_eq, viol_ineq=viol_in,
                    viol_bounds=viol_b, worst_row=worst, J=j, J_w=jw, J_f=jf, T_DS=tds, peak=float(np.max(vg)),
                    n_peaks=count_peaks(v101, PEAK_PROMINENCE), free=free)


# ----- signal.rs -----
def resample(xs, ys, at):
    out = []
    for q in at:
        if q <= xs[0]:
            out.append(ys[0])
            continue
        if q >= xs[-1]:
            out.append(ys[-1])
            continue
        i = max(int(np.searchsorted(xs, q, side="right")), 1) - 1
        a = (q - xs[i]) / (xs[i + 1] - xs[i])
        out.append(ys[i] * (1.0 - a) + ys[i + 1] * a)
    return out


def count_peaks(y, min_prom):
    n, count, i = len(y), 0, 1
    while i + 1 < n:
        if y[i] > y[i - 1]:
            j = i
            while j + 1 < n and y[j + 1] == y[i]:
                j += 1
            if (j + 1 < n and y[j + 1] < y[i]) or j + 1 == n:
                peak = y[i]
                left = peak
                kk = i
                while kk > 0:
                    kk -= 1
                    if y[kk] > peak:
                        break
                    left = min(left, y[kk])
                right = peak
                kk = j
                while kk + 1 < n:
                    kk += 1
                    if y[kk] > peak:
                        break
                    right = min(right, y[kk])
                if peak - max(left, right) >= min_prom:
                    count += 1
            i = j + 1
        else:
            i += 1
    return count


# ----- NLPs per model -----
class Nlps:
    def __init__(self, n_ds, n_ss, opts):
        self.n_ds, self.n_ss, self.opts = n_ds, n_ss, opts
        self.cache: Dict[Tuple[str, bool], ModelNLP] = {}

    def get(self, case: ModelCase) -> ModelNLP:
        key = (case.model, case.alpha < 1.0)
        if key not in self.cache:
            nlp = ModelNLP(model_of(case.model), self.n_ds, self.n_ss, key[1], self.opts)
            print(f"# built CasADi NLP {case.model} (slacks={nlp.lay.has_slacks}): {nlp.lay.n_var} "
                  f"variables, {nlp.n_g} rows ({nlp.n_eq} equalities), graph building "
                  f"{nlp.build_time:.2f} s", flush=True)
            self.cache[key] = nlp
        return self.cache[key]


# ----- adsm by the example -----
def adsm_cli(binary: str, case: ModelCase, n_ds: int, n_ss: int, out: Optional[str],
             repeat: int = 1, max_time: float = 300.0, init: Optional[str] = None,
             method: Optional[str] = None) -> dict:
    m = model_of(case.model)
    model_arg = {"slip-free-k": "slip", "slip-free-k-l0": "slip"}.get(case.model, case.model)
    cmd = [binary, "--model", model_arg, "--alpha", repr(case.alpha), "--speed", repr(case.speed),
           "--step-length", repr(case.step), "--n-ds", str(n_ds), "--n-ss", str(n_ss),
           "--repeat", str(repeat), "--max-time", repr(max_time)]
    if m.uses_k:
        cmd += ["--k", repr(case.k)]
    if m.uses_c:
        cmd += ["--c", repr(case.c)]
    if m.free:
        cmd += ["--free", ",".join(m.free)]
    if isinstance(m, Slip) and case.l0 != LMAX:
        cmd += ["--l0", repr(case.l0)]
    if init:
        cmd += ["--init", init]
    if method:
        cmd += ["--method", method]
    if out:
        cmd += ["--out", out]
    t0 = time.perf_counter()
    cp = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t_proc = time.perf_counter() - t0
    if cp.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {cp.returncode}\n{cp.stderr}")
    line = [ln for ln in cp.stdout.splitlines() if ln.startswith("RESULT ")][-1]
    res = json.loads(line[len("RESULT "):])
    res["t_proc"] = t_proc
    res["cmd"] = " ".join(cmd)
    if out:
        with open(out) as fh:
            res["sol"] = json.load(fh)
    return res


def write_init(sol: dict, st: ModelNLP, x: np.ndarray, path: str) -> None:
    """An adsm solution file whose trajectory is the point ``x`` (physical) of ``st``
    (NodeTrajectory::from_vars's layout), without multipliers: adsm's warm start."""
    lay = st.lay
    d = json.loads(json.dumps(sol))
    var = lambda leg, nd, q: float(x[lay.leg_var(leg, nd, q)]) if q < lay.nl else 0.0  # noqa: E731
    ctl = lambda leg, j: float(x[lay.control(leg, j, 0)]) if lay.nc else 0.0  # noqa: E731
    tr = d["trajectory"]
    tr["z1"] = [[float(x[lay.z1(nd, q)]) for q in range(4)] + [var(1, nd, 0), var(1, nd, 1)]
                for nd in range(lay.n + 1)]
    tr["z2"] = [[var(2, nd, 0), var(2, nd, 1)] for nd in range(lay.n_ds + 1)]
    tr["u1"] = [ctl(1, j) for j in range(lay.n)]
    tr["u2"] = [ctl(2, j) for j in range(lay.n_ds)]
    tr["t_ds"] = float(x[lay.tds])
    d["multipliers"], d["bound_multipliers"] = [], []
    with open(path, "w") as fh:
        json.dump(d, fh)


def adsm_from_point(args, st: ModelNLP, case: ModelCase, sol: dict, x: np.ndarray,
                    tmpdir: str) -> Tuple[dict, dict, float]:
    """adsm warm-started at the point ``x`` of ``st`` (a free parameter starting at its
    value there): its solution, that solution evaluated in CasADi, and how far it moved
    (max scaled change of the node variables, T_DS and the free parameters)."""
    init = os.path.join(tmpdir, "init.json")
    write_init(sol, st, x, init)
    c2 = ModelCase(**{**case.__dict__})
    for q, w in enumerate(st.model.free):
        setattr(c2, w, float(x[st.lay.free(q)]))
    out = os.path.join(tmpdir, "from_point.json")
    a = adsm_cli(args.bin, c2, args.n_ds, args.n_ss, out, max_time=args.max_wall, init=init)
    xa = st.from_adsm(a["sol"], c2)
    n = st.lay.n_core
    move = float(np.max(np.abs((xa - x)[:n] / st.scale_vec(c2)[:n])))
    return a["sol"], st.evaluate(xa, c2), move


def ok(r: dict) -> bool:
    return r["status"] in CONVERGED and r["ev"]["viol"] <= FEAS_TOL


# ----- part 1: agreement of optima -----
def run_agreement(args, nlps: Nlps, tmpdir: str) -> List[dict]:
    rows = []
    for case in agreement_cases():
        if args.only and args.only not in case.name:
            continue
        st = nlps.get(case)
        out = os.path.join(tmpdir, "sol.json")
        a = adsm_cli(args.bin, case, args.n_ds, args.n_ss, out, max_time=args.max_wall)
        sol = a["sol"]
        x_ad = st.from_adsm(sol, case)
        ev_a = st.evaluate(x_ad, case)
        starts = {"default": st.default_guess(case), "adsm": x_ad}
        runs = {}
        for sname, x0 in starts.items():
            for mu in MU:
                r = st.solve(x0, case, mu, {"ipopt.mu_strategy": mu})
                r["ev"] = st.evaluate(r["x"], case)
                r["move"] = float(np.max(np.abs((r["x"] - x_ad)[: st.lay.n_core]
                                                / st.scale_vec(case)[: st.lay.n_core])))
                runs[(sname, mu)] = r
                print(f"{case.name:42} {sname:7} {mu:8} {r['status']:28} it {r['iters']:4d} "
                      f"J {r['ev']['J']:.10g} viol {r['ev']['viol']:.1e} T_DS {r['ev']['T_DS']:.5f} "
                      f"move from adsm {r['move']:.1e}", flush=True)
        good = [(key, r) for key, r in runs.items() if ok(r)]
        ad_ok = sol["status"] in ("Converged", "Acceptable")
        row = dict(part="agreement", case=case.name, model=case.model, k=case.k if model_of(case.model).uses_k else "",
                   c=case.c if model_of(case.model).uses_c else "", alpha=case.alpha,
                   free=",".join(model_of(case.model).free),
                   status_adsm=sol["status"], iter_adsm=sol["info"]["iterations"],
                   solved_by_adsm=sol["info"].get("solved_by", ""),
                   J_adsm=sol["j"], T_DS_adsm=sol["t_ds"], peak_adsm=sol["peak_vgrf"],
                   n_peaks_adsm=sol["n_peaks"], viol_adsm_casadi=ev_a["viol"],
                   J_adsm_casadi=ev_a["J"], peak_adsm_casadi=ev_a["peak"],
                   n_peaks_adsm_casadi=ev_a["n_peaks"],
                   worst_row_adsm_casadi=ev_a["worst_row"],
                   smallest_violation_adsm=sol["info"].get("smallest_violation", ""))
        if model_of(case.model).free:
            row["free_adsm"] = ";".join(f"{w}={ev_a['free'][w]:.6g}" for w in model_of(case.model).free)
        for (sname, mu), r in runs.items():
            tag = f"{sname}_{mu}"
            row[f"status_ipopt_{tag}"] = r["status"]
            row[f"J_ipopt_{tag}"] = r["ev"]["J"]
            row[f"iter_ipopt_{tag}"] = r["iters"]
            row[f"viol_ipopt_{tag}"] = r["ev"]["viol"]
            row[f"move_ipopt_{tag}"] = r["move"]
            row[f"worst_row_ipopt_{tag}"] = r["ev"]["worst_row"]
        if good:
            (sname, mu), b = min(good, key=lambda kr: kr[1]["ev"]["J"])
            row.update(ipopt_best=f"{sname}/{mu}", status_ipopt=b["status"], iter_ipopt=b["iters"],
                       J_ipopt=b["ev"]["J"], T_DS_ipopt=b["ev"]["T_DS"], peak_ipopt=b["ev"]["peak"],
                       n_peaks_ipopt=b["ev"]["n_peaks"], viol_ipopt=b["ev"]["viol"])
            if b["ev"]["free"]:
                row["free_ipopt"] = ";".join(f"{w}={v:.6g}" for w, v in b["ev"]["free"].items())
            if ad_ok:
                row["rel_gap"] = rel_gap(b["ev"]["J"], sol["j"])  # (J_IPOPT − J_adsm)/J_adsm
                row["agree"] = abs(row["rel_gap"]) <= AGREE_REL
                if row["rel_gap"] < -AGREE_REL:
                    # IPOPT lower: is its point a KKT point of adsm's NLP too (adsm stays)?
                    s2, ev2, move = adsm_from_point(args, st, case, sol, b["x"], tmpdir)
                    row.update(status_adsm_from_ipopt=s2["status"],
                               iter_adsm_from_ipopt=s2["info"]["iterations"],
                               J_adsm_from_ipopt=s2["j"], move_adsm_from_ipopt=move,
                               viol_adsm_from_ipopt_casadi=ev2["viol"],
                               rel_gap_adsm_from_ipopt=rel_gap(b["ev"]["J"], s2["j"]))
                    print(f"   adsm from IPOPT's optimum: {s2['status']} after "
                          f"{s2['info']['iterations']} iterations, J {s2['j']:.10g} (IPOPT's rel. "
                          f"to it {row['rel_gap_adsm_from_ipopt']:+.2e}), moved {move:.1e} "
                          f"scaled, viol in CasADi {ev2['viol']:.1e}", flush=True)
        else:
            row.update(ipopt_best="none", status_ipopt="/".join(sorted({r["status"] for r in runs.values()})))
        print(f"== {case.name}: adsm {sol['status']} J {sol['j']:.10g} (viol in CasADi {ev_a['viol']:.1e}, "
              f"J there {ev_a['J']:.10g}); IPOPT best {row.get('ipopt_best')} J {row.get('J_ipopt', float('nan')):.10g}"
              f"; rel gap {row.get('rel_gap', float('nan')):+.2e}", flush=True)
        rows.append(row)
    return rows


# ----- part 2: speed -----
def run_speed(args, nlps: Nlps) -> List[dict]:
    cases = [c for c in speed_cases() if not args.only or args.only in c.name]
    for case in cases:
        st = nlps.get(case)
        for mu in MU:
            st.solver(mu, {"ipopt.mu_strategy": mu})
    res: Dict[str, Dict[str, list]] = {c.name: {"adsm": [], "sqp": [], **{mu: [] for mu in MU}}
                                       for c in cases}
    for rnd in range(args.rounds):
        print(f"\n## speed round {rnd + 1} of {args.rounds}", flush=True)
        for ci_, case in enumerate(cases):
            st = nlps.get(case)

            def adsm_block():
                res[case.name]["adsm"].append(
                    adsm_cli(args.bin, case, args.n_ds, args.n_ss, None, repeat=2, max_time=args.max_wall))
                res[case.name]["sqp"].append(
                    adsm_cli(args.bin, case, args.n_ds, args.n_ss, None, max_time=args.max_wall,
                             method="sqp"))

            def ipopt_block():
                for mu in MU:
                    r = st.solve(st.default_guess(case), case, mu, {"ipopt.mu_strategy": mu})
                    r["ev"] = st.evaluate(r["x"], case)
                    res[case.name][mu].append(r)

            blocks = [adsm_block, ipopt_block]
            if (rnd + ci_) % 2:
                blocks.reverse()
            for b in blocks:
                b()
            a = res[case.name]["adsm"][-1]
            print(f"{case.name:42} adsm {1e3 * a['wall_s'][0]:.1f} ms (same process again "
                  f"{1e3 * a['wall_s'][1]:.1f} ms) / {a['iterations']} it {a['status']} J {a['j']:.10g} | "
                  + " ".join(f"IPOPT {mu} {1e3 * res[case.name][mu][-1]['t_wall']:.1f} ms / "
                             f"{res[case.name][mu][-1]['iters']} it {res[case.name][mu][-1]['status']}"
                             for mu in MU), flush=True)
    rows = []
    for case in cases:
        rr = res[case.name]
        a = rr["adsm"]
        t_first = min(x["wall_s"][0] for x in a)
        a_best = min(a, key=lambda x: x["wall_s"][0])
        t_again = min(x["wall_s"][1] for x in a)
        row = dict(part="speed", case=case.name, model=case.model, k=case.k if model_of(case.model).uses_k else "",
                   c=case.c if model_of(case.model).uses_c else "", alpha=case.alpha, rounds=len(a),
                   status_adsm=a[0]["status"], iter_adsm=a[0]["iterations"], J_adsm=a[0]["j"],
                   t_adsm_ms=1e3 * t_first, t_adsm_again_ms=1e3 * t_again,
                   t_adsm_rounds_ms=";".join(f"{1e3 * x['wall_s'][0]:.1f}" for x in a),
                   solved_by_adsm=a[0]["solved_by"],
                   t_adsm_hessian_ms=1e3 * a_best["hessian_s"],  # the last solve of that process
                   t_adsm_total_ms=1e3 * a_best["solve_time_s"],
                   t_adsm_sqp_ms=1e3 * min(x["wall_s"][0] for x in rr["sqp"]),
                   iter_adsm_sqp=rr["sqp"][0]["iterations"], status_adsm_sqp=rr["sqp"][0]["status"],
                   J_adsm_sqp=rr["sqp"][0]["j"])
        best, best_t = None, math.inf
        for mu in MU:
            t = min(x["t_wall"] for x in rr[mu])
            r0 = rr[mu][0]
            row.update({f"t_ipopt_{mu}_ms": 1e3 * t, f"iter_ipopt_{mu}": r0["iters"],
                        f"status_ipopt_{mu}": r0["status"], f"J_ipopt_{mu}": r0["ev"]["J"]})
            if ok(r0) and t < best_t:
                best, best_t = mu, t
        if best is None:
            best = min(MU, key=lambda mu: min(x["t_wall"] for x in rr[mu]))
            best_t = min(x["t_wall"] for x in rr[best])
        row.update(ipopt_best=best, t_ipopt_ms=1e3 * best_t, iter_ipopt=rr[best][0]["iters"],
                   status_ipopt=rr[best][0]["status"], J_ipopt=rr[best][0]["ev"]["J"],
                   ratio=best_t / t_first, ratio_again=best_t / t_again)
        rows.append(row)
        print(f"== {case.name}: adsm {row['t_adsm_ms']:.1f} ms ({row['t_adsm_again_ms']:.1f} ms again) "
              f"{row['iter_adsm']} it; IPOPT {best} {row['t_ipopt_ms']:.1f} ms {row['iter_ipopt']} it; "
              f"ratio IPOPT/adsm {row['ratio']:.2f} ({row['ratio_again']:.2f})", flush=True)
    return rows


# ----- the builder against compare_ipopt.py's ADSM NLP -----
def run_check(args) -> int:
    opts = ipopt_options(args.max_wall)
    ref = ci.Structure(args.n_ds, args.n_ss, True, opts)
    mine = ModelNLP(Adsm(), args.n_ds, args.n_ss, True, opts)
    assert mine.lay.n_var == ref.lay.n_var and mine.n_g == ref.n_g and mine.n_eq == ref.n_eq
    rng = np.random.default_rng(1)
    worst = 0.0
    for case in ci.fig4_cases() + ci.table1_cases()[::7]:
        mc = ModelCase(case.name, "", case.speed, case.step, case.k, case.c, case.alpha, model="adsm")
        x0 = ref.default_guess(case)
        assert np.array_equal(x0, mine.default_guess(mc)), case.name
        assert np.array_equal(ref.scale_vec(case), mine.scale_vec(mc))
        lo_r, hi_r = ref.var_bounds(case)
        lo_m, hi_m = mine.var_bounds(mc)
        assert np.array_equal(lo_r, lo_m) and np.array_equal(hi_r, hi_m)
        for _ in range(3):
            xs = x0 / ref.scale_vec(case) * (1.0 + 0.1 * rng.standard_normal(ref.lay.n_var))
            gr = np.array(ref.g_fn(xs, ref.pvec(case))).ravel()
            gm = np.array(mine.g_fn(xs, mine.pvec(mc))).ravel()
            fr = float(ref.f_fn(xs, ref.pvec(case)))
            fm = float(mine.f_fn(xs, mine.pvec(mc)))
            d = max(float(np.max(np.abs(gr - gm) / np.maximum(1.0, np.abs(gr)))),
                    abs(fr - fm) / max(1.0, abs(fr)))
            worst = max(worst, d)
    print(f"generic builder (ADSM) against compare_ipopt.py's ADSM NLP: {mine.lay.n_var} variables, "
          f"{mine.n_g} rows; same guess, scales and bounds; largest relative difference of f and g at "
          f"random points {worst:.1e}")
    bad = worst >= 1e-12
    # every model: the scaled objective and the max scaled violation at the default
    # guess against adsm's own (its SQP's first line, 9 significant digits)
    if os.path.exists(args.bin):
        import re
        for case in [c for c in agreement_cases()]:
            st = ModelNLP(model_of(case.model), args.n_ds, args.n_ss, case.alpha < 1.0, opts)
            x0 = st.default_guess(case)
            f = float(st.f_fn(x0 / st.scale_vec(case), st.pvec(case)))
            viol = st.evaluate(x0, case)["viol"]
            m = model_of(case.model)
            cmd = [args.bin, "--model", "slip" if case.model.startswith("slip") else case.model,
                   "--alpha", repr(case.alpha), "--method", "sqp", "--verbose", "1",
                   "--n-ds", str(args.n_ds), "--n-ss", str(args.n_ss)]
            cmd += ["--k", repr(case.k)] if m.uses_k else []
            cmd += ["--c", repr(case.c)] if m.uses_c else []
            cmd += ["--free", ",".join(m.free)] if m.free else []
            cp = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            line = re.search(r"iter +0 +f (\S+) +feas (\S+)", cp.stderr)
            fa, va = float(line.group(1)), float(line.group(2))
            df, dv = abs(f - fa) / abs(fa), abs(viol - va) / max(va, 1e-300)
            bad |= df > 1e-8 or dv > 1e-2
            print(f"{case.name:46} default guess: f {f:.8e} (adsm {fa:.8e}, rel {df:.0e}), "
                  f"max scaled violation {viol:.3e} (adsm {va:.2e})")
    return 1 if bad else 0


def fmt(v, spec: str) -> str:
    try:
        return format(float(v), spec)
    except (TypeError, ValueError):
        return str(v) if v not in (None, "") else ""


def cold_gaps(r: dict) -> str:
    """IPOPT's J from the default guess, each μ, relative to adsm's (or its status)."""
    out = []
    for mu in MU:
        st = r.get(f"status_ipopt_default_{mu}", "")
        if st in CONVERGED and float(r[f"viol_ipopt_default_{mu}"]) <= FEAS_TOL:
            out.append(format(rel_gap(float(r[f"J_ipopt_default_{mu}"]), float(r["J_adsm"])), "+.1e"))
        else:
            out.append(st.split("_")[0] if st else "")
    return " / ".join(out)


def print_tables(path: str) -> int:
    """The two tables of docs/benchmarks/models.md from the CSV."""
    import csv
    rows = list(csv.DictReader(open(path)))
    short = {"Solve_Succeeded": "Succeeded", "Solved_To_Acceptable_Level": "Acceptable",
             "Infeasible_Problem_Detected": "Infeasible_Problem_Detected"}
    print("| case | J adsm | J IPOPT | rel. gap | T_DS adsm / IPOPT (s) | peak vGRF adsm / IPOPT (BW) "
          "| peaks adsm / IPOPT | iter adsm / IPOPT | IPOPT best (start/μ) | IPOPT from the default "
          "guess: rel. gap adaptive / monotone | adsm viol. in CasADi | status adsm / IPOPT |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in (r for r in rows if r["part"] == "agreement"):
        name = r["case"] + (f" → {r['free_adsm']}" if r.get("free_adsm") else "")
        if r.get("free_ipopt") and r.get("free_ipopt") != r.get("free_adsm"):
            name += f" (IPOPT {r['free_ipopt']})"
        st_i = r["status_ipopt"] if r["ipopt_best"] == "none" else short.get(r["status_ipopt"], r["status_ipopt"])
        print(f"| {name} | {fmt(r['J_adsm'], '.9g')} | {fmt(r.get('J_ipopt'), '.9g')} "
              f"| {fmt(r.get('rel_gap'), '+.1e')} | {fmt(r['T_DS_adsm'], '.5f')} / {fmt(r.get('T_DS_ipopt'), '.5f')} "
              f"| {fmt(r['peak_adsm'], '.4f')} / {fmt(r.get('peak_ipopt'), '.4f')} "
              f"| {r['n_peaks_adsm']} / {r.get('n_peaks_ipopt', '')} | {r['iter_adsm']} / {r.get('iter_ipopt', '')} "
              f"| {r['ipopt_best']} | {cold_gaps(r)} | {fmt(r['viol_adsm_casadi'], '.1e')} "
              f"| {r['status_adsm']} / {st_i} |")
    print()
    print("| case | t adsm (ms) | iter adsm (solved by) | adsm's Hessian share | t adsm, 2nd solve in "
          "process (ms) | t IPOPT (ms) | iter IPOPT | IPOPT best | t IPOPT other μ (ms) / iter "
          "| ratio IPOPT/adsm | ratio (2nd solve) | adsm `--method sqp`: t (ms) / iter |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in (r for r in rows if r["part"] == "speed"):
        other = [mu for mu in MU if mu != r["ipopt_best"]][0]
        print(f"| {r['case']} | {fmt(r['t_adsm_ms'], '.1f')} | {r['iter_adsm']} ({r['solved_by_adsm']}) "
              f"| {fmt(100 * float(r['t_adsm_hessian_ms']) / float(r['t_adsm_total_ms']), '.0f')} % "
              f"| {fmt(r['t_adsm_again_ms'], '.1f')} | {fmt(r['t_ipopt_ms'], '.1f')} | {r['iter_ipopt']} "
              f"| {r['ipopt_best']} | {fmt(r[f't_ipopt_{other}_ms'], '.1f')} / {r[f'iter_ipopt_{other}']} "
              f"({other}) | {fmt(r['ratio'], '.2f')} | {fmt(r['ratio_again'], '.2f')} "
              f"| {fmt(r['t_adsm_sqp_ms'], '.1f')} / {r['iter_adsm_sqp']} |")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--part", default="agreement,speed", help="agreement, speed (comma-separated)")
    ap.add_argument("--check", action="store_true", help="only check the generic builder (ADSM) "
                    "against compare_ipopt.py's ADSM NLP")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--only", default=None, help="only the cases whose name contains this")
    ap.add_argument("--out", default=None, help="CSV of both parts")
    ap.add_argument("--n-ds", type=int, default=N_DS)
    ap.add_argument("--n-ss", type=int, default=N_SS)
    ap.add_argument("--max-wall", type=float, default=300.0)
    ap.add_argument("--bin", default=os.path.join(REPO, "target", "release", "examples", "solve_model"),
                    help="examples/solve_model (cargo build --release --example solve_model)")
    ap.add_argument("--table", default=None, metavar="CSV",
                    help="instead: print the markdown tables of a CSV this script wrote")
    args = ap.parse_args()
    if args.table:
        return print_tables(args.table)
    if args.check:
        return run_check(args)
    parts = [p.strip() for p in args.part.split(",") if p.strip()]
    if not os.path.exists(args.bin):
        ap.error(f"{args.bin} not found: cargo build --release --example solve_model")
    ver = versions()
    print(f"# casadi {ver['casadi']}, IPOPT {ver['ipopt']}, MUMPS {ver['mumps']}; mesh "
          f"({args.n_ds}, {args.n_ss}); adsm by {args.bin}", flush=True)
    nlps = Nlps(args.n_ds, args.n_ss, ipopt_options(args.max_wall))
    rows: List[dict] = []
    if "agreement" in parts:
        # the solver's JSON files, in a scratch directory removed when done (also on an
        # error)
        with tempfile.TemporaryDirectory(prefix="adsm-models-") as tmpdir:
            rows += run_agreement(args, nlps, tmpdir)
        if args.out:
            write_csv(args.out, rows)
    if "speed" in parts:
        rows += run_speed(args, nlps)
    if args.out:
        write_csv(args.out, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())

//! The subproblem solved on a guessed active set: one sparse LDLᵀ solve of the
//! equality-constrained QP in place of a full interior-point solve.
//!
//! Near a solution, and along a warm start, the set of active inequality rows and step
//! bounds settles from one SQP iteration to the next. On that set the convex QP of
//! [`crate::qp::Subproblem`] is the KKT system
//!
//! ```text
//! [ P   Cᵀ ] [ x ]   [ −q ]
//! [ C   0  ] [ y ] = [  b ]      (C: equality rows, active rows, active bounds)
//! ```
//!
//! which costs one factorization (QDLDL, ordering and symbolic analysis done once per
//! structure) against the ~20 of an interior-point solve. The result is accepted only
//! when it passes the QP's own KKT test in Clarabel's data (stationarity, primal
//! feasibility of every row, dual signs), so an accepted step *is* the subproblem's
//! solution; where the test fails the working set is updated in the primal–dual
//! active-set manner (violated rows join, wrong-signed multipliers leave) for a few
//! rounds, then the caller falls back to Clarabel.

use super::solver::{QpProblem, QpSolution, QpSolver, QpStatus};
use super::working_set::{ActiveSet, Layout};
use crate::linalg::{factor_cached, kkt_pairs, pattern, sym_mul, usable_pivots, Ldl};
use clarabel::algebra::CscMatrix;
use clarabel::qdldl::QDLDLSettingsBuilder;

/// Relative tolerance of the acceptance test (Clarabel solves to 1e-10; the SQP's
/// KKT test is 1e-6).
const ACCEPT_TOL: f64 = 1e-9;

/// Static regularization of the dual block (removed again by iterative refinement).
const DUAL_REG: f64 = 1e-10;

/// Iterative refinement steps against the unregularized system.
const REFINE_STEPS: usize = 6;

/// An attempt gives up once an update changes this many times as many rows and
/// bounds as the smallest update before it: the working set is moving away. Over
/// the cost-model set, the updates of every attempt that succeeded changed at most
/// 3.1 times the smallest one before them, while most that failed grew by 5–20
/// times before their round limit; giving up at 4 times saved 75 of 322 active-set
/// factorizations, every step the same.
const DIVERGENCE: usize = 4;

/// A solution found on an active set, in Clarabel's layout.
pub(crate) struct Found {
    /// Primal x (step and lifted variable).
    pub x: Vec<f64>,
    /// Row multipliers z (nonnegative on the inequality and bound rows).
    pub z: Vec<f64>,
    /// The working set it was found on.
    pub active: ActiveSet,
}

/// The KKT system of one subproblem structure with its fixed pattern and
/// factorization.
pub(crate) struct ActiveSetSolver {
    lay: Layout,
    kkt: CscMatrix<f64>,
    /// KKT position of each nonzero of P (columns < n_x).
    map_p: Vec<usize>,
    /// (nonzero index in A, row of A, KKT position) for the rows below `row_bound0`.
    map_a: Vec<(usize, usize, usize)>,
    /// KKT position of each constraint row's diagonal.
    diag_dual: Vec<usize>,
    /// KKT position of each free variable's bound-row entry.
    bound_entry: Vec<usize>,
    all: Vec<usize>,
    fact: Option<Ldl>,
    /// Factorizations done (one per round).
    pub factorizations: usize,
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

impl ActiveSetSolver {
    /// The KKT pattern for Clarabel's `p` (upper triangle) and `a` in layout `lay`.
    pub fn new(p: &CscMatrix<f64>, a: &CscMatrix<f64>, lay: Layout) -> ActiveSetSolver {
        let n_x = lay.n_x;
        assert!(
            p.n == n_x && a.n == n_x,
            "plain layout: P and A have n_x columns"
        );
        let n_c = lay.n_c();
        let (mut pairs, n_p, a_src) =
            kkt_pairs(p, a, n_x, |r| (r < lay.row_bound0).then_some(n_x + r));
        let n_a_end = pairs.len();
        for (k, &i) in lay.free.iter().enumerate() {
            pairs.push((i, n_x + lay.row_bound0 + k));
        }
        let n_b_end = pairs.len();
        pairs.extend((0..n_c).map(|r| (n_x + r, n_x + r)));
        let (kkt, pos) = pattern(n_x + n_c, n_x + n_c, &pairs);
        let map_a = a_src
            .iter()
            .zip(&pos[n_x + n_p..n_a_end])
            .map(|(&(k, r), &q)| (k, r, q))
            .collect();
        let all = (0..kkt.nzval.len()).collect();
        ActiveSetSolver {
            map_p: pos[..n_p].to_vec(),
            map_a,
            bound_entry: pos[n_a_end..n_b_end].to_vec(),
            diag_dual: pos[n_b_end..].to_vec(),
            lay,
            kkt,
            all,
            fact: None,
            factorizations: 0,
        }
    }

    /// Fill the KKT values for working set `w` (regularized dual block).
    fn fill(&mut self, p: &CscMatrix<f64>, a: &CscMatrix<f64>, w: &ActiveSet) {
        let lay = &self.lay;
        let v = &mut self.kkt.nzval;
        v.iter_mut().for_each(|x| *x = 0.0);
        for (k, &q) in self.map_p.iter().enumerate() {
            v[q] += p.nzval[k];
        }
        let row_on = |r: usize| r < lay.row_ineq0 || w.rows[r - lay.row_ineq0];
        for &(k, r, q) in &self.map_a {
            if row_on(r) {
                v[q] = a.nzval[k];
            }
        }
        for r in 0..lay.row_bound0 {
            v[self.diag_dual[r]] = if row_on(r) { -DUAL_REG } else { -1.0 };
        }
        for (k, &i) in lay.free.iter().enumerate() {
            let on = w.bounds[i] != 0;
            v[self.bound_entry[k]] = on as u8 as f64;
            v[self.diag_dual[lay.row_bound0 + k]] = if on { -DUAL_REG } else { -1.0 };
        }
    }

    fn factor(&mut self) -> bool {
        self.factorizations += 1;
        let (n_x, n) = (self.lay.n_x, self.kkt.n);
        let opts = || {
            let signs: Vec<i8> = (0..n).map(|i| if i < n_x { 1 } else { -1 }).collect();
            QDLDLSettingsBuilder::default()
                .Dsigns(signs)
                .regularize_enable(true)
                .regularize_eps(1e-13)
                .regularize_delta(1e-9)
                .build()
                .expect("qdldl settings")
        };
        factor_cached(&mut self.fact, &self.kkt, &self.all, opts, usable_pivots)
    }

    /// Refine u towards K u = rhs for the unregularized K (active dual diagonal 0),
    /// at most `steps` times. Where the working set is degenerate (dependent rows)
    /// refinement stalls and u stays near the regularized solution: its multipliers
    /// still tell which rows to drop, and the acceptance test rejects it.
    fn refine(&mut self, u: &mut [f64], rhs: &[f64], active_dual: &[bool], steps: usize) {
        let n_x = self.lay.n_x;
        let fact = self.fact.as_mut().expect("factored");
        let mut ku = vec![0.0; u.len()];
        let mut r = vec![0.0; u.len()];
        let scale = inf_norm(rhs).max(1.0);
        let mut last = f64::INFINITY;
        for _ in 0..steps {
            sym_mul(&self.kkt, u, &mut ku);
            for i in 0..r.len() {
                r[i] = rhs[i] - ku[i];
            }
            for (c, &on) in active_dual.iter().enumerate() {
                if on {
                    r[n_x + c] -= DUAL_REG * u[n_x + c];
                }
            }
            let res = inf_norm(&r) / scale;
            if res <= 1e-13 || res > 0.5 * last {
                break;
            }
            last = res;
            fact.solve(&mut r);
            u.iter_mut().zip(&r).for_each(|(a, b)| *a += b);
        }
    }

    /// Try to solve the QP `min ½xᵀPx + qᵀx  s.t. A x + s = b, s ∈ K` (Clarabel's data,
    /// plain layout) starting from working set `guess`, for at most `rounds` working
    /// sets. `None` where no working set passed the KKT test.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        p: &CscMatrix<f64>,
        q: &[f64],
        a: &CscMatrix<f64>,
        b: &[f64],
        guess: &ActiveSet,
        rounds: usize,
    ) -> Option<Found> {
        let lay = self.lay.clone();
        let (n_x, n_c) = (lay.n_x, lay.n_c());
        if guess.rows.len() != lay.n_ineq() || guess.bounds.len() != lay.n {
            return None;
        }
        // (only the free variables' bound entries are read)
        let mut w = guess.clone();
        let mut seen: Vec<ActiveSet> = Vec::new();
        let mut fewest = usize::MAX;
        let scale_q = inf_norm(q).max(1.0);
        let scale_b = inf_norm(b).max(1.0);
        let tol_p = ACCEPT_TOL * scale_b;
        for _ in 0..rounds {
            self.fill(p, a, &w);
            if !self.factor() {
                return None;
            }
            // right-hand side
            let mut rhs = vec![0.0; n_x + n_c];
            for j in 0..n_x {
                rhs[j] = -q[j];
            }
            let mut active_dual = vec![false; n_c];
            for r in 0..lay.row_bound0 {
                if r < lay.row_ineq0 || w.rows[r - lay.row_ineq0] {
                    rhs[n_x + r] = b[r];
                    active_dual[r] = true;
                }
            }
            for (k, &i) in lay.free.iter().enumerate() {
                let (up, lo) = (lay.row_bound0 + 2 * k, lay.row_bound0 + 2 * k + 1);
                match w.bounds[i] {
                    1 => rhs[n_x + lay.row_bound0 + k] = b[up],
                    -1 => rhs[n_x + lay.row_bound0 + k] = -b[lo],
                    _ => continue,
                }
                active_dual[lay.row_bound0 + k] = true;
            }
            // The working set's next update from the solve with one refinement step;
            // only a working set that reproduces itself is refined further and tested.
            let mut u = rhs.clone();
            self.fact.as_mut().expect("factored").solve(&mut u);
            self.refine(&mut u, &rhs, &active_dual, 1);
            let mut sol = assess(&lay, a, b, &u, &w, tol_p);
            if sol.next == w {
                self.refine(&mut u, &rhs, &active_dual, REFINE_STEPS);
                sol = assess(&lay, a, b, &u, &w, tol_p);
            }
            if u.iter().any(|v| !v.is_finite()) {
                return None;
            }
            let Assessed { x, z, s, next } = sol;
            if next == w {
                // Every sign and every row holds: accept only if the QP's KKT
                // conditions hold in Clarabel's data.
                let mut r = vec![0.0; n_x];
                sym_mul(p, &x, &mut r);
                let px = inf_norm(&r);
                let mut atz = vec![0.0; n_x];
                for (j, v) in atz.iter_mut().enumerate() {
                    for k in a.colptr[j]..a.colptr[j + 1] {
                        *v += a.nzval[k] * z[a.rowval[k]];
                    }
                }
                let stat = (0..n_x)
                    .map(|j| (r[j] + q[j] + atz[j]).abs())
                    .fold(0.0f64, f64::max);
                // every row held as an equality holds: equalities, active rows
                // and the active side of each active bound
                let mut eq = s[..lay.row_ineq0]
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                for (r, &on) in w.rows.iter().enumerate() {
                    if on {
                        eq = eq.max(s[lay.row_ineq0 + r].abs());
                    }
                }
                for (k, &i) in lay.free.iter().enumerate() {
                    match w.bounds[i] {
                        1 => eq = eq.max(s[lay.row_bound0 + 2 * k].abs()),
                        -1 => eq = eq.max(s[lay.row_bound0 + 2 * k + 1].abs()),
                        _ => {}
                    }
                }
                let stat_ok = stat <= ACCEPT_TOL * scale_q.max(px).max(inf_norm(&atz));
                return (stat_ok && eq <= tol_p).then_some(Found { x, z, active: w });
            }
            let changes = next.changes(&w);
            if seen.contains(&next) || changes >= DIVERGENCE.saturating_mul(fewest.max(1)) {
                return None;
            }
            fewest = fewest.min(changes);
            seen.push(std::mem::replace(&mut w, next));
        }
        None
    }
}

/// The active-set solve as a [`QpSolver`]: the guessed active set and a few
/// primal–dual updates of it; "not found" hands the subproblem to the next solver.
pub(crate) struct ActiveSetQp {
    lay: Layout,
    rounds: usize,
    kkt: Option<ActiveSetSolver>,
}

impl ActiveSetQp {
    /// For the rows at `lay`, trying at most `rounds` working sets.
    pub(crate) fn new(lay: Layout, rounds: usize) -> ActiveSetQp {
        ActiveSetQp {
            lay,
            rounds,
            kkt: None,
        }
    }
}

impl QpSolver for ActiveSetQp {
    fn solve(&mut self, qp: &QpProblem, guess: Option<&ActiveSet>) -> QpSolution {
        let Some(g) = guess else {
            return QpSolution::not_found(0);
        };
        let lay = &self.lay;
        let kkt = self
            .kkt
            .get_or_insert_with(|| ActiveSetSolver::new(qp.p, qp.a, lay.clone()));
        let f0 = kkt.factorizations;
        let found = kkt.solve(qp.p, qp.q, qp.a, qp.b, g, self.rounds);
        let kkt_factorizations = (kkt.factorizations - f0) as u32;
        match found {
            Some(f) => QpSolution {
                status: QpStatus::Solved,
                x: f.x,
                z: f.z,
                s: Vec::new(),
                iterations: 0,
                active: Some(f.active),
                kkt_factorizations,
            },
            None => QpSolution::not_found(kkt_factorizations),
        }
    }

    fn is_active_set(&self) -> bool {
        true
    }
}

/// One working set's solution u = (x, y) read in Clarabel's layout, and the
/// primal–dual active-set update it implies.
struct Assessed {
    x: Vec<f64>,
    z: Vec<f64>,
    s: Vec<f64>,
    next: ActiveSet,
}

fn assess(
    lay: &Layout,
    a: &CscMatrix<f64>,
    b: &[f64],
    u: &[f64],
    w: &ActiveSet,
    tol_p: f64,
) -> Assessed {
    let n_x = lay.n_x;
    let x = u[..n_x].to_vec();
    let y = &u[n_x..];
    // multipliers in Clarabel's layout (signs checked below)
    let mut z = vec![0.0; a.m];
    z[..lay.row_bound0].copy_from_slice(&y[..lay.row_bound0]);
    for k in 0..lay.free.len() {
        let mu = y[lay.row_bound0 + k];
        z[lay.row_bound0 + 2 * k] = mu.max(0.0);
        z[lay.row_bound0 + 2 * k + 1] = (-mu).max(0.0);
    }
    let tol_d = ACCEPT_TOL * inf_norm(y).max(1.0);
    // slacks s = b − A x
    let mut ax = vec![0.0; a.m];
    for (j, xj) in x.iter().enumerate() {
        for k in a.colptr[j]..a.colptr[j + 1] {
            ax[a.rowval[k]] += a.nzval[k] * xj;
        }
    }
    let s: Vec<f64> = b.iter().zip(&ax).map(|(b, v)| b - v).collect();
    // the update (primal–dual active set): violated rows and bounds join,
    // wrong-signed multipliers leave
    let mut next = w.clone();
    for r in 0..lay.n_ineq() {
        let row = lay.row_ineq0 + r;
        if w.rows[r] {
            if y[row] < -tol_d {
                next.rows[r] = false;
            }
        } else if s[row] < -tol_p {
            next.rows[r] = true;
        }
    }
    for (k, &i) in lay.free.iter().enumerate() {
        let (up, lo) = (lay.row_bound0 + 2 * k, lay.row_bound0 + 2 * k + 1);
        let mu = y[lay.row_bound0 + k];
        next.bounds[i] = match w.bounds[i] {
            1 if mu < -tol_d => 0,
            -1 if mu > tol_d => 0,
            0 if s[up] < -tol_p => 1,
            0 if s[lo] < -tol_p => -1,
            other => other,
        };
    }
    Assessed { x, z, s, next }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½|x|² − x₀ − 2x₁ s.t. x₀ + x₁ ≤ 1 (inequality row), −5 ≤ x ≤ 0.8 (bounds):
    /// the solution x = (0, 1)… clipped by x₁ ≤ 0.8 → x = (0.2, 0.8), found from an empty
    /// guess in a few rounds; checked against the KKT conditions by hand.
    #[test]
    fn small_qp_from_an_empty_guess() {
        let (mut p, pp) = pattern(2, 2, &[(0, 0), (1, 1)]);
        p.nzval[pp[0]] = 1.0;
        p.nzval[pp[1]] = 1.0;
        let q = [-1.0, -2.0];
        // rows: ineq (0), bounds up0, lo0, up1, lo1
        let pairs = [(0, 0), (0, 1), (1, 0), (2, 0), (3, 1), (4, 1)];
        let (mut a, ap) = pattern(5, 2, &pairs);
        for (k, v) in [1.0, 1.0, 1.0, -1.0, 1.0, -1.0].iter().enumerate() {
            a.nzval[ap[k]] = *v;
        }
        let b = [1.0, 0.8, 5.0, 0.8, 5.0];
        let lay = Layout {
            n_x: 2,
            n: 2,
            row_ineq0: 0,
            row_bound0: 1,
            free: vec![0, 1],
        };
        let mut solver = ActiveSetSolver::new(&p, &a, lay);
        let guess = ActiveSet {
            rows: vec![false],
            bounds: vec![0, 0],
        };
        let found = solver.solve(&p, &q, &a, &b, &guess, 8).expect("solved");
        // x₁ at its bound 0.8, then x₀ free with the row: x₀ + x₁ ≤ 1 binds only if
        // unconstrained x₀ = 1 > 0.2 → x₀ = 0.2, row multiplier y = 1 − 0.2 = 0.8,
        // bound multiplier on x₁: 2 − 0.8 − 0.8 = 0.4.
        assert!((found.x[0] - 0.2).abs() < 1e-12 && (found.x[1] - 0.8).abs() < 1e-12);
        assert!(
            (found.z[0] - 0.8).abs() < 1e-9,
            "row multiplier {}",
            found.z[0]
        );
        assert!(
            (found.z[3] - 0.4).abs() < 1e-9,
            "bound multiplier {}",
            found.z[3]
        );
        assert_eq!(found.active.rows, vec![true]);
        assert_eq!(found.active.bounds, vec![0, 1]);
        // the right guess is accepted in one round
        let f0 = solver.factorizations;
        solver
            .solve(&p, &q, &a, &b, &found.active, 8)
            .expect("solved");
        assert_eq!(solver.factorizations, f0 + 1);
    }
}

//! Where the Newton matrix's values come from: for each part (the Hessian, J_f's norm
//! curvature, the lift row, the Jacobian) the entries that reach the matrix (neither
//! index fixed) with their positions, listed once per run. The inertia correction
//! refactors one iterate's matrix with other shifts on its diagonal; the sum of the
//! derivatives (the base) is formed once per iterate and each trial adds its shifts to
//! a copy, the values a fill from scratch gives (the shifts come last on every
//! diagonal entry, in the same order).

use crate::linalg::Entries;
use crate::nlp::NormModel;

/// (entry of the part, position in the matrix's values), in the part's order.
type Moves = Vec<(usize, usize)>;

/// The entries of each part that reach the matrix.
pub(super) struct Scatter {
    h: Moves,
    c: Moves,
    lift: Moves,
    jac: Moves,
}

/// The positions of each part's entries in the matrix's values (`Newton`'s pattern).
pub(super) struct Positions<'a> {
    pub h: &'a [usize],
    pub c: &'a [usize],
    pub lift: &'a [usize],
    pub jac: &'a [usize],
}

impl Scatter {
    /// The moves for this pattern, with the variables `fixed` left out.
    pub(super) fn new(
        pos: &Positions,
        h: &Entries,
        norm: Option<&NormModel>,
        jac: &Entries,
        fixed: &[bool],
    ) -> Scatter {
        let free = |i: usize| i >= fixed.len() || !fixed[i];
        let pairs = |e: &Entries, at: &[usize]| -> Moves {
            (0..e.rows.len())
                .filter(|&k| free(e.rows[k]) && free(e.cols[k]))
                .map(|k| (k, at[k]))
                .collect()
        };
        let lift = norm.map_or_else(Vec::new, |nm| {
            (0..nm.lift_cols.len())
                .filter(|&k| free(nm.lift_cols[k]))
                .map(|k| (k, pos.lift[k]))
                .collect()
        });
        let jac_moves = (0..jac.cols.len())
            .filter(|&k| free(jac.cols[k]))
            .map(|k| (k, pos.jac[k]))
            .collect();
        Scatter {
            h: pairs(h, pos.h),
            c: norm.map_or_else(Vec::new, |nm| pairs(&nm.curvature, pos.c)),
            lift,
            jac: jac_moves,
        }
    }

    /// The base values into `v` (zeroed first): the Hessian's, the norm curvature's,
    /// the lift row's (its own column's 1 at `lift_one`) and the Jacobian's entries,
    /// each added in its part's order.
    pub(super) fn fill(
        &self,
        v: &mut [f64],
        h: &Entries,
        norm: Option<&NormModel>,
        jac: &Entries,
        lift_one: Option<usize>,
    ) {
        v.iter_mut().for_each(|x| *x = 0.0);
        add(v, &self.h, &h.vals);
        if let Some(nm) = norm {
            add(v, &self.c, &nm.curvature.vals);
            add(v, &self.lift, &nm.lift_row);
            if let Some(at) = lift_one {
                v[at] += 1.0;
            }
        }
        add(v, &self.jac, &jac.vals);
    }
}

/// v[position] += vals[entry] for each move, in order.
fn add(v: &mut [f64], moves: &[(usize, usize)], vals: &[f64]) {
    for &(k, at) in moves {
        v[at] += vals[k];
    }
}

//! Working sets: which inequality rows and step bounds a subproblem solution holds
//! as equalities, and where those rows sit in Clarabel's layout.

/// Which inequality rows and which step bounds a subproblem solution holds as
/// equalities: `rows[r]` for the r-th inequality row, `bounds[i]` = +1 (upper), −1
/// (lower) or 0 for variable i (fixed variables: 0).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ActiveSet {
    /// Active inequality rows.
    pub rows: Vec<bool>,
    /// Active bound per variable.
    pub bounds: Vec<i8>,
}

impl ActiveSet {
    /// Number of rows and bounds whose state differs between `self` and `other` (of
    /// the same layout).
    pub fn changes(&self, other: &ActiveSet) -> usize {
        let rows = self.rows.iter().zip(&other.rows).filter(|(a, b)| a != b);
        let bounds = self
            .bounds
            .iter()
            .zip(&other.bounds)
            .filter(|(a, b)| a != b);
        rows.count() + bounds.count()
    }

    /// Number of active rows and bounds.
    #[cfg(test)]
    pub fn size(&self) -> usize {
        self.rows.iter().filter(|&&a| a).count() + self.bounds.iter().filter(|&&b| b != 0).count()
    }
}

/// Where the subproblem's rows sit in Clarabel's layout (plain variant, no cone):
/// rows `[0, row_ineq0)` are always equalities (linearized equalities, fixed
/// variables, the lift row), then the inequality rows, then two bound rows per free
/// variable (upper `x ≤ b`, lower `−x ≤ b`).
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    /// Columns of the step (variables plus the lifted one).
    pub n_x: usize,
    /// Number of NLP variables (bound entries are per variable).
    pub n: usize,
    /// First inequality row.
    pub row_ineq0: usize,
    /// First bound row.
    pub row_bound0: usize,
    /// Free variables, in bound-row order.
    pub free: Vec<usize>,
}

impl Layout {
    pub(super) fn n_ineq(&self) -> usize {
        self.row_bound0 - self.row_ineq0
    }
    /// KKT constraint rows: the always-equal rows, the inequality rows, one per free
    /// variable.
    pub(super) fn n_c(&self) -> usize {
        self.row_bound0 + self.free.len()
    }

    /// The active set of a solution in Clarabel's layout: a row or bound is active
    /// where its multiplier exceeds its slack `s = b − A x`.
    pub fn active_from(&self, z: &[f64], s: &[f64]) -> ActiveSet {
        let rows = (0..self.n_ineq())
            .map(|r| z[self.row_ineq0 + r] > s[self.row_ineq0 + r])
            .collect();
        let mut bounds = vec![0i8; self.n];
        for (k, &i) in self.free.iter().enumerate() {
            let (up, lo) = (self.row_bound0 + 2 * k, self.row_bound0 + 2 * k + 1);
            let up_active = z[up] > s[up];
            let lo_active = z[lo] > s[lo];
            bounds[i] = match (up_active, lo_active) {
                (true, true) => {
                    if z[up] >= z[lo] {
                        1
                    } else {
                        -1
                    }
                }
                (true, false) => 1,
                (false, true) => -1,
                _ => 0,
            };
        }
        ActiveSet { rows, bounds }
    }
}

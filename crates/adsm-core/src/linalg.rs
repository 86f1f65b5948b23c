//! Sparse building blocks shared by the transcription, the convexification and the
//! subproblem solvers: entries recorded in a fixed order, CSC patterns with the
//! position of every entry, and the cached LDLᵀ factorization.

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};

/// Accumulates sparse entries in a fixed traversal order: the first pass records the
/// (row, col) pattern, every pass records values in the same order.
#[derive(Clone, Debug, Default)]
pub struct Entries {
    /// Row of each entry (recorded once).
    pub rows: Vec<usize>,
    /// Column of each entry (recorded once).
    pub cols: Vec<usize>,
    /// Values, refilled on every evaluation.
    pub vals: Vec<f64>,
    record: bool,
}

impl Entries {
    /// Begin a pass: record the pattern on the first, values on every pass.
    pub(crate) fn start(&mut self) {
        self.record = self.rows.is_empty();
        self.vals.clear();
    }
    /// Add one entry (its position is recorded on the first pass only).
    pub(crate) fn push(&mut self, r: usize, c: usize, v: f64) {
        if self.record {
            self.rows.push(r);
            self.cols.push(c);
        }
        self.vals.push(v);
    }
}

/// LDLᵀ of `m` (QDLDL) kept in `fact`: the first call orders and factors it with the
/// settings `opts` builds; later calls, on the same pattern, refill the values at the
/// positions `all` and refactor. True when the factorization succeeded and `check`
/// accepts it.
pub(crate) fn factor_cached(
    fact: &mut Option<QDLDLFactorisation<f64>>,
    m: &CscMatrix<f64>,
    all: &[usize],
    opts: impl FnOnce() -> QDLDLSettings<f64>,
    check: impl Fn(&QDLDLFactorisation<f64>) -> bool,
) -> bool {
    if let Some(f) = fact.as_mut() {
        f.update_values(all, &m.nzval);
        return f.refactor().is_ok() && check(f);
    }
    match QDLDLFactorisation::new(m, Some(opts())) {
        Ok(f) => {
            let ok = check(&f);
            *fact = Some(f);
            ok
        }
        Err(_) => false,
    }
}

/// Build a CSC pattern from (row, col) pairs; returns the matrix (zeros) and, for each
/// input pair, its position in `nzval`.
pub(crate) fn pattern(
    m: usize,
    n: usize,
    pairs: &[(usize, usize)],
) -> (CscMatrix<f64>, Vec<usize>) {
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    order.sort_by_key(|&k| (pairs[k].1, pairs[k].0));
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::new();
    let mut pos = vec![0usize; pairs.len()];
    let mut last: Option<(usize, usize)> = None;
    for &k in &order {
        let (r, c) = pairs[k];
        if last != Some((r, c)) {
            rowval.push(r);
            colptr[c + 1] += 1;
            last = Some((r, c));
        }
        pos[k] = rowval.len() - 1;
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    let nnz = rowval.len();
    (CscMatrix::new(m, n, colptr, rowval, vec![0.0; nnz]), pos)
}

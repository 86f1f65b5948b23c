//! Sparse building blocks shared by the transcription, the convexification and the
//! subproblem solvers: entries recorded in a fixed order, CSC patterns with the
//! position of every entry, and the cached LDLᵀ factorization (`ldl.rs`).

mod ldl;

pub(crate) use ldl::Ldl;

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::QDLDLSettings;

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

/// LDLᵀ of `m` kept in `fact`: the first call orders and factors it (QDLDL) with the
/// settings `opts` builds; later calls, on the same pattern, refill the values at the
/// positions `all` and refactor ([`Ldl`]). True when the factorization succeeded and
/// `check` accepts it.
pub(crate) fn factor_cached(
    fact: &mut Option<Ldl>,
    m: &CscMatrix<f64>,
    all: &[usize],
    opts: impl FnOnce() -> QDLDLSettings<f64>,
    check: impl Fn(&Ldl) -> bool,
) -> bool {
    if let Some(f) = fact.as_mut() {
        f.update_values(all, &m.nzval);
        return f.refactor() && check(f);
    }
    match Ldl::new(m, opts()) {
        Some(f) => {
            let ok = check(&f);
            *fact = Some(f);
            ok
        }
        None => false,
    }
}

/// y = K x for a symmetric K stored as its upper triangle. Row j of y collects its
/// column's own entries in a register (no earlier column reaches it), in the same
/// order as adding them to y[j] one by one.
pub(crate) fn sym_mul(k: &CscMatrix<f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..k.n {
        let xj = x[j];
        let (f, l) = (k.colptr[j], k.colptr[j + 1]);
        let mut acc = 0.0;
        for (&i, &v) in k.rowval[f..l].iter().zip(&k.nzval[f..l]) {
            if i == j {
                acc += v * xj;
            } else {
                y[i] += v * xj;
                acc += v * x[i];
            }
        }
        y[j] = acc;
    }
}

/// A factorization whose pivots can be divided by.
pub(crate) fn usable_pivots(f: &Ldl) -> bool {
    f.d().iter().all(|d| d.is_finite() && *d != 0.0)
}

/// (row, column) pairs of a pattern.
pub(crate) type Pairs = Vec<(usize, usize)>;

/// The first pairs of a KKT pattern `[P + diagonal, Aᵀ; A, ·]` in the upper
/// triangle: P's entries (upper triangle, its first `n` columns), the diagonal of the
/// first `n` columns, then each entry of A in a row that `row_at` places (its KKT
/// column, beyond n). Returns the pairs, the number of P's, and for each pair of A
/// (entry of A, row of A).
pub(crate) fn kkt_pairs(
    p: &CscMatrix<f64>,
    a: &CscMatrix<f64>,
    n: usize,
    row_at: impl Fn(usize) -> Option<usize>,
) -> (Pairs, usize, Pairs) {
    let mut pairs: Pairs = Vec::new();
    for j in 0..n {
        for k in p.colptr[j]..p.colptr[j + 1] {
            pairs.push((p.rowval[k], j));
        }
    }
    let n_p = pairs.len();
    pairs.extend((0..n).map(|j| (j, j)));
    let mut a_src = Vec::new();
    for j in 0..n {
        for k in a.colptr[j]..a.colptr[j + 1] {
            let r = a.rowval[k];
            if let Some(col) = row_at(r) {
                a_src.push((k, r));
                pairs.push((j, col));
            }
        }
    }
    (pairs, n_p, a_src)
}

/// Build a CSC pattern from (row, col) pairs; returns the matrix (zeros) and, for each
/// input pair, its position in `nzval`. Pairs are bucketed by column (a counting
/// sort) and each column's rows sorted: O(nnz + n) plus the short per-column sorts,
/// where one sort of all pairs by (col, row) took 10–15 % of a warm solve.
pub(crate) fn pattern(
    m: usize,
    n: usize,
    pairs: &[(usize, usize)],
) -> (CscMatrix<f64>, Vec<usize>) {
    let mut start = vec![0usize; n + 1];
    for &(_, c) in pairs {
        start[c + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    let mut order = vec![0usize; pairs.len()];
    let mut next = start.clone();
    for (k, &(_, c)) in pairs.iter().enumerate() {
        order[next[c]] = k;
        next[c] += 1;
    }
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(pairs.len());
    let mut pos = vec![0usize; pairs.len()];
    for c in 0..n {
        let col = &mut order[start[c]..start[c + 1]];
        // (equal rows share one position, so their order does not matter)
        col.sort_unstable_by_key(|&k| pairs[k].0);
        let mut last: Option<usize> = None;
        for &k in col.iter() {
            let r = pairs[k].0;
            if last != Some(r) {
                rowval.push(r);
                last = Some(r);
            }
            pos[k] = rowval.len() - 1;
        }
        colptr[c + 1] = rowval.len();
    }
    let nnz = rowval.len();
    (CscMatrix::new(m, n, colptr, rowval, vec![0.0; nnz]), pos)
}

#[cfg(test)]
mod tests {
    use super::pattern;

    /// Every pair lands on an entry with its own row and column; each column's rows
    /// are strictly increasing (duplicates share an entry); nothing else is stored.
    #[test]
    fn pattern_places_every_pair_once_in_sorted_columns() {
        let mut state = 7u64;
        let mut next = |m: usize| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize % m
        };
        let (m, n) = (40, 30);
        let mut pairs: Vec<(usize, usize)> = (0..500).map(|_| (next(m), next(n))).collect();
        pairs.push(pairs[3]);
        let (csc, pos) = pattern(m, n, &pairs);
        assert_eq!(csc.colptr.len(), n + 1);
        for c in 0..n {
            let rows = &csc.rowval[csc.colptr[c]..csc.colptr[c + 1]];
            assert!(rows.windows(2).all(|w| w[0] < w[1]), "column {c}: {rows:?}");
        }
        for (k, &(r, c)) in pairs.iter().enumerate() {
            let p = pos[k];
            assert!(
                csc.colptr[c] <= p && p < csc.colptr[c + 1],
                "pair {k}: column"
            );
            assert_eq!(csc.rowval[p], r, "pair {k}: row");
        }
        let mut distinct = pairs.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(csc.rowval.len(), distinct.len());
    }
}

//! The fixed part of a [`super::Convexifier`]: the model's pattern and each term's
//! position in it (the inertia tests' ordering and symbolic analysis are kept by
//! `linalg::Ldl`, per pattern). It depends only on
//! the Hessian's, the norm curvature's and the Jacobian's patterns, so it is built
//! once per pattern and shared by every solve on it (a sweep's, a grid's, a fit's):
//! building it was ~9 % of a warm re-solve. The shared data are a function of the
//! patterns alone, so results do not depend on which solve built them.

use crate::linalg::{pattern, Entries};
use clarabel::algebra::CscMatrix;
use std::sync::{Arc, Mutex};

/// Structures kept (the most recently used ones; a sweep or a grid uses one or two).
const KEPT: usize = 8;

static KEPT_STRUCTURES: Mutex<Vec<Arc<Structure>>> = Mutex::new(Vec::new());

/// The patterns a structure is built from.
#[derive(PartialEq)]
struct Key {
    n: usize,
    hess: (Vec<usize>, Vec<usize>),
    norm: (Vec<usize>, Vec<usize>),
    jac: (Vec<usize>, Vec<usize>),
}

impl Key {
    fn matches(&self, n: usize, hess: &Entries, norm: &Entries, jac: &Entries) -> bool {
        self.n == n
            && self.hess.0 == hess.rows
            && self.hess.1 == hess.cols
            && self.norm.0 == norm.rows
            && self.norm.1 == norm.cols
            && self.jac.0 == jac.rows
            && self.jac.1 == jac.cols
    }
}

/// The model's pattern and the positions of its terms (Hessian entries, norm
/// entries, outer products, diagonal, in that order).
pub(super) struct Structure {
    key: Key,
    /// n, plus one for the lifted variable of J_f's norm.
    pub n_p: usize,
    /// Rows of the Jacobian.
    pub n_rows: usize,
    /// per outer-product entry: (row, jacobian entry a, jacobian entry b, column a,
    /// column b)
    pub pairs: Vec<(usize, usize, usize, usize, usize)>,
    /// The same outer-product entries compactly, for summing them once per iteration:
    /// (row, Jacobian entry a, Jacobian entry b, position in `csc`), 16 bytes each
    /// where `pairs` and `pos` take 48 (72k entries at the default mesh).
    pub outer: Vec<[u32; 4]>,
    /// Per term: its position in `csc`.
    pub pos: Vec<usize>,
    /// The model's upper triangle (values zero).
    pub csc: CscMatrix<f64>,
    /// Row and column of each position of `csc` (CSC order).
    pub rows: Vec<usize>,
    pub cols: Vec<usize>,
}

impl Structure {
    /// Rows and columns of the Hessian entries.
    pub fn hess(&self) -> (&[usize], &[usize]) {
        (&self.key.hess.0, &self.key.hess.1)
    }

    /// Rows and columns of the norm entries.
    pub fn norm(&self) -> (&[usize], &[usize]) {
        (&self.key.norm.0, &self.key.norm.1)
    }

    fn build(n: usize, hess: &Entries, norm: &Entries, jac: &Entries) -> Structure {
        let n_p = if norm.rows.is_empty() { n } else { n + 1 };
        let n_rows = jac.rows.iter().copied().max().map(|r| r + 1).unwrap_or(0);
        let mut by_row: Vec<Vec<usize>> = vec![Vec::new(); n_rows];
        for (k, &r) in jac.rows.iter().enumerate() {
            by_row[r].push(k);
        }
        let n_pairs: usize = by_row.iter().map(|ks| ks.len() * (ks.len() + 1) / 2).sum();
        let mut pairs = Vec::with_capacity(n_pairs);
        let mut pp: Vec<(usize, usize)> =
            Vec::with_capacity(hess.rows.len() + norm.rows.len() + n_pairs + n);
        pp.extend(hess.rows.iter().zip(&hess.cols).map(|(&r, &c)| (r, c)));
        pp.extend(norm.rows.iter().zip(&norm.cols).map(|(&r, &c)| (r, c)));
        for (r, ks) in by_row.iter().enumerate() {
            for (ia, &ka) in ks.iter().enumerate() {
                for &kb in &ks[ia..] {
                    let (ca, cb) = (jac.cols[ka], jac.cols[kb]);
                    pp.push((ca.min(cb), ca.max(cb)));
                    pairs.push((r, ka, kb, ca, cb));
                }
            }
        }
        pp.extend((0..n).map(|i| (i, i)));
        // (the lifted variable's diagonal (n, n) is among the norm entries)
        let (csc, pos) = pattern(n_p, n_p, &pp);
        let p0 = hess.rows.len() + norm.rows.len();
        let small = |v: usize| u32::try_from(v).expect("outer-product indices fit in u32");
        let outer = pairs
            .iter()
            .zip(&pos[p0..])
            .map(|(&(r, ka, kb, _, _), &q)| [small(r), small(ka), small(kb), small(q)])
            .collect();
        let nnz = csc.nzval.len();
        let (mut rows, mut cols) = (Vec::with_capacity(nnz), Vec::with_capacity(nnz));
        for c in 0..n_p {
            for p in csc.colptr[c]..csc.colptr[c + 1] {
                rows.push(csc.rowval[p]);
                cols.push(c);
            }
        }
        Structure {
            key: Key {
                n,
                hess: (hess.rows.clone(), hess.cols.clone()),
                norm: (norm.rows.clone(), norm.cols.clone()),
                jac: (jac.rows.clone(), jac.cols.clone()),
            },
            n_p,
            n_rows,
            pairs,
            outer,
            pos,
            csc,
            rows,
            cols,
        }
    }
}

/// The structure of these patterns: a kept one, or a new one (then kept).
pub(super) fn structure(n: usize, hess: &Entries, norm: &Entries, jac: &Entries) -> Arc<Structure> {
    let find = |kept: &mut Vec<Arc<Structure>>| {
        let i = kept
            .iter()
            .position(|s| s.key.matches(n, hess, norm, jac))?;
        let s = kept.remove(i);
        kept.insert(0, s.clone());
        Some(s)
    };
    // (a poisoned lock only means another thread panicked mid-update of a plain
    // list: its entries are whole, so the list is used as it is)
    let lock = || KEPT_STRUCTURES.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(s) = find(&mut lock()) {
        return s;
    }
    // built outside the lock; where two threads build the same one, both are equal
    let s = Arc::new(Structure::build(n, hess, norm, jac));
    let mut kept = lock();
    if let Some(k) = find(&mut kept) {
        return k;
    }
    kept.insert(0, s.clone());
    kept.truncate(KEPT);
    s
}

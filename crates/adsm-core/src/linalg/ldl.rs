//! A sparse LDLᵀ whose symbolic work is done once: QDLDL's up-looking factorization,
//! with its ordering, its pattern of L and each row's elimination order recorded at
//! the first factorization, so that a refactorization with new values (every
//! interior-point iteration, every inertia test, every active-set round) only does
//! the arithmetic.
//!
//! QDLDL (Clarabel's) walks the elimination tree for every row of every
//! factorization to find the row's pattern, and rewrites L's row indices each time;
//! on the subproblems' KKT systems that bookkeeping was about a quarter of a
//! factorization (1547 unknowns, 22k entries in L: 290 µs against 215 µs here,
//! measured on a stored interior-point matrix). The first factorization is QDLDL's
//! own (its AMD ordering or the given one, its checks); [`Ldl`] then repeats exactly
//! its arithmetic, in its order: the same L and D to the bit, and the same solves
//! (tested against QDLDL in this file).
//!
//! The symbolic part (ordering, permuted pattern, L's pattern, elimination orders)
//! depends only on the matrix's pattern and the settings, so the most recent ones
//! are kept ([`SYMBOLIC_CACHE`] of them) and shared by every factorization of the
//! same pattern, in this solve and the next: a warm re-solve spent 12 % of its time
//! in the first factorization of its structures (AMD, QDLDL's symbolic analysis,
//! the elimination orders). A factorization from a kept analysis starts with
//! [`Ldl::refactor`], the same arithmetic as QDLDL's first factorization.
//!
//! Where consecutive columns of L nest (a supernode: each column's rows are the
//! next column followed by its rows), a row's eliminations from them and the
//! forward solve's updates by them visit the rows they share once, with each entry
//! still receiving its updates in QDLDL's order ([`Step`]): the same bits, with
//! 21k column loops of ~8 entries cut to 9k per interior-point factorization.

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};
use std::sync::{Arc, Mutex};

/// How many symbolic analyses are kept (the most recently used): a solve's
/// structures (interior-point systems plain and elastic, with and without J_f's cone,
/// the active-set systems, the inertia tests' model) on a few meshes.
const SYMBOLIC_CACHE: usize = 16;

/// What one symbolic analysis depends on: the pattern (upper triangle) and the
/// settings that change the factors.
#[derive(PartialEq)]
struct Key {
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    perm: Option<Vec<usize>>,
    signs: Option<Vec<i8>>,
    /// regularize_enable, and the bits of eps, delta and the AMD dense scale.
    settings: (bool, u64, u64, u64),
}

impl Key {
    fn of(m: &CscMatrix<f64>, opts: &QDLDLSettings<f64>) -> Key {
        Key {
            colptr: m.colptr.clone(),
            rowval: m.rowval.clone(),
            perm: opts.perm.clone(),
            signs: opts.Dsigns.clone(),
            settings: (
                opts.regularize_enable,
                opts.regularize_eps.to_bits(),
                opts.regularize_delta.to_bits(),
                opts.amd_dense_scale.to_bits(),
            ),
        }
    }
}

/// The symbolic analysis of one pattern: everything but the values.
struct Symbolic {
    key: Key,
    n: usize,
    /// The ordering: row i of the permuted matrix is row `perm[i]` of the input.
    perm: Vec<usize>,
    /// The permuted upper triangle P·A·Pᵀ, its columns in QDLDL's entry order.
    ap: Vec<usize>,
    ai: Vec<usize>,
    /// Position in the permuted values of each input entry.
    map: Vec<usize>,
    /// L's pattern (unit lower triangular, diagonal not stored) by columns.
    lp: Vec<usize>,
    li: Vec<usize>,
    /// Row k's eliminations, in QDLDL's order, in groups: `steps[sp[k]..sp[k + 1]]`
    /// (see [`Step`]).
    sp: Vec<usize>,
    steps: Vec<Step>,
    /// The forward solve's columns in groups `(first column, size)`: consecutive
    /// columns c, c + 1, … where each one's rows are the next column followed by
    /// the next column's rows (a supernode).
    fwd: Vec<(usize, usize)>,
    /// Expected pivot signs (permuted) and the dynamic regularization, where enabled.
    regularize: Option<(Vec<i8>, f64, f64)>,
}

/// The kept analyses, most recently used last.
static KEPT: Mutex<Vec<Arc<Symbolic>>> = Mutex::new(Vec::new());

/// The kept analysis for `key`, moved to the most recent place.
fn kept(key: &Key) -> Option<Arc<Symbolic>> {
    let mut kept = KEPT.lock().unwrap_or_else(|e| e.into_inner());
    let at = kept.iter().position(|s| s.key == *key)?;
    let sym = kept.remove(at);
    kept.push(sym.clone());
    Some(sym)
}

fn keep(sym: Arc<Symbolic>) {
    let mut kept = KEPT.lock().unwrap_or_else(|e| e.into_inner());
    kept.retain(|s| s.key != sym.key);
    kept.push(sym);
    if kept.len() > SYMBOLIC_CACHE {
        kept.remove(0);
    }
}

/// An LDLᵀ factorization of a symmetric matrix given by its upper triangle, for one
/// pattern: refactor after [`Ldl::update_values`], solve with the last factors.
pub(crate) struct Ldl {
    sym: Arc<Symbolic>,
    /// The permuted values.
    ax: Vec<f64>,
    lx: Vec<f64>,
    d: Vec<f64>,
    dinv: Vec<f64>,
    /// Work vector of length n.
    y: Vec<f64>,
}

/// QDLDL's permutation of the upper triangle (`permute_symmetric`): the upper
/// triangle of P·A·Pᵀ for the inverse permutation `iperm`, entries in each column in
/// the order QDLDL stores them, and the position of each input entry.
fn permute_upper(a: &CscMatrix<f64>, iperm: &[usize]) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let n = a.n;
    let upper = |k: usize, col: usize| a.rowval[k] <= col;
    let mut count = vec![0usize; n];
    for col in 0..n {
        for k in a.colptr[col]..a.colptr[col + 1] {
            if upper(k, col) {
                count[iperm[a.rowval[k]].max(iperm[col])] += 1;
            }
        }
    }
    let mut ap = vec![0usize; n + 1];
    for j in 0..n {
        ap[j + 1] = ap[j] + count[j];
    }
    let mut next = ap[..n].to_vec();
    let mut ai = vec![0usize; ap[n]];
    let mut map = vec![usize::MAX; a.nzval.len()];
    for col in 0..n {
        let cp = iperm[col];
        for k in a.colptr[col]..a.colptr[col + 1] {
            if upper(k, col) {
                let rp = iperm[a.rowval[k]];
                let c = cp.max(rp);
                ai[next[c]] = cp.min(rp);
                map[k] = next[c];
                next[c] += 1;
            }
        }
    }
    (ap, ai, map)
}

/// Each row's eliminations in QDLDL's order (its `_factor_inner`, symbolic part),
/// for the permuted pattern (`ap`, `ai`) and L's column starts `lp`: returns the row
/// starts and the (column, position in L) pairs, and checks them against L's rows.
fn elimination_order(
    ap: &[usize],
    ai: &[usize],
    lp: &[usize],
    li: &[usize],
) -> (Vec<usize>, Vec<(usize, usize)>) {
    let n = ap.len() - 1;
    const NONE: usize = usize::MAX;
    // the elimination tree (QDLDL's `_etree`)
    let mut work = vec![0usize; n];
    let mut etree = vec![NONE; n];
    for j in 0..n {
        work[j] = j;
        for &r in &ai[ap[j]..ap[j + 1]] {
            let mut i = r;
            while work[i] != j {
                if etree[i] == NONE {
                    etree[i] = j;
                }
                work[i] = j;
                i = etree[i];
            }
        }
    }
    let mut marked = vec![false; n];
    let (mut y_idx, mut path) = (vec![0usize; n], vec![0usize; n]);
    let mut next_in_col: Vec<usize> = lp[..n].to_vec();
    let mut rp = vec![0usize; n + 1];
    let mut order = Vec::with_capacity(li.len());
    for k in 1..n {
        let mut nnz_y = 0;
        for &b in &ai[ap[k]..ap[k + 1]] {
            if b == k || marked[b] {
                continue;
            }
            marked[b] = true;
            path[0] = b;
            let mut len = 1;
            let mut up = etree[b];
            while up != NONE && up < k && !marked[up] {
                marked[up] = true;
                path[len] = up;
                up = etree[up];
                len += 1;
            }
            while len != 0 {
                len -= 1;
                y_idx[nnz_y] = path[len];
                nnz_y += 1;
            }
        }
        for &c in y_idx[..nnz_y].iter().rev() {
            debug_assert_eq!(li[next_in_col[c]], k, "L's pattern");
            order.push((c, next_in_col[c]));
            next_in_col[c] += 1;
            marked[c] = false;
        }
        rp[k + 1] = order.len();
    }
    (rp, order)
}

/// The largest group of columns eliminated in one pass over their shared rows.
const MAX_GROUP: usize = 12;

// `by_group!`'s arms cover exactly 1 ..= MAX_GROUP.
const _: () = assert!(MAX_GROUP == 12);

/// Call the group kernel `$f::<G>` for the group size `$g` (1 ..= [`MAX_GROUP`]),
/// which the kernels take as a constant so that their loops over the group unroll.
macro_rules! by_group {
    ($g:expr, $f:ident($($arg:expr),*)) => {
        match $g {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            9 => $f::<9>($($arg),*),
            10 => $f::<10>($($arg),*),
            11 => $f::<11>($($arg),*),
            _ => $f::<12>($($arg),*),
        }
    };
}

/// G consecutive eliminations of one row k from columns c0, c0 + 1, …, c0 + G − 1
/// of L, where each column's rows above k are the next column followed by the next
/// column's rows above k (within a supernode, or where the pattern nests so in
/// this row). The group's arithmetic is QDLDL's, operation for operation on every
/// entry (each y[r] still receives its updates in column order), but the rows they
/// share are visited once, not G times: the columns of these systems hold ~8
/// entries each, and the grouped factorization takes 10–15 % less time at
/// alpha = 0 (a third less with J_f's cone, with [`shared_contiguous`]).
#[derive(Clone, Copy)]
struct Step {
    c0: usize,
    g: usize,
    /// The position in L of the entry (k, c0 + G − 1).
    at: usize,
}

/// True where column `c` holds column `c + 1`'s rows below its first `len_next`
/// (from `lp[c + 1]`), preceded by row c + 1 itself: `len_c = len_next + 1`.
fn nests(lp: &[usize], li: &[usize], c: usize, len_c: usize, len_next: usize) -> bool {
    let (f, g) = (lp[c], lp[c + 1]);
    len_c == len_next + 1 && li[f] == c + 1 && li[f + 1..f + len_c] == li[g..g + len_next]
}

/// Row k's eliminations `order[rp[k]..rp[k + 1]]` in groups (`sp`, `steps`).
fn group_steps(
    rp: &[usize],
    order: &[(usize, usize)],
    lp: &[usize],
    li: &[usize],
) -> (Vec<usize>, Vec<Step>) {
    let n = rp.len() - 1;
    let mut sp = vec![0usize; n + 1];
    let mut steps = Vec::with_capacity(order.len());
    for k in 0..n {
        let row = &order[rp[k]..rp[k + 1]];
        let mut j = 0;
        while j < row.len() {
            let mut g = 1;
            while g < MAX_GROUP && j + g < row.len() {
                let ((cp, atp), (cn, atn)) = (row[j + g - 1], row[j + g]);
                if cn != cp + 1 || !nests(lp, li, cp, atp - lp[cp], atn - lp[cn]) {
                    break;
                }
                g += 1;
            }
            steps.push(Step {
                c0: row[j].0,
                g,
                at: row[j + g - 1].1,
            });
            j += g;
        }
        sp[k + 1] = steps.len();
    }
    (sp, steps)
}

/// The forward solve's column groups (see `Symbolic::fwd`).
fn group_columns(lp: &[usize], li: &[usize]) -> Vec<(usize, usize)> {
    let n = lp.len() - 1;
    let mut fwd = Vec::new();
    let mut c = 0;
    while c < n {
        let mut g = 1;
        while g < MAX_GROUP && c + g < n {
            let last = c + g - 1;
            if !nests(
                lp,
                li,
                last,
                lp[last + 1] - lp[last],
                lp[last + 2] - lp[last + 1],
            ) {
                break;
            }
            g += 1;
        }
        fwd.push((c, g));
        c += g;
    }
    fwd
}

/// The first of `rows` where they are consecutive (ascending and distinct, so
/// consecutive exactly when they span their count): half the shared updates of
/// the interior point's systems at (40, 80), a third at the default mesh.
#[inline(always)]
fn contiguous(rows: &[usize]) -> Option<usize> {
    match (rows.first(), rows.last()) {
        (Some(&a), Some(&b)) if b - a + 1 == rows.len() => Some(a),
        _ => None,
    }
}

/// The shared rows' updates of a group where those rows are consecutive: `y[i] −=
/// L[·, j]·v[j]` for j in order, on slices the compiler can vectorize (the same
/// operations on every entry as the indexed loop).
#[inline(always)]
fn shared_contiguous<const G: usize>(lx: &[f64], start: &[usize; G], v: &[f64; G], y: &mut [f64]) {
    let m = y.len();
    let cols: [&[f64]; G] = std::array::from_fn(|j| &lx[start[j]..start[j] + m]);
    for (i, yi) in y.iter_mut().enumerate() {
        let mut t = *yi;
        for j in 0..G {
            t -= cols[j][i] * v[j];
        }
        *yi = t;
    }
}

/// The shared rows' updates of a group: `y[rows[i]] −= L[·, j]·v[j]` for j in order,
/// column j's entries from `start[j]`; on slices where the rows are consecutive.
///
/// # Safety
///
/// `start[j] + rows.len() ≤ lx.len()` for every j, and every row is below
/// `y.len()`.
#[inline(always)]
unsafe fn shared_rows<const G: usize>(
    lx: &[f64],
    start: &[usize; G],
    v: &[f64; G],
    rows: &[usize],
    y: &mut [f64],
) {
    if let Some(r0) = contiguous(rows) {
        shared_contiguous::<G>(lx, start, v, &mut y[r0..r0 + rows.len()]);
        return;
    }
    for (i, &r) in rows.iter().enumerate() {
        // SAFETY: the function's contract. This loop is the factorization's
        // arithmetic.
        unsafe {
            let mut t = *y.get_unchecked(r);
            for j in 0..G {
                t -= *lx.get_unchecked(start[j] + i) * v[j];
            }
            *y.get_unchecked_mut(r) = t;
        }
    }
}

/// The updates within a group of `G` columns from `c0` (column c0 + j's first
/// G − 1 − j rows are the group's later columns), in column order; returns each
/// column's value of `y` once its earlier columns have updated it.
#[inline(always)]
fn triangle<const G: usize>(lx: &[f64], first: &[usize; G], y: &mut [f64], c0: usize) -> [f64; G] {
    let mut ys = [0.0; G];
    for j in 0..G {
        let yc = y[c0 + j];
        ys[j] = yc;
        for t in 0..G - 1 - j {
            y[c0 + j + 1 + t] -= lx[first[j] + t] * yc;
        }
    }
    ys
}

/// Eliminate one group of `G` columns (a [`Step`]) from row k's work vector `y`,
/// writing the row's entries of L and updating its pivot `dk`.
#[inline(always)]
fn eliminate<const G: usize>(
    lx: &mut [f64],
    li: &[usize],
    lp: &[usize],
    dinv: &[f64],
    y: &mut [f64],
    dk: &mut f64,
    step: Step,
) {
    let c0 = step.c0;
    let first: [usize; G] = std::array::from_fn(|j| lp[c0 + j]);
    // the rows the group shares, above k: column c0 + G − 1's
    let m = step.at - first[G - 1];
    let ys = triangle::<G>(lx, &first, y, c0);
    for (j, &yc) in ys.iter().enumerate() {
        let l = yc * dinv[c0 + j];
        lx[first[j] + (G - 1 - j) + m] = l;
        *dk -= yc * l;
        y[c0 + j] = 0.0;
    }
    let start: [usize; G] = std::array::from_fn(|j| first[j] + (G - 1 - j));
    // SAFETY: every row index of L is below n = y.len() (asserted in `new`; the
    // pattern never changes), and start[j] + m is column j's entry of row k, a
    // position in L, because the group's columns nest (checked in `group_steps`).
    unsafe { shared_rows::<G>(lx, &start, &ys, &li[first[G - 1]..step.at], y) };
}

/// The forward solve's update of `x` by one group of `G` columns from `c0`.
#[inline(always)]
fn forward<const G: usize>(lx: &[f64], li: &[usize], lp: &[usize], x: &mut [f64], c0: usize) {
    let first: [usize; G] = std::array::from_fn(|j| lp[c0 + j]);
    let xs = triangle::<G>(lx, &first, x, c0);
    let start: [usize; G] = std::array::from_fn(|j| first[j] + (G - 1 - j));
    // SAFETY: row indices of L are below n = x.len(), and start[j] + m ends column
    // j, by the nesting checked in `group_columns`.
    unsafe { shared_rows::<G>(lx, &start, &xs, &li[first[G - 1]..lp[c0 + G]], x) };
}

impl Ldl {
    /// Order and factor `m` (upper triangle) with `opts`: from the kept analysis of
    /// its pattern, or by QDLDL, whose analysis is then kept. `None` where the
    /// factorization fails (structure, zero pivot).
    pub(crate) fn new(m: &CscMatrix<f64>, opts: QDLDLSettings<f64>) -> Option<Ldl> {
        let key = Key::of(m, &opts);
        if let Some(sym) = kept(&key) {
            let mut f = Ldl::numeric(sym, m);
            return f.refactor().then_some(f);
        }
        let regularize = opts.regularize_enable.then(|| {
            let signs = opts.Dsigns.clone().unwrap_or_else(|| vec![1; m.n]);
            (signs, opts.regularize_eps, opts.regularize_delta)
        });
        let q = QDLDLFactorisation::new(m, Some(opts)).ok()?;
        let n = m.n;
        let perm = q.perm.clone();
        let mut iperm = vec![0usize; n];
        for (i, &p) in perm.iter().enumerate() {
            iperm[p] = i;
        }
        let (ap, ai, map) = permute_upper(m, &iperm);
        let (rp, order) = elimination_order(&ap, &ai, &q.L.colptr, &q.L.rowval);
        let (sp, steps) = group_steps(&rp, &order, &q.L.colptr, &q.L.rowval);
        let fwd = group_columns(&q.L.colptr, &q.L.rowval);
        // the invariant the unchecked indexing below relies on
        assert!(
            q.L.rowval.iter().all(|&r| r < n) && q.L.colptr[n] == q.L.rowval.len(),
            "L's row indices within the matrix"
        );
        let regularize =
            regularize.map(|(s, eps, delta)| (perm.iter().map(|&p| s[p]).collect(), eps, delta));
        let sym = Arc::new(Symbolic {
            key,
            n,
            ap,
            ai,
            map,
            sp,
            steps,
            fwd,
            regularize,
            lp: q.L.colptr,
            li: q.L.rowval,
            perm,
        });
        keep(sym.clone());
        let mut f = Ldl::numeric(sym, m);
        f.lx = q.L.nzval;
        f.d = q.D;
        f.dinv = q.Dinv;
        Some(f)
    }

    /// Zero factors on analysis `sym`, with `m`'s values (its upper triangle)
    /// permuted in.
    fn numeric(sym: Arc<Symbolic>, m: &CscMatrix<f64>) -> Ldl {
        let (n, nl) = (sym.n, sym.li.len());
        let mut ax = vec![0.0; sym.ai.len()];
        for (&q, &v) in sym.map.iter().zip(&m.nzval) {
            if q != usize::MAX {
                ax[q] = v;
            }
        }
        Ldl {
            sym,
            ax,
            lx: vec![0.0; nl],
            d: vec![0.0; n],
            dinv: vec![0.0; n],
            y: vec![0.0; n],
        }
    }

    /// The pivots D (in the factored order).
    pub(crate) fn d(&self) -> &[f64] {
        &self.d
    }

    /// Set the input entries `indices` (positions in the matrix first factored) to
    /// `values`.
    pub(crate) fn update_values(&mut self, indices: &[usize], values: &[f64]) {
        for (&k, &v) in indices.iter().zip(values) {
            self.ax[self.sym.map[k]] = v;
        }
    }

    /// Factor the current values. False at a zero pivot (the factors are then not
    /// usable).
    pub(crate) fn refactor(&mut self) -> bool {
        let sym = &*self.sym;
        let y = &mut self.y;
        y.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..sym.n {
            let mut dk = 0.0;
            for p in sym.ap[k]..sym.ap[k + 1] {
                let b = sym.ai[p];
                if b == k {
                    dk = self.ax[p];
                } else {
                    y[b] = self.ax[p];
                }
            }
            let (lx, li, lp, dinv) = (&mut self.lx[..], &sym.li[..], &sym.lp[..], &self.dinv[..]);
            for &step in &sym.steps[sym.sp[k]..sym.sp[k + 1]] {
                let d = &mut dk;
                by_group!(step.g, eliminate(lx, li, lp, dinv, y, d, step));
            }
            if let Some((signs, eps, delta)) = &sym.regularize {
                let sign = f64::from(signs[k]);
                if dk * sign < *eps {
                    dk = delta * sign;
                }
            }
            if dk == 0.0 {
                return false;
            }
            self.d[k] = dk;
            self.dinv[k] = 1.0 / dk;
        }
        true
    }

    /// Solve with the last factors, in place (QDLDL's order of operations).
    pub(crate) fn solve(&mut self, b: &mut [f64]) {
        let sym = &*self.sym;
        let x = &mut self.y;
        for (xi, &p) in x.iter_mut().zip(&sym.perm) {
            *xi = b[p];
        }
        let (lx, li, lp) = (&self.lx[..], &sym.li[..], &sym.lp[..]);
        for &(c0, g) in &sym.fwd {
            by_group!(g, forward(lx, li, lp, x, c0));
        }
        for i in (0..sym.n).rev() {
            let (f, l) = (sym.lp[i], sym.lp[i + 1]);
            let mut s = 0.0;
            for (lx, &r) in self.lx[f..l].iter().zip(&sym.li[f..l]) {
                // SAFETY: as above.
                s += lx * unsafe { *x.get_unchecked(r) };
            }
            x[i] *= self.dinv[i];
            x[i] -= s;
        }
        for (xi, &p) in x.iter().zip(&sym.perm) {
            b[p] = *xi;
        }
        x.iter_mut().for_each(|v| *v = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::pattern;
    use clarabel::qdldl::QDLDLSettingsBuilder;

    /// A random quasi-definite KKT matrix `[H + I, Aᵀ; A, −δI]` (upper triangle) of
    /// `n` + `m` unknowns, with a dense border column like T_DS's, values from `seed`.
    fn kkt(n: usize, m: usize, seed: u64) -> CscMatrix<f64> {
        quasi_definite(n, m, seed, (|j| j.saturating_sub(2)..j, 3.0), |r| {
            vec![r % n, (r + 1) % n, (3 * r + 2) % n, n - 1]
        })
    }

    /// A quasi-definite KKT matrix of dense 5 × 5 blocks along the diagonal, each
    /// coupled to the next, and `m` rows each on one whole block: its L has
    /// supernodes, so that the grouped eliminations and forward solves are used.
    fn blocked_kkt(n: usize, m: usize, seed: u64) -> CscMatrix<f64> {
        quasi_definite(
            n,
            m,
            seed,
            (|j| (j - j % 5).saturating_sub(1)..j, 6.0),
            |r| (5 * (r % (n / 5))..5 * (r % (n / 5)) + 5).collect(),
        )
    }

    /// `[H, Aᵀ; A, −D]` (upper triangle) of `n` + `m` unknowns, values from `seed`:
    /// column j of H has rows `h.0(j)` and the diagonal `h.1` plus noise, row r of A
    /// the columns `a(r)`, and D is 1e-3 plus noise.
    fn quasi_definite(
        n: usize,
        m: usize,
        seed: u64,
        h: (impl Fn(usize) -> std::ops::Range<usize>, f64),
        a: impl Fn(usize) -> Vec<usize>,
    ) -> CscMatrix<f64> {
        let mut u = crate::testing::uniform(seed);
        let mut rnd = move || 0.5 * u();
        let (mut pairs, mut vals) = (Vec::new(), Vec::new());
        for j in 0..n {
            for i in h.0(j) {
                pairs.push((i, j));
                vals.push(rnd());
            }
            pairs.push((j, j));
            vals.push(h.1 + rnd());
        }
        for r in 0..m {
            for j in a(r) {
                pairs.push((j, n + r));
                vals.push(rnd());
            }
            pairs.push((n + r, n + r));
            vals.push(-1e-3 * (1.0 + rnd().abs()));
        }
        let (mut k, pos) = pattern(n + m, n + m, &pairs);
        for (&q, &v) in pos.iter().zip(&vals) {
            k.nzval[q] += v;
        }
        k
    }

    fn settings(n: usize, m: usize, perm: Option<Vec<usize>>) -> QDLDLSettings<f64> {
        let signs: Vec<i8> = (0..n + m).map(|i| if i < n { 1 } else { -1 }).collect();
        let mut b = QDLDLSettingsBuilder::default();
        b.Dsigns(signs)
            .regularize_enable(true)
            .regularize_eps(1e-13)
            .regularize_delta(2e-7);
        if let Some(p) = perm {
            b.perm(p);
        }
        b.build().expect("settings")
    }

    fn same(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// Refactorizations with new values give QDLDL's L, D and solves to the bit, with
    /// AMD's ordering and with a given one, and a pivot regularized by the signs.
    /// Both on a matrix without supernodes and on one whose eliminations and forward
    /// solves go in groups.
    #[test]
    fn refactorizations_equal_qdldl_to_the_bit() {
        let (n, m) = (40, 25);
        type Make = fn(usize, usize, u64) -> CscMatrix<f64>;
        for (make, grouped) in [(kkt as Make, false), (blocked_kkt as Make, true)] {
            equal_qdldl_to_the_bit(n, m, make, grouped);
        }
    }

    fn equal_qdldl_to_the_bit(
        n: usize,
        m: usize,
        make: fn(usize, usize, u64) -> CscMatrix<f64>,
        grouped: bool,
    ) {
        let first = make(n, m, 1);
        let all: Vec<usize> = (0..first.nzval.len()).collect();
        let reversed: Vec<usize> = (0..n + m).rev().collect();
        for perm in [None, Some(reversed)] {
            let mut q =
                QDLDLFactorisation::new(&first, Some(settings(n, m, perm.clone()))).expect("qdldl");
            let mut f = Ldl::new(&first, settings(n, m, perm)).expect("ldl");
            assert_eq!(f.sym.perm, q.perm);
            if grouped {
                assert!(
                    f.sym.steps.iter().any(|s| s.g >= 3),
                    "eliminations in groups"
                );
                assert!(
                    f.sym.fwd.iter().any(|&(_, g)| g >= 3),
                    "forward solve in groups"
                );
            }
            for seed in 2..6 {
                let mut next = make(n, m, seed);
                if seed == 3 {
                    // a primal pivot of the wrong sign: regularized to 2e-7 by both
                    next.nzval[0] = -100.0;
                }
                q.update_values(&all, &next.nzval);
                q.refactor().expect("qdldl refactor");
                f.update_values(&all, &next.nzval);
                assert!(f.refactor());
                assert!(same(&f.lx, &q.L.nzval), "L, seed {seed}");
                assert!(same(f.d(), &q.D), "D, seed {seed}");
                let b: Vec<f64> = (0..n + m).map(|i| (i as f64).sin()).collect();
                let (mut xq, mut xf) = (b.clone(), b.clone());
                q.solve(&mut xq);
                f.solve(&mut xf);
                assert!(same(&xf, &xq), "solve, seed {seed}");
                assert_eq!(q.regularize_count() > 0, seed == 3, "seed {seed}");
            }
        }
    }

    /// A factorization from a kept analysis (the same pattern and settings again)
    /// equals QDLDL's first factorization of the same values to the bit.
    #[test]
    fn a_kept_analysis_factors_as_qdldl_does() {
        let (n, m) = (30, 20);
        let first = kkt(n, m, 11);
        Ldl::new(&first, settings(n, m, None)).expect("ldl");
        let next = kkt(n, m, 12);
        let key = Key::of(&next, &settings(n, m, None));
        assert!(kept(&key).is_some(), "the analysis is kept");
        let mut f = Ldl::new(&next, settings(n, m, None)).expect("ldl from the kept analysis");
        let mut q = QDLDLFactorisation::new(&next, Some(settings(n, m, None))).expect("qdldl");
        assert!(same(&f.lx, &q.L.nzval) && same(f.d(), &q.D));
        let b: Vec<f64> = (0..n + m).map(|i| (i as f64).cos()).collect();
        let (mut xq, mut xf) = (b.clone(), b.clone());
        q.solve(&mut xq);
        f.solve(&mut xf);
        assert!(same(&xf, &xq));
        // other settings are another analysis
        let other = Key::of(&next, &settings(n, m, Some((0..n + m).collect())));
        assert!(kept(&other).is_none());
    }

    /// A zero pivot is reported, and the next refactorization is sound again.
    #[test]
    fn a_zero_pivot_fails_and_the_next_values_factor() {
        let (mut k, _) = pattern(2, 2, &[(0, 0), (0, 1), (1, 1)]);
        k.nzval.copy_from_slice(&[1.0, 1.0, 2.0]);
        let opts = QDLDLSettingsBuilder::default()
            .regularize_enable(false)
            .build()
            .expect("settings");
        let mut f = Ldl::new(&k, opts).expect("ldl");
        let all = [0, 1, 2];
        f.update_values(&all, &[1.0, 1.0, 1.0]);
        assert!(!f.refactor(), "[1 1; 1 1] is singular");
        f.update_values(&all, &[2.0, 1.0, 2.0]);
        assert!(f.refactor());
        let mut x = [3.0, 3.0];
        f.solve(&mut x);
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 1.0).abs() < 1e-15);
    }
}

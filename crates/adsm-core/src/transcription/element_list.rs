//! The one list of the transcription's constraint elements (docs/formulation.md §5).
//!
//! An element is a group of constraint rows computed by one function of a few
//! variables: the collocation defects of an interval, the periodicity, one power-slack
//! definition, one leg-length or leg-force path row. The list is built once per
//! [`Transcription`](super::Transcription), in row order, with each element's first row
//! and the variables it reads; the constraint values and Jacobian
//! (`constraints.rs`), the Lagrangian Hessian (`hessian.rs`), the parametric
//! derivatives (`parametric.rs`) and the row kinds and scales (`problem.rs`) all walk
//! it. A new row is one new entry here and one arm in each evaluation mode.

use super::layout::{Layout, Phase, RowKind};
use super::scaling::Scales;

/// What an element computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Element {
    /// The 8 collocation defects (x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2) of double-support
    /// interval `interval`.
    DefectDs {
        /// Interval.
        interval: usize,
    },
    /// The 6 collocation defects (x, y, ẋ, ẏ, s1, ṡ1) of single-support interval
    /// `interval`.
    DefectSs {
        /// Interval.
        interval: usize,
    },
    /// The 6 periodicity rows (x shifted by the step length, y, ẋ, ẏ, s, ṡ).
    Periodic,
    /// The power-slack definition P − P⁺ + P⁻ = 0 of leg `leg` at Simpson point
    /// `point` (even: node `point/2`; odd: midpoint of interval `point/2`).
    Power {
        /// Leg (1, 2).
        leg: usize,
        /// Point.
        point: usize,
    },
    /// Leg length L − Lmax ≤ 0 at a node.
    LegLength {
        /// Leg (1, 2).
        leg: usize,
        /// Node.
        node: usize,
    },
    /// Leg force −F ≤ 0 at a node.
    LegForce {
        /// Leg (1, 2).
        leg: usize,
        /// Node.
        node: usize,
    },
    /// A model's boundary row at leg 1's touchdown or leg 2's toe-off
    /// ([`BoundaryRow`](crate::model::BoundaryRow)).
    Boundary {
        /// The model's number for it.
        id: usize,
        /// Leg 1 (touchdown, node 0) or 2 (toe-off, node N_DS).
        leg: usize,
    },
}

/// An element placed in the constraint vector.
#[derive(Clone, Debug)]
pub struct Placed {
    /// What it computes.
    pub element: Element,
    /// Its first row.
    pub row: usize,
    /// Its rows' kinds.
    pub kinds: Vec<RowKind>,
    /// Its rows' scales (physical units per scaled unit).
    pub scales: Vec<f64>,
    /// Whether its rows are equalities.
    pub equality: bool,
    /// The variables it reads, in the order its function takes them.
    pub vars: Vec<usize>,
}

impl Placed {
    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.kinds.len()
    }
}

/// What the element list needs of the model beyond the layout.
#[derive(Clone, Debug)]
pub struct ModelRows {
    /// The ADSM's hand-written elements (fixed variable lists) or the generic ones.
    pub fast: bool,
    /// Defect rows per DS / SS interval, with their scales.
    pub defect_scales: [Vec<f64>; 2],
    /// Periodicity rows: their components and scales.
    pub periodic: Vec<(usize, f64)>,
    /// Whether leg-force rows are imposed.
    pub force_rows: bool,
    /// Boundary rows: (id, leg, equality, scale, a force (N) else a length (m)).
    pub boundary: Vec<(usize, usize, bool, f64, bool)>,
}

impl ModelRows {
    /// The paper's model's rows.
    pub fn adsm(sc: &Scales) -> ModelRows {
        let state = [sc.pos, sc.pos, sc.vel, sc.vel, sc.s, sc.sd, sc.s, sc.sd];
        ModelRows {
            fast: true,
            defect_scales: [state.to_vec(), state[..6].to_vec()],
            periodic: (0..6).map(|k| (k, state[k])).collect(),
            force_rows: true,
            boundary: Vec::new(),
        }
    }
}

impl Element {
    /// The variables it reads (see each function in `elements.rs`).
    fn vars(&self, l: &Layout) -> Vec<usize> {
        match *self {
            Element::DefectDs { interval } => l.ds_defect_vars(interval).to_vec(),
            Element::DefectSs { interval } => l.ss_defect_vars(interval).to_vec(),
            Element::Periodic => l.periodic_vars().to_vec(),
            Element::Power { leg, point } => {
                let mut v = if point % 2 == 0 {
                    l.leg_node_state(leg, point / 2).to_vec()
                } else if point / 2 < l.n_ds {
                    l.ds_mid_vars(point / 2).to_vec()
                } else {
                    l.ss_mid_vars(point / 2).to_vec()
                };
                let (pp, pm) = l.power_slacks(leg, point);
                v.extend([pp, pm]);
                v
            }
            Element::LegLength { node, .. } => vec![l.z1(node, 0), l.z1(node, 1)],
            Element::LegForce { leg: 1, node } => vec![l.z1(node, 4), l.z1(node, 5)],
            Element::LegForce { node, .. } => vec![l.z2(node, 0), l.z2(node, 1)],
            Element::Boundary { .. } => unreachable!("the paper's model has no boundary rows"),
        }
    }

    /// Its rows: kinds, scales, equality.
    fn rows(&self, l: &Layout, m: &ModelRows, sc: &Scales) -> (Vec<RowKind>, Vec<f64>, bool) {
        match *self {
            Element::DefectDs { interval } | Element::DefectSs { interval } => {
                let s = &m.defect_scales[usize::from(interval >= l.n_ds)];
                let kinds = (0..s.len())
                    .map(|comp| RowKind::Defect { interval, comp })
                    .collect();
                (kinds, s.clone(), true)
            }
            Element::Periodic => (
                m.periodic
                    .iter()
                    .map(|&(comp, _)| RowKind::Periodic { comp })
                    .collect(),
                m.periodic.iter().map(|&(_, s)| s).collect(),
                true,
            ),
            Element::Power { leg, point } => {
                (vec![RowKind::Power { leg, point }], vec![sc.power], true)
            }
            Element::LegLength { leg, node } => {
                (vec![RowKind::LegLength { leg, node }], vec![sc.pos], false)
            }
            Element::LegForce { leg, node } => {
                (vec![RowKind::LegForce { leg, node }], vec![sc.force], false)
            }
            Element::Boundary { id, leg } => {
                let &(_, _, equality, s, force) = m
                    .boundary
                    .iter()
                    .find(|b| b.0 == id)
                    .expect("a listed boundary row");
                let kind = RowKind::Boundary {
                    id,
                    leg,
                    equality,
                    force,
                };
                (vec![kind], vec![s], equality)
            }
        }
    }
}

/// The elements of a layout, in row order: defects per interval, periodicity, power
/// definitions (where the slacks exist), the model's boundary equalities, then the
/// inequalities: leg lengths at every node where the leg is on the ground (leg 2's
/// node 0 is leg 1's node N by periodicity), leg forces where the leg is not at its
/// touchdown or toe-off (leg 1 from node 1, leg 2 on nodes 1..N_DS − 1), the model's
/// boundary inequalities.
pub fn element_list(l: &Layout, m: &ModelRows, sc: &Scales) -> Vec<Placed> {
    let n = l.n();
    let mut list = Vec::new();
    let mut row = 0;
    let mut put = |element: Element| {
        let vars = if m.fast {
            element.vars(l)
        } else {
            generic_vars(l, &element)
        };
        let (kinds, scales, equality) = element.rows(l, m, sc);
        let n_rows = kinds.len();
        list.push(Placed {
            element,
            row,
            kinds,
            scales,
            equality,
            vars,
        });
        row += n_rows;
    };
    for interval in 0..n {
        put(if interval < l.n_ds {
            Element::DefectDs { interval }
        } else {
            Element::DefectSs { interval }
        });
    }
    put(Element::Periodic);
    if l.has_slacks {
        for (leg, n_int) in [(1, n), (2, l.n_ds)] {
            for point in 0..=2 * n_int {
                put(Element::Power { leg, point });
            }
        }
    }
    for &(id, leg, ..) in m.boundary.iter().filter(|b| b.2) {
        put(Element::Boundary { id, leg });
    }
    for (leg, nodes) in [(1, 0..=n), (2, 1..=l.n_ds)] {
        for node in nodes {
            put(Element::LegLength { leg, node });
        }
    }
    if m.force_rows {
        for (leg, nodes) in [(1, 1..=n), (2, 1..=l.n_ds.saturating_sub(1))] {
            for node in nodes {
                put(Element::LegForce { leg, node });
            }
        }
    }
    for &(id, leg, ..) in m.boundary.iter().filter(|b| !b.2) {
        put(Element::Boundary { id, leg });
    }
    list
}

/// The generic path's variable lists of an element ("node state" is the CoM's
/// (x, y, ẋ, ẏ) followed by leg 1's variables, then leg 2's where it is on the
/// ground): defects: both nodes' states, the legs' controls, T_DS; periodicity: node
/// 0's CoM and leg 2's variables, node N's CoM and leg 1's; power at a node, leg
/// force, boundary row: the CoM and that leg's variables; power at a midpoint: both
/// nodes' states and T_DS; leg length: x, y; then the free parameters, then a power
/// element's P⁺, P⁻.
pub fn generic_vars(l: &Layout, e: &Element) -> Vec<usize> {
    let mut v = own_vars(l, e);
    let free = (0..l.n_free).map(|k| l.free(k));
    if let Element::Power { leg, point } = *e {
        let (pp, pm) = l.power_slacks(leg, point);
        v.truncate(v.len() - 2);
        v.extend(free);
        v.extend([pp, pm]);
    } else {
        v.extend(free);
    }
    v
}

/// An element's own variables (without the free parameters).
fn own_vars(l: &Layout, e: &Element) -> Vec<usize> {
    let nl = l.leg_vars;
    let node = |n: usize, legs: usize| -> Vec<usize> {
        let mut v: Vec<usize> = (0..4 + nl).map(|k| l.z1(n, k)).collect();
        if legs == 2 {
            v.extend((0..nl).map(|k| l.z2(n, k)));
        }
        v
    };
    let leg_at = |leg: usize, n: usize| -> Vec<usize> {
        let mut v: Vec<usize> = (0..4).map(|k| l.z1(n, k)).collect();
        v.extend((0..nl).map(|k| l.leg_var(leg, n, k)));
        v
    };
    let interval = |j: usize, legs: usize| -> Vec<usize> {
        let mut v = node(j, legs);
        v.extend(node(j + 1, legs));
        v
    };
    match *e {
        Element::DefectDs { interval: j } | Element::DefectSs { interval: j } => {
            let legs = if j < l.n_ds { 2 } else { 1 };
            let mut v = interval(j, legs);
            for leg in 1..=legs {
                v.extend((0..l.leg_controls).map(|k| l.control(leg, j, k)));
            }
            v.push(l.tds);
            v
        }
        Element::Periodic => {
            let mut v = leg_at(2, 0);
            v.extend(leg_at(1, l.n()));
            v
        }
        Element::Power { leg, point } => {
            let mut v = if point % 2 == 0 {
                leg_at(leg, point / 2)
            } else {
                let j = point / 2;
                let mut v = interval(j, if j < l.n_ds { 2 } else { 1 });
                v.push(l.tds);
                v
            };
            let (pp, pm) = l.power_slacks(leg, point);
            v.extend([pp, pm]);
            v
        }
        Element::LegLength { node, .. } => vec![l.z1(node, 0), l.z1(node, 1)],
        Element::LegForce { leg, node } => leg_at(leg, node),
        Element::Boundary { leg, .. } => leg_at(leg, if leg == 1 { 0 } else { l.n_ds }),
    }
}

/// One residual of J_f = sqrt(Σ r² + ε) (docs/formulation.md §4): the weighted second
/// divided difference of the leg force at stance sample `row + 1`.
#[derive(Clone, Debug)]
pub struct JfElement {
    /// Its index in the residual vector r.
    pub row: usize,
    /// The variables it reads (the paper's model: each sample's (s, ṡ), then T_DS; a
    /// generic model: see [`jf_vars`]).
    pub vars: Vec<usize>,
    /// The phases of the gaps before and after its middle sample.
    pub gaps: (Phase, Phase),
    /// The leg of each of its three samples.
    pub legs: [usize; 3],
}

/// J_f's residuals, declared once: samples 1 .. (force samples − 2), each with the
/// variables it reads on the paper's model's path (`fast`) or the generic one.
pub fn jf_list(l: &Layout, fast: bool) -> Vec<JfElement> {
    (1..l.n_force_samples() - 1)
        .map(|i| {
            let (generic, legs) = jf_vars(l, i);
            JfElement {
                row: i - 1,
                vars: if fast {
                    l.jf_residual_vars(i).to_vec()
                } else {
                    generic
                },
                gaps: (l.gap_phase(i - 1), l.gap_phase(i)),
                legs,
            }
        })
        .collect()
}

/// The generic J_f residual `i`'s variables: samples i − 1, i, i + 1 and T_DS, with the
/// leg of each sample.
pub fn jf_vars(l: &Layout, i: usize) -> (Vec<usize>, [usize; 3]) {
    let n = l.n();
    let mut v = Vec::new();
    let mut legs = [1; 3];
    for (q, s) in [i - 1, i, i + 1].into_iter().enumerate() {
        let (leg, node) = if s <= n { (1, s) } else { (2, s - n) };
        legs[q] = leg;
        v.extend((0..4).map(|k| l.z1(node, k)));
        v.extend((0..l.leg_vars).map(|k| l.leg_var(leg, node, k)));
    }
    v.push(l.tds);
    v.extend((0..l.n_free).map(|k| l.free(k)));
    (v, legs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The list covers every row once, equalities first, and each element's rows are
    /// contiguous.
    #[test]
    fn the_list_tiles_the_rows() {
        for (n_ds, n_ss, slacks) in [(20, 40, true), (3, 5, false), (2, 3, true)] {
            let l = Layout::new(n_ds, n_ss, slacks);
            let p = crate::params::Params::builder()
                .mesh(n_ds, n_ss)
                .build()
                .unwrap();
            let sc = Scales::new(&p);
            let list = element_list(&l, &ModelRows::adsm(&sc), &sc);
            let mut row = 0;
            let mut seen_ineq = false;
            for p in &list {
                assert_eq!(p.row, row);
                row += p.n_rows();
                assert!(p.vars.iter().all(|&i| i < l.n_var));
                if !p.equality {
                    seen_ineq = true;
                } else {
                    assert!(!seen_ineq, "an equality after an inequality");
                }
            }
            let n = n_ds + n_ss;
            let n_eq = 8 * n_ds + 6 * n_ss + 6 + if slacks { 2 * n + 1 + 2 * n_ds + 1 } else { 0 };
            let n_ineq = (n + 1) + n_ds + n + n_ds.saturating_sub(1);
            assert_eq!(row, n_eq + n_ineq);
        }
    }
}

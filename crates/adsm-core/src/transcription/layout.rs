//! The index map of the variable vector and the kinds of constraint rows.

use serde::{Deserialize, Serialize};

/// Phase of a collocation interval (or of a gap between two J_f samples).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Double support: length T_DS / N_DS.
    Ds,
    /// Single support: length (T − T_DS) / N_SS.
    Ss,
}

/// Index map of the variable vector (see the module docs). A node holds the CoM state
/// (x, y, ẋ, ẏ) and leg 1's `leg_vars` variables; leg 2's variables follow at the
/// double-support nodes, then each leg's `leg_controls` per interval, T_DS, the model's
/// free parameters and the power slacks. The paper's model has 2 leg variables (s, ṡ)
/// and 1 control (s̈).
#[derive(Clone, Debug)]
pub struct Layout {
    /// Intervals in double support.
    pub n_ds: usize,
    /// Intervals in single support.
    pub n_ss: usize,
    /// Whether the power slacks (and their definitions) exist (alpha < 1).
    pub has_slacks: bool,
    /// Variables of one leg at a node (2 for the ADSM: s, ṡ).
    pub leg_vars: usize,
    /// Controls of one leg per interval (1 for the ADSM: s̈).
    pub leg_controls: usize,
    /// Free model parameters (decision variables after T_DS).
    pub n_free: usize,
    off_z2: usize,
    off_u1: usize,
    off_u2: usize,
    /// Index of T_DS.
    pub tds: usize,
    off_p1: usize,
    off_p2: usize,
    /// Number of variables.
    pub n_var: usize,
}

impl Layout {
    /// Layout of the paper's model on a mesh.
    pub fn new(n_ds: usize, n_ss: usize, has_slacks: bool) -> Layout {
        Layout::with_shape(n_ds, n_ss, has_slacks, 2, 1, 0)
    }

    /// Layout of a model with `leg_vars` variables per leg and node, `leg_controls`
    /// controls per leg and interval and `n_free` free parameters.
    pub fn with_shape(
        n_ds: usize,
        n_ss: usize,
        has_slacks: bool,
        leg_vars: usize,
        leg_controls: usize,
        n_free: usize,
    ) -> Layout {
        let n = n_ds + n_ss;
        let off_z2 = (4 + leg_vars) * (n + 1);
        let off_u1 = off_z2 + leg_vars * (n_ds + 1);
        let off_u2 = off_u1 + leg_controls * n;
        let tds = off_u2 + leg_controls * n_ds;
        let off_p1 = tds + 1 + n_free;
        let (off_p2, n_var) = if has_slacks {
            let p2 = off_p1 + 2 * (2 * n + 1);
            (p2, p2 + 2 * (2 * n_ds + 1))
        } else {
            (off_p1, off_p1)
        };
        Layout {
            n_ds,
            n_ss,
            has_slacks,
            leg_vars,
            leg_controls,
            n_free,
            off_z2,
            off_u1,
            off_u2,
            tds,
            off_p1,
            off_p2,
            n_var,
        }
    }

    /// Total number of intervals N.
    pub fn n(&self) -> usize {
        self.n_ds + self.n_ss
    }
    /// Index of component `k` of the node state (x, y, ẋ, ẏ, leg 1's variables) at
    /// node `n` (the ADSM: (x, y, ẋ, ẏ, s1, ṡ1)).
    pub fn z1(&self, n: usize, k: usize) -> usize {
        (4 + self.leg_vars) * n + k
    }
    /// Index of leg 2's variable `k` (the ADSM: (s2, ṡ2)) at double-support node `n`.
    pub fn z2(&self, n: usize, k: usize) -> usize {
        self.off_z2 + self.leg_vars * n + k
    }
    /// Index of leg 1's first control (the ADSM: s̈1) on interval `j`.
    pub fn u1(&self, j: usize) -> usize {
        self.off_u1 + self.leg_controls * j
    }
    /// Index of leg 2's first control (the ADSM: s̈2) on interval `j < N_DS`.
    pub fn u2(&self, j: usize) -> usize {
        self.off_u2 + self.leg_controls * j
    }
    /// Index of leg `leg`'s variable `k` at node `n` (leg 2: `n ≤ N_DS`).
    pub fn leg_var(&self, leg: usize, n: usize, k: usize) -> usize {
        if leg == 1 {
            self.z1(n, 4 + k)
        } else {
            self.z2(n, k)
        }
    }
    /// Index of leg `leg`'s control `k` on interval `j` (leg 2: `j < N_DS`).
    pub fn control(&self, leg: usize, j: usize, k: usize) -> usize {
        if leg == 1 {
            self.u1(j) + k
        } else {
            self.u2(j) + k
        }
    }
    /// Index of free parameter `k`.
    pub fn free(&self, k: usize) -> usize {
        self.tds + 1 + k
    }
    /// Index of leg 1's slack at point `pt` (`neg`: P⁻, else P⁺).
    pub fn p1(&self, pt: usize, neg: bool) -> usize {
        self.off_p1 + 2 * pt + neg as usize
    }
    /// Index of leg 2's slack at point `pt`.
    pub fn p2(&self, pt: usize, neg: bool) -> usize {
        self.off_p2 + 2 * pt + neg as usize
    }
    /// Phase of interval `j`.
    pub fn phase(&self, j: usize) -> Phase {
        if j < self.n_ds {
            Phase::Ds
        } else {
            Phase::Ss
        }
    }
    /// Double-support state indices (x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2) at node `n ≤ N_DS`.
    pub fn ds_state(&self, n: usize) -> [usize; 8] {
        let mut i = [0; 8];
        for (k, v) in i.iter_mut().take(6).enumerate() {
            *v = self.z1(n, k);
        }
        i[6] = self.z2(n, 0);
        i[7] = self.z2(n, 1);
        i
    }
    /// Single-support state indices (x, y, ẋ, ẏ, s1, ṡ1) at node `n`.
    pub fn ss_state(&self, n: usize) -> [usize; 6] {
        std::array::from_fn(|k| self.z1(n, k))
    }
    /// The state a leg's power sees at node `n`: CoM (x, y, ẋ, ẏ) and that leg's (s, ṡ)
    /// (leg 2's only on double-support nodes).
    pub fn leg_node_state(&self, leg: usize, n: usize) -> [usize; 6] {
        let (is, isd) = if leg == 1 {
            (self.z1(n, 4), self.z1(n, 5))
        } else {
            (self.z2(n, 0), self.z2(n, 1))
        };
        [
            self.z1(n, 0),
            self.z1(n, 1),
            self.z1(n, 2),
            self.z1(n, 3),
            is,
            isd,
        ]
    }
    /// The variables of double-support interval `j`'s defects: both nodes' states,
    /// (s̈1, s̈2), T_DS.
    pub fn ds_defect_vars(&self, j: usize) -> [usize; 19] {
        let mut idx = [0usize; 19];
        idx[..16].copy_from_slice(&self.ds_mid_vars(j)[..16]);
        idx[16] = self.u1(j);
        idx[17] = self.u2(j);
        idx[18] = self.tds;
        idx
    }
    /// The variables of single-support interval `j`'s defects: both nodes' states,
    /// s̈1, T_DS.
    pub fn ss_defect_vars(&self, j: usize) -> [usize; 14] {
        let mut idx = [0usize; 14];
        idx[..12].copy_from_slice(&self.ss_mid_vars(j)[..12]);
        idx[12] = self.u1(j);
        idx[13] = self.tds;
        idx
    }
    /// The variables a double-support interval's midpoint (Hermite) sees: both nodes'
    /// states and T_DS.
    pub fn ds_mid_vars(&self, j: usize) -> [usize; 17] {
        let mut idx = [0usize; 17];
        idx[..8].copy_from_slice(&self.ds_state(j));
        idx[8..16].copy_from_slice(&self.ds_state(j + 1));
        idx[16] = self.tds;
        idx
    }
    /// The variables a single-support interval's midpoint sees: both nodes' states and
    /// T_DS.
    pub fn ss_mid_vars(&self, j: usize) -> [usize; 13] {
        let mut idx = [0usize; 13];
        idx[..6].copy_from_slice(&self.ss_state(j));
        idx[6..12].copy_from_slice(&self.ss_state(j + 1));
        idx[12] = self.tds;
        idx
    }
    /// The variables of the periodicity rows: CoM and leg 2's (s, ṡ) at node 0, the
    /// single-support state at node N.
    pub fn periodic_vars(&self) -> [usize; 12] {
        let n = self.n();
        [
            self.z1(0, 0),
            self.z1(0, 1),
            self.z1(0, 2),
            self.z1(0, 3),
            self.z2(0, 0),
            self.z2(0, 1),
            self.z1(n, 0),
            self.z1(n, 1),
            self.z1(n, 2),
            self.z1(n, 3),
            self.z1(n, 4),
            self.z1(n, 5),
        ]
    }
    /// The power slacks (P⁺, P⁻) of leg `leg` at Simpson point `pt`.
    pub fn power_slacks(&self, leg: usize, pt: usize) -> (usize, usize) {
        if leg == 1 {
            (self.p1(pt, false), self.p1(pt, true))
        } else {
            (self.p2(pt, false), self.p2(pt, true))
        }
    }
    /// The variables of J_f's residual `i` (1 ≤ i < samples − 1): force samples
    /// i − 1, i and i + 1 and T_DS.
    pub fn jf_residual_vars(&self, i: usize) -> [usize; 7] {
        let (a0, a1) = self.force_sample(i - 1);
        let (b0, b1) = self.force_sample(i);
        let (c0, c1) = self.force_sample(i + 1);
        [a0, a1, b0, b1, c0, c1, self.tds]
    }
    /// Number of J_f force samples: leg 1 on nodes 0..=N, then leg 2 on DS nodes 1..=N_DS.
    pub fn n_force_samples(&self) -> usize {
        self.n() + 1 + self.n_ds
    }
    /// (s, ṡ) indices of J_f force sample `q`.
    pub fn force_sample(&self, q: usize) -> (usize, usize) {
        let n = self.n();
        if q <= n {
            (self.z1(q, 4), self.z1(q, 5))
        } else {
            (self.z2(q - n, 0), self.z2(q - n, 1))
        }
    }
    /// Phase of the gap between J_f samples `g` and `g + 1`.
    pub fn gap_phase(&self, g: usize) -> Phase {
        if g < self.n() {
            self.phase(g)
        } else {
            Phase::Ds
        }
    }
}

/// Kind of a constraint row, for diagnostics ("which constraint, where").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RowKind {
    /// Collocation defect of state component `comp` on interval `interval`.
    Defect {
        /// Interval.
        interval: usize,
        /// 0..8: x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2.
        comp: usize,
    },
    /// Periodicity of component `comp` (x, y, ẋ, ẏ, s, ṡ).
    Periodic {
        /// Component.
        comp: usize,
    },
    /// Power-slack definition of leg `leg` at point `point`.
    Power {
        /// Leg (1, 2).
        leg: usize,
        /// Point (even: node, odd: midpoint).
        point: usize,
    },
    /// Leg length ≤ Lmax.
    LegLength {
        /// Leg.
        leg: usize,
        /// Node.
        node: usize,
    },
    /// Leg force ≥ 0.
    LegForce {
        /// Leg.
        leg: usize,
        /// Node.
        node: usize,
    },
    /// A model's condition at leg 1's touchdown or leg 2's toe-off.
    Boundary {
        /// The model's number for it.
        id: usize,
        /// Leg 1 (touchdown) or 2 (toe-off).
        leg: usize,
        /// `= 0` (else `≤ 0`).
        equality: bool,
        /// A force (N), else a length (m).
        force: bool,
    },
}

impl RowKind {
    /// Human-readable description with units of the physical residual.
    pub fn describe(&self) -> String {
        const NAMES: [&str; 8] = ["x", "y", "xdot", "ydot", "s1", "s1dot", "s2", "s2dot"];
        match *self {
            RowKind::Defect { interval, comp } => {
                format!(
                    "collocation defect of {} on interval {interval}",
                    NAMES[comp]
                )
            }
            RowKind::Periodic { comp } => format!(
                "periodicity of {}",
                ["x", "y", "xdot", "ydot", "s", "sdot"][comp]
            ),
            RowKind::Power { leg, point } => format!(
                "power definition of leg {leg} at {} {}",
                if point % 2 == 0 {
                    "node"
                } else {
                    "midpoint of interval"
                },
                point / 2
            ),
            RowKind::LegLength { leg, node } => format!("leg {leg} length <= Lmax at node {node}"),
            RowKind::LegForce { leg, node } => format!("leg {leg} force >= 0 at node {node}"),
            RowKind::Boundary {
                id, leg, equality, ..
            } => format!(
                "leg {leg} {} condition {id} ({})",
                if leg == 1 { "touchdown" } else { "toe-off" },
                if equality { "= 0" } else { "<= 0" }
            ),
        }
    }
    /// Unit of the physical residual.
    pub fn unit(&self) -> &'static str {
        match *self {
            RowKind::Defect { comp, .. } | RowKind::Periodic { comp } => {
                ["m", "m", "m/s", "m/s", "m", "m/s", "m", "m/s"][comp]
            }
            RowKind::Power { .. } => "W",
            RowKind::LegLength { .. } => "m",
            RowKind::LegForce { .. } => "N",
            RowKind::Boundary { force: true, .. } => "N",
            RowKind::Boundary { .. } => "m",
        }
    }
}

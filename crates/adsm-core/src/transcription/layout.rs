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

/// Index map of the variable vector (see the module docs).
#[derive(Clone, Debug)]
pub struct Layout {
    /// Intervals in double support.
    pub n_ds: usize,
    /// Intervals in single support.
    pub n_ss: usize,
    /// Whether the power slacks (and their definitions) exist (alpha < 1).
    pub has_slacks: bool,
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
    /// Layout for a mesh.
    pub fn new(n_ds: usize, n_ss: usize, has_slacks: bool) -> Layout {
        let n = n_ds + n_ss;
        let off_z2 = 6 * (n + 1);
        let off_u1 = off_z2 + 2 * (n_ds + 1);
        let off_u2 = off_u1 + n;
        let tds = off_u2 + n_ds;
        let off_p1 = tds + 1;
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
    /// Index of component `k` of (x, y, ẋ, ẏ, s1, ṡ1) at node `n`.
    pub fn z1(&self, n: usize, k: usize) -> usize {
        6 * n + k
    }
    /// Index of component `k` of (s2, ṡ2) at double-support node `n`.
    pub fn z2(&self, n: usize, k: usize) -> usize {
        self.off_z2 + 2 * n + k
    }
    /// Index of s̈1 on interval `j`.
    pub fn u1(&self, j: usize) -> usize {
        self.off_u1 + j
    }
    /// Index of s̈2 on interval `j < N_DS`.
    pub fn u2(&self, j: usize) -> usize {
        self.off_u2 + j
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
        }
    }
}

//! Hand-derived values, gradients and Hessians of the leg's force components and of its
//! actuator power (`f64` only), for the element Hessians of the paper's model
//! (`transcription/hessian.rs`, `node_hessian.rs`, `mid_hessian.rs`).
//!
//! The same functions as [`Model::leg_force_xy`] and [`Model::leg_power`], whose
//! second-order dual numbers (num-dual over 4 and 6 variables) were most of the
//! Lagrangian Hessian's evaluation: each of their operations carries a 4×4 or 6×6
//! matrix. Here the derivatives are written out once, from the leg's unit vector
//! e = (x − x_foot, y)/L (p = (x, y), L = |p − p_foot|):
//!
//! ```text
//! ∂e_i/∂p_j      = (δ_ij − e_i e_j)/L
//! ∂²e_i/∂p_j∂p_k = (3 e_i e_j e_k − δ_ij e_k − δ_ik e_j − δ_jk e_i)/L²
//! F e_i:          ∇² over (p, s, ṡ) = [F ∂²e_i, ∇F ⊗ ∂e_i; ·, ∇²F e_i]
//! L̇ = e·v:       ∂L̇/∂p_j = (v_j − L̇ e_j)/L,  ∂L̇/∂v = e,
//!                 ∂²L̇/∂p_j∂p_k = (3 L̇ e_j e_k − v_j e_k − v_k e_j − δ_jk L̇)/L²,
//!                 ∂²L̇/∂p_j∂v_k = (δ_jk − e_j e_k)/L,  ∂²L̇/∂v² = 0
//! P = F·g, g = L̇ − ṡ:  ∇²P = F ∇²g + ∇F ∇gᵀ + ∇g ∇Fᵀ + g ∇²F
//! ```
//!
//! with the force law's derivatives from [`LegLaw::jet`]. Tested against num-dual's
//! second-order numbers on the generic functions (below) to 1e-12.

use super::{LegLaw, Model};
use nalgebra::{SMatrix, SVector};

/// A function's value, gradient and Hessian at a point of `N` variables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet<const N: usize> {
    /// The value.
    pub value: f64,
    /// The gradient.
    pub grad: SVector<f64, N>,
    /// The Hessian (symmetric).
    pub hess: SMatrix<f64, N, N>,
}

/// The force law's value and derivatives at (s, ṡ): F, (F_s, F_ṡ) and
/// ((F_ss, F_sṡ), (F_sṡ, F_ṡṡ)).
pub type LawJet = Jet<2>;

impl LegLaw<f64> {
    /// The law's value, gradient and Hessian over (s, ṡ), written out per law.
    pub fn jet(&self, s: f64, sd: f64) -> LawJet {
        let (f, g, h) = match *self {
            // F = −s·(k − c·ṡ): F_s = c·ṡ − k, F_ṡ = c·s, F_sṡ = c
            LegLaw::HuntCrossley { k, c } => (-s * (-sd * c + k), [c * sd - k, c * s], c),
            #[cfg(test)]
            LegLaw::HuntCrossleyExpanded { k, c } => (s * sd * c - s * k, [c * sd - k, c * s], c),
        };
        Jet {
            value: f,
            grad: SVector::from(g),
            hess: SMatrix::<f64, 2, 2>::new(0.0, h, h, 0.0),
        }
    }
}

/// The leg's geometry at p = (x, y): length L, unit vector e, and ∂e/∂p = (I − eeᵀ)/L.
struct Geometry {
    l: f64,
    e: [f64; 2],
    de: [[f64; 2]; 2],
}

impl Geometry {
    fn at(x: f64, y: f64, foot_x: f64) -> Geometry {
        let p = [x - foot_x, y];
        let l = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let e = [p[0] / l, p[1] / l];
        let de = std::array::from_fn(|i| {
            std::array::from_fn(|j| (f64::from(u8::from(i == j)) - e[i] * e[j]) / l)
        });
        Geometry { l, e, de }
    }

    /// ∂²e_i/∂p_j∂p_k.
    fn d2e(&self, i: usize, j: usize, k: usize) -> f64 {
        let e = &self.e;
        let d = |a: usize, b: usize| f64::from(u8::from(a == b));
        (3.0 * e[i] * e[j] * e[k] - d(i, j) * e[k] - d(i, k) * e[j] - d(j, k) * e[i])
            / (self.l * self.l)
    }
}

impl Model<f64> {
    /// [`Model::leg_force_xy`]'s two components (F·e_x, F·e_y), each with its gradient
    /// and Hessian over (x, y, s, ṡ).
    pub fn leg_force_xy_jet(&self, x: f64, y: f64, s: f64, sd: f64, foot_x: f64) -> [Jet<4>; 2] {
        let geo = Geometry::at(x, y, foot_x);
        let f = self.law.jet(s, sd);
        std::array::from_fn(|i| {
            let mut grad = SVector::<f64, 4>::zeros();
            let mut hess = SMatrix::<f64, 4, 4>::zeros();
            for j in 0..2 {
                grad[j] = f.value * geo.de[i][j];
                for k in 0..2 {
                    hess[(j, k)] = f.value * geo.d2e(i, j.min(k), j.max(k));
                    // (p_j, s) and (p_j, ṡ)
                    hess[(j, 2 + k)] = f.grad[k] * geo.de[i][j];
                    hess[(2 + k, j)] = hess[(j, 2 + k)];
                    hess[(2 + j, 2 + k)] = f.hess[(j, k)] * geo.e[i];
                }
                grad[2 + j] = f.grad[j] * geo.e[i];
            }
            Jet {
                value: f.value * geo.e[i],
                grad,
                hess,
            }
        })
    }

    /// [`Model::leg_power`] P = F·(L̇ − ṡ) with its gradient and Hessian over
    /// (x, y, ẋ, ẏ, s, ṡ).
    pub fn leg_power_jet(&self, com: &[f64; 4], s: f64, sd: f64, foot_x: f64) -> Jet<6> {
        let geo = Geometry::at(com[0], com[1], foot_x);
        let (e, l) = (geo.e, geo.l);
        let v = [com[2], com[3]];
        let ld = e[0] * v[0] + e[1] * v[1];
        let f = self.law.jet(s, sd);
        // g = L̇ − ṡ: its gradient and Hessian over (x, y, ẋ, ẏ, s, ṡ)
        let mut gg = SVector::<f64, 6>::zeros();
        let mut gh = SMatrix::<f64, 6, 6>::zeros();
        let d = |a: usize, b: usize| f64::from(u8::from(a == b));
        for j in 0..2 {
            gg[j] = (v[j] - ld * e[j]) / l;
            gg[2 + j] = e[j];
            for k in 0..2 {
                let (a, b) = (j.min(k), j.max(k));
                gh[(j, k)] =
                    (3.0 * ld * e[a] * e[b] - v[a] * e[b] - v[b] * e[a] - d(a, b) * ld) / (l * l);
                gh[(j, 2 + k)] = geo.de[j][k];
                gh[(2 + k, j)] = geo.de[j][k];
            }
        }
        gg[5] = -1.0;
        let g = ld - sd;
        // F's gradient and Hessian over the same six
        let mut fg = SVector::<f64, 6>::zeros();
        let mut fh = SMatrix::<f64, 6, 6>::zeros();
        for j in 0..2 {
            fg[4 + j] = f.grad[j];
            for k in 0..2 {
                fh[(4 + j, 4 + k)] = f.hess[(j, k)];
            }
        }
        let cross = fg * gg.transpose();
        Jet {
            value: f.value * g,
            grad: gg * f.value + fg * g,
            hess: gh * f.value + cross + cross.transpose() + fh * g,
        }
    }

    /// [`Model::leg_length`] L with its gradient e and Hessian (I − eeᵀ)/L over (x, y).
    pub fn leg_length_jet(&self, x: f64, y: f64, foot_x: f64) -> Jet<2> {
        let geo = Geometry::at(x, y, foot_x);
        Jet {
            value: geo.l,
            grad: SVector::from(geo.e),
            hess: SMatrix::<f64, 2, 2>::from_fn(|i, j| geo.de[i][j]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::uniform;
    use num_dual::hessian;

    fn assert_jet<const N: usize>(
        what: &str,
        got: &Jet<N>,
        want: (f64, SVector<f64, N>, SMatrix<f64, N, N>),
    ) {
        let (v, g, h) = want;
        let scale = v.abs().max(g.amax()).max(h.amax()).max(1.0);
        let err = (got.value - v)
            .abs()
            .max((got.grad - g).amax())
            .max((got.hess - h).amax());
        assert!(
            err <= 1e-12 * scale,
            "{what}: |Δ| {err:e} against {scale:e}"
        );
        assert!(
            (got.hess - got.hess.transpose()).amax() == 0.0,
            "{what}: not symmetric"
        );
    }

    /// Every jet equals num-dual's second-order numbers on the generic function, at
    /// legs compressed and extended, either sign of ṡ and of the velocities, both feet.
    #[test]
    fn jets_equal_the_dual_numbers() {
        let model = Model::new(75.0, 9.81, 5e4, 2e4, 0.62, 1.0);
        let mut rnd = uniform(17);
        for _ in 0..50 {
            let w = [
                0.2 * rnd(),
                0.95 + 0.1 * rnd(),
                1.25 + rnd(),
                0.6 * rnd(),
                0.04 * rnd(),
                1.2 * rnd(),
            ];
            for foot in [0.0, -0.62] {
                let f = model.law.jet(w[4], w[5]);
                let want = hessian(
                    |v: SVector<_, 2>| model.leg_force(v[0], v[1]),
                    &SVector::from([w[4], w[5]]),
                );
                assert_jet("law", &f, want);
                let jets = model.leg_force_xy_jet(w[0], w[1], w[4], w[5], foot);
                for (i, jet) in jets.iter().enumerate() {
                    let want = hessian(
                        |v: SVector<_, 4>| {
                            let (fx, fy) = model.leg_force_xy(v[0], v[1], v[2], v[3], foot);
                            [fx, fy][i]
                        },
                        &SVector::from([w[0], w[1], w[4], w[5]]),
                    );
                    assert_jet("force_xy", jet, want);
                }
                let want = hessian(
                    |v: SVector<_, 6>| model.leg_power(&[v[0], v[1], v[2], v[3]], v[4], v[5], foot),
                    &SVector::from(w),
                );
                assert_jet(
                    "power",
                    &model.leg_power_jet(&[w[0], w[1], w[2], w[3]], w[4], w[5], foot),
                    want,
                );
                let want = hessian(
                    |v: SVector<_, 2>| model.leg_length(v[0], v[1], foot),
                    &SVector::from([w[0], w[1]]),
                );
                assert_jet("length", &model.leg_length_jet(w[0], w[1], foot), want);
            }
        }
    }

    /// Both forms of the law give the same jet.
    #[test]
    fn both_forms_of_the_law_have_the_same_jet() {
        let (k, c) = (5e4, 2e4);
        let a = LegLaw::HuntCrossley { k, c }.jet(0.03, -0.4);
        let b = LegLaw::HuntCrossleyExpanded { k, c }.jet(0.03, -0.4);
        assert!((a.value - b.value).abs() <= 1e-9 * a.value.abs());
        assert_eq!(a.grad, b.grad);
        assert_eq!(a.hess, b.hess);
    }
}

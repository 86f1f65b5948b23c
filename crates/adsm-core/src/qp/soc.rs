//! The second-order cone `K = {v : v₀ ≥ ‖v₁‖}` for the interior point of
//! `interior_point.rs`: Nesterov–Todd scaling, the Jordan product and its inverse, and
//! the longest step inside the cone.
//!
//! With `J = diag(1, −I)`, the NT scaling of a primal–dual pair (s, z) in the cone's
//! interior is `W = η·W̄`, `W̄ = [w̄₀ w̄₁ᵀ; w̄₁ I + w̄₁w̄₁ᵀ/(1 + w̄₀)]`, where
//! `s̄ = s/√(sᵀJs)`, `z̄ = z/√(zᵀJz)`, `γ = √((1 + z̄ᵀs̄)/2)`, `w̄ = (s̄ + Jz̄)/(2γ)` and
//! `η = (sᵀJs / zᵀJz)^¼` (Vandenberghe, "The CVXOPT linear and quadratic cone program
//! solvers", 2010, §4). Then `W z = W⁻¹ s = λ`, `W⁻¹ = J W̄ J / η`, and
//! `W² = η²(2w̄w̄ᵀ − J)`.

/// `uᵀJv`.
fn jdot(u: &[f64], v: &[f64]) -> f64 {
    u[0] * v[0] - u[1..].iter().zip(&v[1..]).map(|(a, b)| a * b).sum::<f64>()
}

fn dot(u: &[f64], v: &[f64]) -> f64 {
    u.iter().zip(v).map(|(a, b)| a * b).sum()
}

/// Whether v lies in the cone's interior.
pub(crate) fn interior(v: &[f64]) -> bool {
    v[0] > 0.0 && jdot(v, v) > 0.0
}

/// `v₀ − ‖v₁‖`: positive inside the cone.
pub(crate) fn margin(v: &[f64]) -> f64 {
    v[0] - dot(&v[1..], &v[1..]).sqrt()
}

/// The NT scaling of one cone at (s, z).
pub(crate) struct NtScaling {
    eta: f64,
    w: Vec<f64>,
}

impl NtScaling {
    /// The scaling at (s, z), both in the interior; `None` otherwise.
    pub(crate) fn new(s: &[f64], z: &[f64]) -> Option<NtScaling> {
        if !(interior(s) && interior(z)) {
            return None;
        }
        let (rs, rz) = (jdot(s, s).sqrt(), jdot(z, z).sqrt());
        let sb: Vec<f64> = s.iter().map(|v| v / rs).collect();
        let zb: Vec<f64> = z.iter().map(|v| v / rz).collect();
        let gamma = ((1.0 + dot(&sb, &zb)) / 2.0).sqrt();
        // w̄ = (s̄ + J z̄) / (2γ)
        let mut w: Vec<f64> = sb.iter().zip(&zb).map(|(a, b)| a - b).collect();
        w[0] = sb[0] + zb[0];
        w.iter_mut().for_each(|v| *v /= 2.0 * gamma);
        Some(NtScaling {
            eta: (rs / rz).sqrt(),
            w,
        })
    }

    /// `W̄ v` (`sign` = 1) or `J W̄ J v` = `W̄⁻¹ v` (`sign` = −1).
    fn bar(&self, v: &[f64], sign: f64) -> Vec<f64> {
        let w = &self.w;
        let w1v1 = dot(&w[1..], &v[1..]);
        let mut out = vec![0.0; v.len()];
        out[0] = w[0] * v[0] + sign * w1v1;
        let c = sign * v[0] + w1v1 / (1.0 + w[0]);
        for i in 1..v.len() {
            out[i] = v[i] + c * w[i];
        }
        out
    }

    /// `W v`.
    pub(crate) fn apply(&self, v: &[f64]) -> Vec<f64> {
        let mut out = self.bar(v, 1.0);
        out.iter_mut().for_each(|x| *x *= self.eta);
        out
    }

    /// `W⁻¹ v`.
    pub(crate) fn apply_inv(&self, v: &[f64]) -> Vec<f64> {
        let mut out = self.bar(v, -1.0);
        out.iter_mut().for_each(|x| *x /= self.eta);
        out
    }

    /// `W²`'s upper triangle, row by row (`(i, j)` for `j ≥ i`).
    pub(crate) fn squared_upper(&self) -> Vec<f64> {
        let (w, q, e2) = (&self.w, self.w.len(), self.eta * self.eta);
        let mut out = Vec::with_capacity(q * (q + 1) / 2);
        for i in 0..q {
            for j in i..q {
                let jij = if i != j {
                    0.0
                } else if i == 0 {
                    1.0
                } else {
                    -1.0
                };
                out.push(e2 * (2.0 * w[i] * w[j] - jij));
            }
        }
        out
    }
}

/// The Jordan product `u ∘ v = (uᵀv, u₀v₁ + v₀u₁)`.
pub(crate) fn jordan(u: &[f64], v: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; u.len()];
    out[0] = dot(u, v);
    for i in 1..u.len() {
        out[i] = u[0] * v[i] + v[0] * u[i];
    }
    out
}

/// x with `l ∘ x = w`, for l in the interior.
pub(crate) fn jordan_solve(l: &[f64], w: &[f64]) -> Vec<f64> {
    let rho = jdot(l, l);
    let x0 = (l[0] * w[0] - dot(&l[1..], &w[1..])) / rho;
    let mut x = vec![0.0; l.len()];
    x[0] = x0;
    for i in 1..l.len() {
        x[i] = (w[i] - x0 * l[i]) / l[0];
    }
    x
}

/// The largest α ≤ 1 with v + α·dv in the cone, for v in the interior: the first
/// positive root of `(v + α dv)ᵀJ(v + α dv)`, which leaves the cone only through
/// its boundary.
pub(crate) fn max_step(v: &[f64], dv: &[f64]) -> f64 {
    let (a, b, c) = (jdot(dv, dv), jdot(v, dv), jdot(v, v));
    let mut alpha = 1.0f64;
    let mut take = |r: f64| {
        if r > 0.0 && r.is_finite() {
            alpha = alpha.min(r);
        }
    };
    if a.abs() <= 1e-300 {
        if b < 0.0 {
            take(-c / (2.0 * b));
        }
    } else {
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let sq = disc.sqrt();
            take((-b - sq) / a);
            take((-b + sq) / a);
        }
    }
    // (v₀ + α dv₀ must stay positive on the way as well)
    if dv[0] < 0.0 {
        take(-v[0] / dv[0]);
    }
    alpha
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    }

    /// W z = W⁻¹ s, W⁻¹ undoes W, and W² is W applied twice.
    #[test]
    fn nt_scaling_maps_z_and_s_to_the_same_point() {
        let s = [3.0, 1.0, -0.5, 2.0];
        let z = [2.0, -0.3, 1.2, 0.4];
        let nt = NtScaling::new(&s, &z).unwrap();
        let (wz, wis) = (nt.apply(&z), nt.apply_inv(&s));
        assert!(max_diff(&wz, &wis) < 1e-12, "{wz:?} {wis:?}");
        let v = [0.7, -1.1, 0.2, 0.9];
        assert!(max_diff(&nt.apply_inv(&nt.apply(&v)), &v) < 1e-12);
        let w2v = nt.apply(&nt.apply(&v));
        let up = nt.squared_upper();
        let q = v.len();
        let mut dense = vec![vec![0.0; q]; q];
        let mut k = 0;
        for i in 0..q {
            for j in i..q {
                dense[i][j] = up[k];
                dense[j][i] = up[k];
                k += 1;
            }
        }
        let m: Vec<f64> = (0..q).map(|i| dot(&dense[i], &v)).collect();
        assert!(max_diff(&m, &w2v) < 1e-12, "{m:?} {w2v:?}");
    }

    /// The Jordan solve inverts the product; the step stops on the boundary.
    #[test]
    fn jordan_solve_and_step_to_the_boundary() {
        let l = [2.0, 0.5, -1.0];
        let x = [0.3, -0.7, 1.9];
        assert!(max_diff(&jordan_solve(&l, &jordan(&l, &x)), &x) < 1e-12);
        let v = [2.0, 0.0, 0.0];
        let dv = [-1.0, 1.0, 0.0];
        // (2 − α)² = α² at α = 1
        assert!((max_step(&v, &dv) - 1.0).abs() < 1e-12);
        let dv = [-4.0, 4.0, 0.0];
        assert!((max_step(&v, &dv) - 0.25).abs() < 1e-12);
        assert_eq!(max_step(&v, &[1.0, 0.5, 0.0]), 1.0);
        assert!(margin(&[1.0, 0.6, 0.8]).abs() < 1e-12);
    }
}

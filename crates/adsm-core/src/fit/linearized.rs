//! The fit's uncertainty from the optimum's parametric sensitivities: r linearized in
//! the fitted parameters (Gauss–Newton).
//!
//! With û the model's 101-point vGRF centred and normalized and ŷ the reference's,
//! 1 − r = ½·|û − ŷ|², a least-squares problem in q = ln(p + floor). Its Gauss–Newton
//! model is 1 − r(q0 + δ) ≈ 1 − r0 + gᵀδ + ½·δᵀGᵀGδ with G = dû/dq, which the
//! sensitivities d vgrf_101/dp give exactly at the optimum (no re-solve). For a loss
//! ΔR = 0.001 of r, each parameter moves
//! - with the others held: |δ_i| = sqrt(2·ΔR / (GᵀG)_ii);
//! - with the others re-fitted (the profile, correlations included):
//!   |δ_i| = sqrt(2·ΔR·((GᵀG)⁻¹)_ii).
//!
//! A parameter is identifiable where its profile interval's relative half-width is
//! below 50 %; a direction of GᵀG whose eigenvalue is below 1e-12 of the largest
//! leaves every parameter it involves unidentified (infinite interval).

use super::spec::{FitParam, FitSpec};
use crate::sensitivity::{Sensitivities, SensitivityStatus};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};

/// One fitted parameter's interval for a 0.001 loss of r, from the sensitivities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearizedUncertainty {
    /// The parameter.
    pub param: FitParam,
    /// Its fitted value.
    pub value: f64,
    /// dr/dq at the optimum, q = ln(p + floor) (near 0 at an interior optimum).
    pub dr_dq: f64,
    /// Gauss–Newton d²r/dq² with the others held (−(GᵀG)_ii), comparable with
    /// [`super::Uncertainty::curvature`].
    pub curvature: f64,
    /// The interval with the other parameters held (clipped to the bounds).
    pub lower_held: f64,
    /// See `lower_held`.
    pub upper_held: f64,
    /// The interval with the other fitted parameters re-fitted (clipped to the bounds).
    pub lower: f64,
    /// See `lower`.
    pub upper: f64,
    /// (upper − lower)/(2·value) of the profile interval; infinite where unbounded.
    pub rel_half_width: f64,
    /// The profile interval's relative half-width is below 0.5.
    pub identifiable: bool,
}

/// The sensitivities' statement about a fit: per-parameter intervals and the
/// parameters' correlation matrix (from (GᵀG)⁻¹).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensitivityUncertainty {
    /// The sensitivities' status at the fitted solution.
    pub status: SensitivityStatus,
    /// Per fitted parameter, in the fit's order.
    pub params: Vec<LinearizedUncertainty>,
    /// Correlations of the fitted parameters (rows and columns in the fit's order;
    /// None where a parameter is undetermined).
    pub correlation: Vec<Vec<Option<f64>>>,
}

/// Loss of r the intervals are stated for.
pub const R_LOSS: f64 = 1e-3;
/// Relative eigenvalue of GᵀG below which a direction counts as undetermined.
const EIG_FLOOR: f64 = 1e-12;

/// (GᵀG)⁻¹ by its eigenvectors, over the determined directions (eigenvalues above
/// [`EIG_FLOOR`] relative), and which parameters an undetermined direction involves
/// (their entries are not meaningful).
fn inverse_on_determined(gtg: &DMatrix<f64>) -> (DMatrix<f64>, Vec<bool>) {
    let nf = gtg.nrows();
    let eig = SymmetricEigen::new(gtg.clone());
    let lmax = eig.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let mut cov = DMatrix::<f64>::zeros(nf, nf);
    let mut undetermined = vec![false; nf];
    for (k, &lam) in eig.eigenvalues.iter().enumerate() {
        let v = eig.eigenvectors.column(k);
        if lam <= EIG_FLOOR * lmax || lam <= 0.0 {
            for i in 0..nf {
                if v[i].abs() > 1e-3 {
                    undetermined[i] = true;
                }
            }
            continue;
        }
        cov += v * v.transpose() / lam;
    }
    (cov, undetermined)
}

/// The linearized uncertainty of the fitted solution whose 101-point vGRF is
/// `model_101` and whose sensitivities are `sens`; None where the sensitivities have
/// no values.
pub fn linearized_uncertainty(
    spec: &FitSpec,
    model_101: &[f64],
    sens: &Sensitivities,
) -> Option<SensitivityUncertainty> {
    if sens.params.is_empty() {
        return None;
    }
    let y = spec.reference.resampled_101();
    let centred = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        DVector::from_iterator(v.len(), v.iter().map(|a| a - m))
    };
    let mc = centred(model_101);
    let yc = centred(&y);
    let (nm, ny) = (mc.norm(), yc.norm());
    if !(nm > 0.0 && ny > 0.0) {
        return None;
    }
    let u = &mc / nm;
    let yh = &yc / ny;
    let fit = &spec.fit;
    let nf = fit.len();
    // G columns: dû/dq_i = (I − û ûᵀ)·P_c·(dm/dq_i)/|m̃|, dm/dq = (p + floor)·dm/dp
    let mut g = DMatrix::<f64>::zeros(model_101.len(), nf);
    let mut dr = vec![0.0; nf];
    for (col, f) in fit.iter().enumerate() {
        let ps = sens.get(f.name())?;
        let dm: Vec<f64> = ps
            .dvgrf_101
            .iter()
            .map(|d| d * (ps.value + f.floor()))
            .collect();
        let dmc = centred(&dm);
        let du = (&dmc - &u * u.dot(&dmc)) / nm;
        dr[col] = du.dot(&yh);
        g.set_column(col, &du);
    }
    let gtg = g.transpose() * &g;
    let (cov, undetermined) = inverse_on_determined(&gtg);
    let params = fit
        .iter()
        .enumerate()
        .map(|(i, &f)| {
            let value = sens.get(f.name()).map_or(f64::NAN, |p| p.value);
            let (lo, hi) = spec.bounds.of(f);
            let q0 = (value + f.floor()).ln();
            let at = |q: f64| (q.exp() - f.floor()).clamp(lo, hi);
            let held = if gtg[(i, i)] > 0.0 {
                (2.0 * R_LOSS / gtg[(i, i)]).sqrt()
            } else {
                f64::INFINITY
            };
            let prof = if undetermined[i] {
                f64::INFINITY
            } else {
                (2.0 * R_LOSS * cov[(i, i)]).sqrt()
            };
            let interval = |d: f64| {
                if d.is_finite() {
                    (at(q0 - d), at(q0 + d))
                } else {
                    (lo, hi)
                }
            };
            let (lower_held, upper_held) = interval(held);
            let (lower, upper) = interval(prof);
            let rel = if prof.is_finite() && value > 0.0 {
                (upper - lower) / (2.0 * value)
            } else {
                f64::INFINITY
            };
            LinearizedUncertainty {
                param: f,
                value,
                dr_dq: dr[i],
                curvature: -gtg[(i, i)],
                lower_held,
                upper_held,
                lower,
                upper,
                rel_half_width: rel,
                identifiable: rel < 0.5,
            }
        })
        .collect();
    let correlation = (0..nf)
        .map(|i| {
            (0..nf)
                .map(|j| {
                    (!(undetermined[i] || undetermined[j]))
                        .then(|| cov[(i, j)] / (cov[(i, i)] * cov[(j, j)]).sqrt())
                })
                .collect()
        })
        .collect();
    Some(SensitivityUncertainty {
        status: sens.status,
        params,
        correlation,
    })
}

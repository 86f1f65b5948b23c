//! The scan after the starts: a cold grid around the best point found.
//!
//! The match r is not smooth in the parameters: where the inner optimum changes
//! branch it jumps, and between branches it can have ridges narrower than Nelder–Mead's
//! simplex. At 1.0 m/s against the bundled WBDS curve the starts end at r = 0.9898
//! (k 2.49e4, c at its lower bound, alpha 1.86e-4) while r = 0.9907 lies on a ridge at
//! k 3.91e4, alpha 2.51e-4, found by a cold 9 × 9 grid of ±0.6 in ln k and ln alpha
//! around that point (`benches/fit_grid.py`). The scan is that grid, part of every fit;
//! the polishing run then starts from the best point of the starts and the scan.

use super::result::EvalKind;
use super::run::Evaluator;
use super::spec::FitParam;

/// Half-width of the scan in q = ln(p + floor) around the best point.
const SCAN_HALF_WIDTH: f64 = 0.6;
/// Grid points per scanned parameter with one or two scanned parameters.
const SCAN_POINTS_2D: usize = 9;
/// Grid points per scanned parameter with three.
const SCAN_POINTS_3D: usize = 5;
/// A parameter within this fraction of its transformed interval from a bound is held
/// there (the starts pushed it to the bound).
const AT_BOUND: f64 = 1e-3;

impl Evaluator<'_> {
    /// Solve, cold, the grid of ±[`SCAN_HALF_WIDTH`] in q around the best point over
    /// the fitted parameters not at a bound (the others held at the best point).
    pub(super) fn scan(&mut self) {
        let Some(best) = self.best() else {
            return;
        };
        let spec = self.spec;
        let p0 = self.points[best].0.clone();
        let dims: Vec<FitParam> = spec
            .fit
            .iter()
            .copied()
            .filter(|f| {
                let phi = spec.fraction_of(*f, f.get(&p0));
                phi > AT_BOUND && phi < 1.0 - AT_BOUND
            })
            .collect();
        if dims.is_empty() {
            return;
        }
        let n = if dims.len() <= 2 {
            SCAN_POINTS_2D
        } else {
            SCAN_POINTS_3D
        };
        let offset =
            |i: usize| -SCAN_HALF_WIDTH + 2.0 * SCAN_HALF_WIDTH * i as f64 / (n - 1) as f64;
        let total = n.pow(dims.len() as u32);
        for cell in 0..total {
            let mut p = p0.clone();
            let mut rest = cell;
            let mut centre = true;
            for &f in &dims {
                let i = rest % n;
                rest /= n;
                centre &= 2 * i == n - 1;
                let (ql, qh) = spec.q_bounds(f);
                let q = ((f.get(&p0) + f.floor()).ln() + offset(i)).clamp(ql, qh);
                let (lo, hi) = spec.bounds.of(f);
                f.set(&mut p, (q.exp() - f.floor()).clamp(lo, hi));
            }
            if !centre {
                self.evaluate_with(&p, EvalKind::Scan, None);
            }
        }
    }
}

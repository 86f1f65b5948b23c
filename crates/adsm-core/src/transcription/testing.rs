//! What the element-Hessian tests share: a seeded uniform generator and the
//! comparison against the full dual numbers.

use nalgebra::SMatrix;

/// Uniform numbers in [−0.5, 0.5) from `seed` (half of [`crate::testing::uniform`]'s,
/// the same values as before it was shared).
pub(super) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut u = crate::testing::uniform(seed);
    move || 0.5 * u()
}

/// `a` equals `b` to 1e-12 relative to b's largest entry (or absolute below 1).
pub(super) fn assert_same<const N: usize>(
    what: &str,
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, N>,
) {
    let scale = b.amax().max(1.0);
    let err = (a - b).amax();
    assert!(
        err <= 1e-12 * scale,
        "{what}: |Δ| {err:e} against {scale:e}"
    );
}

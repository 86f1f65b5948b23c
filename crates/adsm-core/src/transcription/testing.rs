//! What the element-derivative tests share: a seeded uniform generator, a node state
//! off the trajectory, and the comparison against the full dual numbers.

use nalgebra::SMatrix;

/// Uniform numbers in [−0.5, 0.5) from `seed` (half of [`crate::testing::uniform`]'s,
/// the same values as before it was shared).
pub(super) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut u = crate::testing::uniform(seed);
    move || 0.5 * u()
}

/// A double-support node's state (x, y, ẋ, ẏ, s1, ṡ1, s2, ṡ2) off the trajectory:
/// legs compressed and extended, either sign of ṡ (its values drawn in that order).
pub(super) fn ds_node_state(rnd: &mut dyn FnMut() -> f64) -> [f64; 8] {
    [
        0.1 * rnd(),
        0.95 + 0.05 * rnd(),
        1.2 + 0.5 * rnd(),
        0.3 * rnd(),
        -0.02 + 0.04 * rnd(),
        0.6 * rnd(),
        -0.02 + 0.04 * rnd(),
        0.6 * rnd(),
    ]
}

/// `a` equals `b` to 1e-12 relative to b's largest entry (or absolute below 1).
pub(super) fn assert_same<const R: usize, const C: usize>(
    what: &str,
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
) {
    let scale = b.amax().max(1.0);
    let err = (a - b).amax();
    assert!(
        err <= 1e-12 * scale,
        "{what}: |Δ| {err:e} against {scale:e}"
    );
}

//! What the unit tests share: a seeded pseudo-random generator.

/// Uniform numbers in [−1, 1) from `seed` (a linear congruential generator; each
/// value is a multiple of 2⁻⁵², exactly).
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

//! The start family: a deterministic list of N starting points for one problem
//! (`--starts N`, Python `starts=`), solved by [`crate::multistart`].
//!
//! Start 0 is always the default guess, so N = 1 is today's cold solve. Then:
//!
//! - **alpha homotopy** (where 0 ≤ alpha < [`HOMOTOPY_ALPHA`]): solve at
//!   alpha = [`HOMOTOPY_ALPHA`] from the default guess, then warm to the target alpha;
//! - **damping homotopy** (where c < [`HOMOTOPY_C`]/3): solve at c = [`HOMOTOPY_C`]
//!   from the default guess, then warm down the decades above the target
//!   ([`damping_chain`]) to the target c;
//! - **the other method**: the default guess solved by the SQP where the settings ask
//!   for the interior point (and the other way round): at alpha = 0 the two reach
//!   different optima from the same start;
//! - **shaped guesses**: the default guess with another T_DS fraction and a CoM
//!   bounce ([`crate::guess::shaped_guess`]), first from the fixed table
//!   [`SHAPES`], then drawn from a seeded generator (SplitMix64 of the start's index),
//!   T_DS fraction in [0.03, 0.4] and bounce in [−0.03, 0.03] m.
//!
//! A start depends only on its index, the problem and the settings, never on the
//! thread that solves it or on the other starts.

use crate::error::{AdsmError, Range};
use crate::guess::{shaped_guess, DEFAULT_TDS_FRACTION};
use crate::params::Params;
use crate::solution::Solution;
use crate::solve::{solve, solve_from_point};
use crate::sqp::Settings;
use crate::transcription::Transcription;

/// Largest accepted number of starts per problem.
pub const MAX_STARTS: usize = 256;

/// The alpha of the homotopy start's first solve (the start is used where the target
/// alpha is below it).
pub const HOMOTOPY_ALPHA: f64 = 1e-4;

/// The damping of the damping homotopy's first solve (N·s/m²; the start is used
/// where the target c is below a third of it).
pub const HOMOTOPY_C: f64 = 1e4;

/// The damping values the damping homotopy solves before the target `c`: the decades
/// from [`HOMOTOPY_C`] down while above 3·c (and at least 10), e.g. 1e4, 1e3 for
/// c = 100. Empty where c ≥ HOMOTOPY_C/3.
pub fn damping_chain(c: f64) -> Vec<f64> {
    let mut v = Vec::new();
    let mut ci = HOMOTOPY_C;
    while ci > 3.0 * c && ci >= 10.0 {
        v.push(ci);
        ci /= 10.0;
    }
    v
}

/// (T_DS fraction of T, CoM bounce in m) of the shaped guesses, in start order.
pub const SHAPES: [(f64, f64); 6] = [
    (0.05, 0.0),
    (0.35, 0.0),
    (DEFAULT_TDS_FRACTION, -0.02),
    (0.1, 0.02),
    (0.3, -0.02),
    (0.05, -0.03),
];

/// One start of the family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StartKind {
    /// The default guess.
    Default,
    /// Solve at [`HOMOTOPY_ALPHA`] from the default guess, then warm to the target.
    AlphaHomotopy,
    /// Solve at c = [`HOMOTOPY_C`] from the default guess, then warm down
    /// [`damping_chain`] to the target.
    DampingHomotopy,
    /// The default guess solved by the other method (the SQP where the settings ask for
    /// the interior point, and the other way round): at alpha = 0 the two reach
    /// different optima from the same start.
    OtherMethod,
    /// [`shaped_guess`] with this T_DS fraction and bounce (m).
    Shaped {
        /// T_DS / T of the guess.
        tds_fraction: f64,
        /// CoM bounce (m).
        bounce: f64,
    },
}

impl std::fmt::Display for StartKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StartKind::Default => f.write_str("default"),
            StartKind::AlphaHomotopy => write!(f, "alpha-homotopy({HOMOTOPY_ALPHA:e})"),
            StartKind::DampingHomotopy => write!(f, "damping-homotopy({HOMOTOPY_C:e})"),
            StartKind::OtherMethod => f.write_str("other-method"),
            StartKind::Shaped {
                tds_fraction,
                bounce,
            } => write!(f, "shaped(tds {tds_fraction:.3}, bounce {bounce:+.3} m)"),
        }
    }
}

/// The N starts of one problem.
#[derive(Clone, Debug, PartialEq)]
pub struct StartFamily {
    /// The starts, start 0 first.
    pub kinds: Vec<StartKind>,
}

/// Check a number of starts: an integer in [1, [`MAX_STARTS`]].
pub fn validate_starts(n: usize) -> Result<(), AdsmError> {
    if n == 0 || n > MAX_STARTS {
        return Err(AdsmError::InvalidParameter {
            field: "starts".into(),
            value: n as f64,
            range: Range::IntClosed(1, MAX_STARTS),
        });
    }
    Ok(())
}

/// SplitMix64: the seeded generator of the drawn shapes (and of
/// [`crate::perturb`]'s noise).
pub(crate) fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from a 64-bit word.
pub(crate) fn unit(z: u64) -> f64 {
    (z >> 11) as f64 / (1u64 << 53) as f64
}

impl StartFamily {
    /// The `n` starts for `p` (n validated by [`validate_starts`]).
    pub fn new(p: &Params, n: usize) -> Result<StartFamily, AdsmError> {
        validate_starts(n)?;
        let mut kinds = vec![StartKind::Default];
        if p.alpha < HOMOTOPY_ALPHA {
            kinds.push(StartKind::AlphaHomotopy);
        }
        if !damping_chain(p.c).is_empty() {
            kinds.push(StartKind::DampingHomotopy);
        }
        kinds.push(StartKind::OtherMethod);
        kinds.extend(
            SHAPES
                .iter()
                .map(|&(tds_fraction, bounce)| StartKind::Shaped {
                    tds_fraction,
                    bounce,
                }),
        );
        let mut i = 0u64;
        while kinds.len() < n {
            let a = splitmix(2 * i);
            let b = splitmix(2 * i + 1);
            kinds.push(StartKind::Shaped {
                tds_fraction: 0.03 + 0.37 * unit(a),
                bounce: -0.03 + 0.06 * unit(b),
            });
            i += 1;
        }
        kinds.truncate(n);
        Ok(StartFamily { kinds })
    }

    /// Solve `p` from start `kind`.
    pub fn solve(p: &Params, settings: &Settings, kind: StartKind) -> Result<Solution, AdsmError> {
        match kind {
            StartKind::Default => solve(p, settings, None),
            StartKind::OtherMethod => solve(p, &settings.with_other_method(), None),
            StartKind::AlphaHomotopy => {
                let mut ph = p.clone();
                ph.alpha = HOMOTOPY_ALPHA;
                let h = solve(&ph, settings, None)?;
                if !h.status.is_success() {
                    return solve(p, settings, None);
                }
                let mut s = solve(p, settings, Some(&h))?;
                s.info.iterations += h.info.iterations;
                Ok(s)
            }
            StartKind::DampingHomotopy => {
                let mut iterations = 0;
                let mut prev: Option<Solution> = None;
                for ci in damping_chain(p.c) {
                    let mut ph = p.clone();
                    ph.c = ci;
                    let h = solve(&ph, settings, prev.as_ref())?;
                    if !h.status.is_success() {
                        return solve(p, settings, None);
                    }
                    iterations += h.info.iterations;
                    prev = Some(h);
                }
                let mut s = solve(p, settings, prev.as_ref())?;
                s.info.iterations += iterations;
                Ok(s)
            }
            StartKind::Shaped {
                tds_fraction,
                bounce,
            } => {
                let tr = Transcription::new(p);
                let mut x0 = shaped_guess(&tr, tds_fraction, bounce);
                for ((xi, &lo), &hi) in x0.iter_mut().zip(&tr.lo).zip(&tr.hi) {
                    *xi = xi.clamp(lo, hi);
                }
                crate::guess::fill_slacks(&tr, &mut x0);
                solve_from_point(p, settings, &x0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_family_is_deterministic_and_starts_with_the_default_guess() {
        let p = Params::builder().alpha(0.0).build().unwrap();
        let a = StartFamily::new(&p, 12).unwrap();
        assert_eq!(a, StartFamily::new(&p, 12).unwrap());
        assert_eq!(a.kinds.len(), 12);
        assert_eq!(a.kinds[0], StartKind::Default);
        assert_eq!(a.kinds[1], StartKind::AlphaHomotopy);
        // the default c = 2e4 has no damping homotopy; c = 100 has it next
        assert!(!a.kinds.contains(&StartKind::DampingHomotopy));
        let low_c = Params::builder().alpha(0.0).c(100.0).build().unwrap();
        assert_eq!(
            StartFamily::new(&low_c, 3).unwrap().kinds[2],
            StartKind::DampingHomotopy
        );
        // then the other method's solve of the default guess, then the shapes
        assert_eq!(a.kinds[2], StartKind::OtherMethod);
        assert_eq!(
            StartFamily::new(&low_c, 4).unwrap().kinds[3],
            StartKind::OtherMethod
        );
        assert!(matches!(a.kinds[3], StartKind::Shaped { .. }));
        // a prefix of a larger family is the smaller family
        assert_eq!(StartFamily::new(&p, 5).unwrap().kinds, a.kinds[..5]);
        let q = Params::builder().alpha(0.5).build().unwrap();
        assert!(!StartFamily::new(&q, 8)
            .unwrap()
            .kinds
            .contains(&StartKind::AlphaHomotopy));
        for bad in [0, MAX_STARTS + 1] {
            match StartFamily::new(&p, bad) {
                Err(AdsmError::InvalidParameter { field, .. }) => assert_eq!(field, "starts"),
                other => panic!("{bad}: {other:?}"),
            }
        }
    }

    #[test]
    fn the_damping_chain_descends_by_decades_above_the_target() {
        assert_eq!(damping_chain(100.0), vec![1e4, 1e3]);
        assert_eq!(damping_chain(0.0), vec![1e4, 1e3, 1e2, 1e1]);
        assert_eq!(damping_chain(2e3), vec![1e4]);
        assert!(damping_chain(HOMOTOPY_C / 3.0).is_empty());
        assert!(damping_chain(2e4).is_empty());
    }

    #[test]
    fn the_default_shape_is_the_default_guess() {
        let p = Params::builder().mesh(5, 10).build().unwrap();
        let tr = Transcription::new(&p);
        let a = crate::guess::default_guess(&tr);
        let b = shaped_guess(&tr, DEFAULT_TDS_FRACTION, 0.0);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

//! Seeded perturbations of a solution: its actuator controls (s̈1, s̈2 per interval)
//! moved by noise, its states kept, as a start that leaves the solution's basin for a
//! neighbouring one (basin hopping). A multi-start sweep's smoothing pass solves each
//! point from perturbations of its kept solution (`sweep/smooth.rs`).
//!
//! At alpha = 0 most local optima differ in the actuator profile: in `adsm sweep
//! --table1 --starts 8`, the SQP from one of these perturbations of k = 1e5's kept
//! optimum (J 1.5247, reached by every start of the family and every neighbour)
//! reached J 1.3967.

use crate::guess::{warm_start, NodeTrajectory};
use crate::starts::{splitmix, unit};
use crate::transcription::Transcription;

/// Standard deviation of a perturbation, relative to the largest magnitude of each
/// control (s̈1 over all intervals, s̈2 over the double-support ones).
pub const PERTURB_SIGMA: f64 = 0.2;

/// `traj` with each control value moved by uniform noise of standard deviation
/// `sigma` times that control's largest magnitude, drawn from SplitMix64 seeded by
/// `seed` (the same seed, the same perturbation).
pub fn perturbed(traj: &NodeTrajectory, sigma: f64, seed: u64) -> NodeTrajectory {
    // uniform on [−h, h] has standard deviation h/√3
    let half = sigma * 3f64.sqrt();
    let mut state = splitmix(seed);
    let mut out = traj.clone();
    for v in [&mut out.u1, &mut out.u2] {
        let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for x in v.iter_mut() {
            state = splitmix(state);
            *x += half * scale * (2.0 * unit(state) - 1.0);
        }
    }
    out
}

/// The physical start for `tr` from the perturbation `seed` of `traj` (inside the
/// bounds, slacks filled, as every warm start).
pub fn perturbed_start(tr: &Transcription, traj: &NodeTrajectory, seed: u64) -> Vec<f64> {
    warm_start(tr, &perturbed(traj, PERTURB_SIGMA, seed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    #[test]
    fn a_perturbation_moves_only_the_controls_and_is_seeded() {
        let p = Params::builder().mesh(4, 8).build().unwrap();
        let tr = Transcription::new(&p);
        let x = crate::guess::default_guess(&tr);
        let traj = NodeTrajectory::from_vars(&tr, &x);
        let a = perturbed(&traj, 0.2, 7);
        assert_eq!(a, perturbed(&traj, 0.2, 7), "the same seed, the same start");
        assert_ne!(a, perturbed(&traj, 0.2, 8));
        assert_eq!(
            (a.z1.clone(), a.z2.clone(), a.t_ds),
            (traj.z1.clone(), traj.z2.clone(), traj.t_ds)
        );
        for (u, v) in [(&a.u1, &traj.u1), (&a.u2, &traj.u2)] {
            let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(u.iter().zip(v).any(|(x, y)| x != y));
            assert!(u
                .iter()
                .zip(v)
                .all(|(x, y)| (x - y).abs() <= 0.2 * 3f64.sqrt() * scale));
        }
        assert!(perturbed(&traj, 0.0, 3) == traj);
    }
}

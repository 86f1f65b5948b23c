//! Seeded perturbations of a solution: its actuator controls (s̈1, s̈2 per interval)
//! moved by noise, its states kept or moved by smooth bumps, as a start that leaves the solution's basin for a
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

/// Amplitude of a state perturbation ([`perturbed_states`]), relative to each
/// state's range over the nodes.
pub const STATE_SIGMA: f64 = 0.03;

/// `traj` perturbed as [`perturbed`] (controls, `sigma`), and each state (x, y, ẋ,
/// ẏ, s1, ṡ1 of leg 1 and s2, ṡ2 of leg 2) moved by a smooth bump: the sum of
/// `a_m sin(m π τ)` over m = 1, 2, τ the node's place in the step (0 to 1, so the
/// heel strike and toe-off nodes keep their values), each `a_m` uniform of standard
/// deviation `sigma_z` times the state's range over the nodes. Seeded by `seed`.
pub fn perturbed_states(
    traj: &NodeTrajectory,
    sigma: f64,
    sigma_z: f64,
    seed: u64,
) -> NodeTrajectory {
    let mut out = perturbed(traj, sigma, seed);
    let mut state = splitmix(seed ^ 0x5eed_57a7e5);
    for c in 0..6 {
        let mut col: Vec<f64> = out.z1.iter().map(|z| z[c]).collect();
        bump(&mut col, sigma_z, &mut state);
        for (z, v) in out.z1.iter_mut().zip(col) {
            z[c] = v;
        }
    }
    for c in 0..2 {
        let mut col: Vec<f64> = out.z2.iter().map(|z| z[c]).collect();
        bump(&mut col, sigma_z, &mut state);
        for (z, v) in out.z2.iter_mut().zip(col) {
            z[c] = v;
        }
    }
    out
}

/// Add to `col` (one state over the nodes) the smooth bump of [`perturbed_states`],
/// its two amplitudes drawn from `state`.
fn bump(col: &mut [f64], sigma_z: f64, state: &mut u64) {
    let lo = col.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let range = if hi > lo { hi - lo } else { 0.0 };
    let half = sigma_z * 3f64.sqrt() * range;
    let mut a = [0.0; 2];
    for am in a.iter_mut() {
        *state = splitmix(*state);
        *am = half * (2.0 * unit(*state) - 1.0);
    }
    let last = col.len().saturating_sub(1).max(1) as f64;
    let pi = std::f64::consts::PI;
    for (i, x) in col.iter_mut().enumerate() {
        let tau = i as f64 / last;
        *x += a[0] * (pi * tau).sin() + a[1] * (2.0 * pi * tau).sin();
    }
}

/// The physical start for `tr` from the perturbation `seed` of `traj` (inside the
/// bounds, slacks filled, as every warm start).
pub fn perturbed_start(tr: &Transcription, traj: &NodeTrajectory, seed: u64) -> Vec<f64> {
    warm_start(tr, &perturbed(traj, PERTURB_SIGMA, seed))
}

/// [`perturbed_start`] with the states moved too ([`perturbed_states`],
/// [`STATE_SIGMA`]).
pub fn perturbed_states_start(tr: &Transcription, traj: &NodeTrajectory, seed: u64) -> Vec<f64> {
    warm_start(
        tr,
        &perturbed_states(traj, PERTURB_SIGMA, STATE_SIGMA, seed),
    )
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

    #[test]
    fn a_state_perturbation_is_smooth_keeps_the_end_nodes_and_is_seeded() {
        let p = Params::builder().mesh(4, 8).build().unwrap();
        let tr = Transcription::new(&p);
        let x = crate::guess::default_guess(&tr);
        let traj = NodeTrajectory::from_vars(&tr, &x);
        let a = perturbed_states(&traj, 0.2, 0.03, 7);
        assert_eq!(a, perturbed_states(&traj, 0.2, 0.03, 7));
        let u = perturbed(&traj, 0.2, 7);
        assert_eq!(
            (&a.u1, &a.u2),
            (&u.u1, &u.u2),
            "the controls as `perturbed`"
        );
        let last = traj.z1.len() - 1;
        for c in 0..6 {
            assert!((a.z1[0][c] - traj.z1[0][c]).abs() < 1e-12);
            assert!((a.z1[last][c] - traj.z1[last][c]).abs() < 1e-9);
            let col: Vec<f64> = traj.z1.iter().map(|z| z[c]).collect();
            let range = col.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - col.iter().copied().fold(f64::INFINITY, f64::min);
            for (z, y) in a.z1.iter().zip(&traj.z1) {
                // two bumps, each at most sqrt(3) sigma_z times the range
                assert!((z[c] - y[c]).abs() <= 2.0 * 0.03 * 3f64.sqrt() * range + 1e-12);
            }
        }
        assert!(a.z1.iter().zip(&traj.z1).any(|(z, y)| z != y));
        assert!(perturbed_states(&traj, 0.0, 0.0, 3) == traj);
    }
}

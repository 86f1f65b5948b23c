//! Parameter sweeps (docs/formulation.md §7, the paper's Table 1) with continuation, run as
//! independent deterministic chains in parallel, and their output files.
//!
//! # Continuation policy
//!
//! A sweep is split into `segments` contiguous chains (default 1). In a chain the
//! first point is solved from the default guess ("cold"). With `warm = true` every
//! later point is first solved warm from the chain's most recent converged solution
//! (normally the previous point: trajectory and multipliers, [`crate::solve`](fn@crate::solve)'s
//! `init`). That result is *checked*; the point is also solved cold when
//!
//! * the warm solve did not succeed ([`Status::is_success`](crate::sqp::Status::is_success)), or
//! * it jumped against the previous converged point: J changed by more than
//!   [`J_JUMP_REL`] (50 %) relative, or T_DS or T_stance by more than
//!   [`TIME_JUMP_S`] (0.05 s), or
//! * the spec's [`Guard`] is [`Guard::Always`] (the default): every warm point is also
//!   solved cold (and so every point gets the backward pass), because at alpha = 0 a
//!   warm and a cold start often end in different local optima without any jump. (With
//!   [`Guard::Jumps`] the stiffness chain once followed a branch of J ≈ 7–8.6 from
//!   k = 1e4 to 1e5, where the cold solves reach 0.3–2.8.)
//!
//! Of the attempts, a successful one beats a failed one, and among successful ones
//! the lower J wins (ties: the neighbour). Between failures the lower constraint
//! violation wins.
//!
//! After the forward pass a backward pass tries the *other* neighbour: point i is
//! re-solved warm from point i+1's kept solution when i failed, when i+1 was
//! checked (a cold retry was made there) or when i+1 was itself improved by the
//! backward pass; the result replaces i's only if it is better by more than
//! [`BACKWARD_GAIN`] relative in J (or converges where i had failed). This repairs
//! a chain that followed a worse local optimum before a jump.
//!
//! The row records which start won ([`Start`]), why a cold retry was made
//! ([`Retry`]) and every attempt. Cost: one extra cold solve per checked point (the
//! `--cold` cost at those points only) plus one warm solve per backward try; points
//! that pass the check cost one warm solve. With `warm = false` every point is
//! solved cold once, with no backward pass.
//!
//! With `starts` > 1 ([`SweepSpec::starts`]) every cold solve is the best of the
//! point's start family ([`crate::starts`], solved in parallel), the single-start
//! chains by both methods run beside the forward pass, and the backward pass becomes
//! the smoothing pass (`smooth.rs`): every point re-solved from both neighbours' best
//! solutions until nothing improves, then from seeded perturbations of its own
//! ([`crate::perturb`]), from the far points of its chain, from new perturbations
//! where its solution changed, and from its neighbours after each. Each row lists the distinct
//! optima found over all its attempts ([`SweepRow::optima`]).
//!
//! A point never aborts the sweep: a failed solve is a row with its status.
//!
//! Sweeps run together (`adsm sweep --table1`) that hold the same problem (Table 1's
//! k = 5e4, c = 100, alpha = 0 is in the stiffness and the weight sweep) give it the
//! best solution any of them reached (`shared.rs`); in a continuation sweep its
//! neighbours are then re-solved from it, outwards, while that lowers their J
//! (`spread.rs`), and with `starts` > 1 the rows that took a new solution are
//! re-solved from perturbations of it, the improved ones spread again.
//!
//! # Determinism
//!
//! Each chain is sequential and depends only on its spec and settings, so results
//! (all but wall times) are the same whatever the number of threads; chains run on
//! the current rayon pool. Without continuation every point is a chain of its own.
//!
//! Files: `spec.rs` (what to sweep), `rows.rs` (what a sweep returns), `bookkeeping.rs`
//! (a row from its kept solution, and a re-solve taken into it), `chain.rs` (the
//! continuation of one chain), `single_start.rs` (the single-start chains beside a
//! multi-start one), `smooth.rs` (the smoothing pass of a multi-start
//! sweep), `far.rs` (its restarts from non-neighbour points), `checkpoint.rs`, `run.rs` (chains in parallel), `shared.rs` (points
//! several sweeps of a run share), `spread.rs` (a shared solution re-solved along its
//! sweep), `output.rs` (the files of a run), `optima_report.rs` (`optima.csv`: the
//! distinct optima of every point).
//!
//! The policies measured against each other: `docs/solver.md`, section Sweeps.

mod bookkeeping;
mod chain;
mod checkpoint;
mod far;
mod gate;
mod optima_report;
mod output;
mod rows;
mod run;
mod shared;
mod single_start;
mod smooth;
mod spec;
mod spread;

pub use bookkeeping::BACKWARD_GAIN;
pub use chain::{
    family_size, jump, J_JUMP_REL, TIME_JUMP_S, UNIMODAL_MIN_ALPHA, UNIMODAL_MIN_C, UNIMODAL_STARTS,
};
pub use checkpoint::Checkpoint;
pub use far::{FAR_MAX_ALPHA, FAR_MAX_ITER, FAR_MIN_DISTANCE};
pub use optima_report::{is_kept, optima_csv, optima_spread, OPTIMA_HEADER};
pub use output::{
    curves_csv, results_json, summary_csv, timings_csv, write_outputs, SUMMARY_HEADER,
    TIMINGS_HEADER,
};
pub use rows::{no_progress, Attempt, PointEvent, Progress, Retry, Start, SweepResult, SweepRow};
pub use run::{run_sweep, run_sweeps, run_sweeps_checkpointed, with_threads};
pub use smooth::{
    BEAM_WIDTH, FAR_STAGES, LATER_PERTURBATIONS, MAX_SMOOTH_ROUNDS, PERTURBATIONS,
    PERTURB_MAX_ALPHA, PERTURB_MIN_OPTIMA, PERTURB_STAGES, STATE_PERTURBATIONS,
};
pub use spec::{
    table1_base, table1_held, table1_values, Guard, SweepParam, SweepSpec, FIG4_CASES,
    TABLE1_SPEED, TABLE1_STEP_LENGTH,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::AdsmError;
    use crate::params::Mesh;

    #[test]
    fn table1_has_twenty_values_each() {
        for p in SweepParam::ALL {
            let v = table1_values(p);
            assert_eq!(v.len(), 20, "{p}");
            assert!(v.windows(2).all(|w| w[0] < w[1]), "{p}: {v:?}");
        }
        let k = table1_values(SweepParam::K);
        assert_eq!((k[0], k[19]), (5e3, 1e5));
        let c = table1_values(SweepParam::C);
        assert_eq!(&c[..4], &[0.0, 1e3, 2.5e3, 5e3]);
        assert_eq!(&c[16..], &[3.75e4, 4e4, 5e4, 6e4]);
        let a = table1_values(SweepParam::Alpha);
        assert_eq!((a[0], a[8], a[19]), (0.0, 2.5e-4, 1.0));
    }

    #[test]
    fn unimodal_points_take_a_smaller_family() {
        let m = Mesh { n_ds: 3, n_ss: 4 };
        let at = |param, i| {
            let s = SweepSpec::table1(param, m).unwrap();
            family_size(&s.point_params(i).unwrap(), 8)
        };
        // the stiffness sweep, the damping sweep's c < 7500, the weight sweep's
        // alpha < 2.5e-4: every start
        assert!((0..20).all(|i| at(SweepParam::K, i) == 8));
        assert_eq!((0..20).filter(|&i| at(SweepParam::C, i) == 8).count(), 4);
        assert_eq!(
            (0..20).filter(|&i| at(SweepParam::Alpha, i) == 8).count(),
            8
        );
        assert_eq!(at(SweepParam::C, 4), UNIMODAL_STARTS);
        assert_eq!(at(SweepParam::Alpha, 8), UNIMODAL_STARTS);
        let p = SweepSpec::table1(SweepParam::Alpha, m)
            .unwrap()
            .point_params(19)
            .unwrap();
        assert_eq!(family_size(&p, 1), 1, "a single start stays one");
        assert_eq!(family_size(&p, 2), 2);
    }

    #[test]
    fn table1_base_holds_the_table_values() {
        let m = Mesh { n_ds: 3, n_ss: 4 };
        let b = table1_base(SweepParam::C, m).unwrap();
        assert_eq!(
            (b.k, b.alpha, b.speed, b.step_length),
            (2e4, 0.0, 1.25, 0.62)
        );
        let b = table1_base(SweepParam::Alpha, m).unwrap();
        assert_eq!((b.k, b.c), (5e4, 100.0));
        let b = table1_base(SweepParam::K, m).unwrap();
        assert_eq!((b.c, b.alpha), (100.0, 0.0));
    }

    #[test]
    fn chains_cover_all_points_in_order() {
        let mut s = SweepSpec::table1(SweepParam::K, Mesh::default()).unwrap();
        s.segments = 3;
        let c = s.chains();
        assert_eq!(c, vec![0..6, 6..13, 13..20]);
        s.segments = 0;
        assert!(s.validate().is_err());
        s.segments = 1;
        s.values.push(-1.0);
        assert!(matches!(
            s.validate(),
            Err(AdsmError::InvalidParameter { field, .. }) if field == "k"
        ));
    }
}

//! Reliability: the readers of user files never panic on arbitrary input and say
//! what is wrong; the same inputs give bit-identical results.

use adsm::reference::parse_reference;
use adsm::{solve, Params, Settings, Solution};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    /// Arbitrary bytes (as lossy UTF-8) into the reference-CSV reader: Ok or an error
    /// naming the source and a line, never a panic.
    #[test]
    fn reference_reader_survives_arbitrary_input(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = parse_reference(&text, "fuzz.csv") {
            let m = e.to_string();
            prop_assert!(m.contains("fuzz.csv") && m.contains("line"), "{m}");
        }
    }

    /// CSV-shaped noise: header plus rows of random tokens.
    #[test]
    fn reference_reader_survives_csv_shaped_noise(
        rows in prop::collection::vec(prop::collection::vec(prop_oneof![
            Just("0".to_string()), Just("nan".to_string()), Just("".to_string()), Just("1e400".to_string()),
            Just("-5".to_string()), Just("101".to_string()), Just("x".to_string()),
            (0.0f64..100.0).prop_map(|v| format!("{v}")),
        ], 0..4), 0..40),
    ) {
        let mut text = String::from("# comment\nstance_pct,mean_bw,sd_bw\n");
        for r in rows {
            text.push_str(&r.join(","));
            text.push('\n');
        }
        if let Err(e) = parse_reference(&text, "noise.csv") {
            prop_assert!(e.to_string().contains("line"), "{e}");
        }
    }

    /// Arbitrary text into the warm-start JSON reader: Ok or InvalidGuess, never a panic.
    #[test]
    fn solution_json_reader_survives_arbitrary_input(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = Solution::from_json(&text);
    }
}

/// A valid solution JSON with its trajectory mangled is refused by `solve` with a
/// clear message, not a panic.
#[test]
fn mangled_warm_start_is_rejected() {
    let p = Params::builder().mesh(3, 4).build().unwrap();
    let st = Settings::builder().max_iter(3).build().unwrap();
    let mut sol = solve(&p, &st, None).unwrap();
    sol.trajectory.z1.pop();
    let e = solve(&p, &st, Some(&sol)).unwrap_err().to_string();
    assert!(e.contains("initial guess") && e.contains("lengths"), "{e}");
    let mut sol2 = solve(&p, &st, None).unwrap();
    sol2.trajectory.t_ds = f64::NAN;
    let e = solve(&p, &st, Some(&sol2)).unwrap_err().to_string();
    assert!(e.contains("non-finite"), "{e}");
}

/// Same inputs, same bits: two solves agree exactly (objective, trajectory, curves).
#[test]
fn solves_are_bit_identical() {
    let p = Params::builder()
        .k(2e4)
        .c(2e4)
        .alpha(0.0)
        .mesh(6, 10)
        .build()
        .unwrap();
    let a = solve(&p, &Settings::default(), None).unwrap();
    let b = solve(&p, &Settings::default(), None).unwrap();
    assert_eq!(a.j.to_bits(), b.j.to_bits());
    assert_eq!(a.info.iterations, b.info.iterations);
    assert_eq!(a.trajectory, b.trajectory);
    assert!(a
        .vgrf_101
        .iter()
        .zip(&b.vgrf_101)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_eq!(a.multipliers.len(), b.multipliers.len());
    assert!(a
        .multipliers
        .iter()
        .zip(&b.multipliers)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
}

/// A point made to fail (k = 1 N/m cannot carry the body: the static deflection is
/// 684 m) is a row with its failure status, and every other point's result is exactly
/// what the sweep gives without it.
#[test]
fn failing_point_leaves_the_other_points_intact() {
    use adsm::sweep::{no_progress, run_sweep, table1_base, SweepParam, SweepSpec};
    let base = table1_base(SweepParam::K, adsm::Mesh { n_ds: 3, n_ss: 4 }).unwrap();
    let st = Settings::builder().max_iter(200).build().unwrap();
    let with_bad = SweepSpec::new(SweepParam::K, vec![2e4, 1.0, 3e4], base.clone());
    let without = SweepSpec::new(SweepParam::K, vec![2e4, 3e4], base);
    let a = run_sweep(&with_bad, &st, None, &no_progress).unwrap();
    let b = run_sweep(&without, &st, None, &no_progress).unwrap();
    assert_eq!(a.rows.len(), 3);
    assert!(
        !a.rows[1].is_success(),
        "k = 1 N/m should fail, got {:?}",
        a.rows[1].status
    );
    for (ra, rb) in [(&a.rows[0], &b.rows[0]), (&a.rows[2], &b.rows[1])] {
        assert_eq!(ra.value, rb.value);
        assert_eq!(ra.status, rb.status);
        assert_eq!(
            ra.summary.j.to_bits(),
            rb.summary.j.to_bits(),
            "k = {}",
            ra.value
        );
    }
}

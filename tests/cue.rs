//! The cue-quality table of docs/cueing.md: every built-in scenario in
//! every washout mode (fixed, fuzzy, mpc) through the chain, scored through
//! the vestibular models (`hexacue sim --cue-table` prints the same). With
//! the default config the fuzzy washout must beat the fixed one on every
//! scenario's score (the fitness 1/ΣRMS of the perceived error), MPC must
//! beat fuzzy where the docs say it does, and no mode may make the washout
//! break a limit.

use hexacue_common::config::Config;
use hexacue_sim::cue::{builtin_rows, markdown};

#[test]
fn fuzzy_beats_fixed_and_mpc_keeps_within_limits_on_every_builtin_scenario() {
    let rows = builtin_rows(&Config::default()).expect("scores");
    println!("{}", markdown(&rows));
    assert_eq!(rows.len(), 12);
    for triple in rows.chunks(3) {
        let (fixed, fuzzy, mpc) = (&triple[0], &triple[1], &triple[2]);
        assert_eq!(
            (fixed.mode.as_str(), fuzzy.mode.as_str(), mpc.mode.as_str()),
            ("fixed", "fuzzy", "mpc")
        );
        assert!(
            fuzzy.scores.fitness > fixed.scores.fitness,
            "{}: fuzzy {:.4} vs fixed {:.4}",
            fixed.scenario,
            fuzzy.scores.fitness,
            fixed.scores.fitness
        );
        // MPC beats fuzzy on the rides with sustained cues (not on the
        // 0.5 Hz sine: docs/washout.md, "Model-predictive mode").
        if fixed.scenario != "sine" {
            assert!(
                mpc.scores.fitness > fuzzy.scores.fitness,
                "{}: mpc {:.4} vs fuzzy {:.4}",
                fixed.scenario,
                mpc.scores.fitness,
                fuzzy.scores.fitness
            );
        }
        for r in triple {
            assert_eq!(r.limit_frames, 0, "{} {}: limit hit", r.scenario, r.mode);
            assert!(r.scores.workspace_peak < 1.0);
        }
        assert_eq!(
            mpc.interventions, 0,
            "{}: supervisor stepped in",
            mpc.scenario
        );
    }
}

//! The model-predictive mode in the offline chain (`hexacue sim`): the same
//! config and ride give the same records bit for bit, and an injected
//! solver failure is counted and answered by the classical output without
//! the supervisor stepping in.

use hexacue_common::config::washout::WashoutMode;
use hexacue_common::config::Config;
use hexacue_input::Scenario;
use hexacue_sim::chain::Chain;

fn run(cfg: &Config, inject_at: Option<usize>) -> (Vec<[f64; 6]>, Vec<[f64; 3]>, u64, u64) {
    let sc = Scenario::parse("builtin:random:1234", cfg).expect("scenario");
    let mut chain = Chain::new(cfg, sc).expect("chain");
    let (mut poses, mut felt) = (Vec::new(), Vec::new());
    for k in 0..1500 {
        if inject_at == Some(k) {
            chain.washout_mut().inject_mpc_failures(20);
        }
        let r = chain.step();
        poses.push(r.washout.pose.to_array());
        felt.push(r.washout.platform_specific_force_mps2);
    }
    let stats = chain.washout().mpc_stats().expect("mpc mode");
    (
        poses,
        felt,
        stats.fallbacks,
        chain.supervisor().interventions(),
    )
}

#[test]
fn the_mpc_chain_is_deterministic_and_falls_back_on_an_injected_failure() {
    let mut cfg = Config::default();
    cfg.washout.mode = WashoutMode::Mpc;
    let a = run(&cfg, None);
    let b = run(&cfg, None);
    assert_eq!(a.0, b.0, "poses differ between two identical runs");
    assert_eq!(a.1, b.1, "felt forces differ between two identical runs");
    assert_eq!(a.3, 0, "supervisor interventions");
    let c = run(&cfg, Some(600));
    assert!(
        c.2 >= a.2 + 20,
        "{} fallbacks vs {} without injection",
        c.2,
        a.2
    );
    assert_ne!(a.0[610], c.0[610], "the injected frames got another pose");
    assert_eq!(c.3, 0, "the fallback made the supervisor step in");
}

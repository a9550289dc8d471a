//! The scenario CSV reader on arbitrary text: never panics; an accepted
//! scenario samples to finite values everywhere.
#![no_main]

use hexacue_input::{Scenario, ScenarioFrame};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(s) = Scenario::from_csv_str(&text, "fuzz.csv", &Default::default()) {
        let d = s.duration_s();
        assert!(d.is_finite() && d >= 0.0);
        for t in [-1.0, 0.0, d * 0.25, d * 0.5, d, d + 1.0] {
            match s.sample(t) {
                ScenarioFrame::Driver(x) => {
                    assert!(x.steer_rad.is_finite() && x.pedal_torque_nm.is_finite());
                    assert!((0.0..=1.0).contains(&x.brake));
                }
                ScenarioFrame::Motion(m) => {
                    assert!(m.specific_force_mps2.iter().all(|v| v.is_finite()));
                }
            }
        }
    }
});

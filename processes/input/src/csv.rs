//! CSV scenario files.
//!
//! First non-empty, non-`#` line is the header; it decides the kind:
//! `t_s,steer_rad,pedal_torque_nm,brake` (driver inputs) or
//! `t_s,f_x,f_y,f_z,w_x,w_y,w_z` (vehicle motion, bypasses the dynamics).
//! Columns must appear in exactly that order. Times strictly increase.

use hexacue_common::wire::DriverInput;

use hexacue_common::config::plausibility::PlausibilityConfig;
use hexacue_common::plausibility::{check_vectors, Implausible};

use crate::scenario::{DriverKey, MotionKey, ScenarioError};

const DRIVER_HEADER: [&str; 4] = ["t_s", "steer_rad", "pedal_torque_nm", "brake"];
const MOTION_HEADER: [&str; 7] = ["t_s", "f_x", "f_y", "f_z", "w_x", "w_y", "w_z"];

/// A parsed table.
pub(crate) enum Table {
    Driver(Vec<DriverKey>),
    Motion(Vec<MotionKey>),
}

pub(crate) fn parse(
    text: &str,
    origin: &str,
    bounds: &PlausibilityConfig,
) -> Result<Table, ScenarioError> {
    let err = |line: usize, column: usize, message: String| ScenarioError::Csv {
        path: origin.to_string(),
        line,
        column,
        message,
    };
    // A UTF-8 byte-order mark (spreadsheet exports) is not part of the header.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hline, header) = lines
        .next()
        .ok_or_else(|| err(1, 1, "empty file: expected a header line".into()))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let expected: &[&str] = if names == DRIVER_HEADER {
        &DRIVER_HEADER
    } else if names == MOTION_HEADER {
        &MOTION_HEADER
    } else {
        let col = names
            .iter()
            .zip(DRIVER_HEADER.iter())
            .position(|(a, b)| a != b)
            .map_or(names.len().min(DRIVER_HEADER.len()) + 1, |p| p + 1);
        return Err(err(
            hline,
            col,
            format!(
                "unknown header `{header}`: expected `{}` (driver inputs) or `{}` (vehicle motion)",
                DRIVER_HEADER.join(","),
                MOTION_HEADER.join(",")
            ),
        ));
    };
    let mut rows: Vec<(f64, [f64; 6])> = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != expected.len() {
            return Err(err(
                line,
                fields.len().min(expected.len()) + 1,
                format!(
                    "expected {} fields ({}), found {}",
                    expected.len(),
                    expected.join(","),
                    fields.len()
                ),
            ));
        }
        let mut vals = [0.0f64; 7];
        for (c, f) in fields.iter().enumerate() {
            let v: f64 = f.parse().map_err(|_| {
                err(
                    line,
                    c + 1,
                    format!("`{f}` in column {} is not a number", expected[c]),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    line,
                    c + 1,
                    format!("{} must be finite, found `{f}`", expected[c]),
                ));
            }
            vals[c] = v;
        }
        if vals[0] <= last_t {
            return Err(err(
                line,
                1,
                format!(
                    "t_s = {} must be greater than the previous row's {}",
                    vals[0], last_t
                ),
            ));
        }
        if vals[0] < 0.0 {
            return Err(err(line, 1, format!("t_s = {} must be ≥ 0", vals[0])));
        }
        if expected.len() == DRIVER_HEADER.len() {
            if !(0.0..=1.0).contains(&vals[3]) {
                return Err(err(
                    line,
                    4,
                    format!("brake = {} must be within 0..1", vals[3]),
                ));
            }
            if vals[2] < 0.0 {
                return Err(err(
                    line,
                    3,
                    format!("pedal_torque_nm = {} must be ≥ 0", vals[2]),
                ));
            }
        }
        if expected.len() == MOTION_HEADER.len() {
            let f = [vals[1], vals[2], vals[3]];
            let w = [vals[4], vals[5], vals[6]];
            if let Err(e) = check_vectors(&f, &w, bounds) {
                let column = match e {
                    Implausible::TooLarge {
                        what: "angular velocity",
                        ..
                    } => 5,
                    _ => 2,
                };
                return Err(err(
                    line,
                    column,
                    format!("implausible vehicle motion: {e}"),
                ));
            }
        }
        last_t = vals[0];
        let mut rest = [0.0; 6];
        rest.copy_from_slice(&vals[1..7]);
        rows.push((vals[0], rest));
    }
    if rows.is_empty() {
        return Err(err(hline, 1, "no data rows after the header".into()));
    }
    Ok(if expected.len() == DRIVER_HEADER.len() {
        Table::Driver(
            rows.into_iter()
                .map(|(t_s, v)| DriverKey {
                    t_s,
                    input: DriverInput {
                        steer_rad: v[0],
                        pedal_torque_nm: v[1],
                        brake: v[2],
                    },
                })
                .collect(),
        )
    } else {
        Table::Motion(
            rows.into_iter()
                .map(|(t_s, v)| MotionKey {
                    t_s,
                    specific_force_mps2: [v[0], v[1], v[2]],
                    angular_velocity_rad_s: [v[3], v[4], v[5]],
                })
                .collect(),
        )
    })
}

#[cfg(test)]
mod tests {
    use crate::scenario::{Scenario, ScenarioError, ScenarioKind};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn arbitrary_text_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let text = String::from_utf8_lossy(&bytes);
            let _ = Scenario::from_csv_str(&text, "p.csv", &Default::default());
            // And text that starts with a valid header.
            let with_header = format!("t_s,steer_rad,pedal_torque_nm,brake\n{text}");
            if let Ok(s) = Scenario::from_csv_str(&with_header, "p.csv", &Default::default()) {
                prop_assert!(s.duration_s().is_finite());
            }
        }
    }

    fn err_at(text: &str) -> (usize, usize, String) {
        match Scenario::from_csv_str(text, "f.csv", &Default::default()) {
            Err(ScenarioError::Csv {
                line,
                column,
                message,
                ..
            }) => (line, column, message),
            other => panic!("expected a CSV error, got {other:?}"),
        }
    }

    #[test]
    fn motion_file_parses() {
        let s = Scenario::from_csv_str(
            "# comment\nt_s,f_x,f_y,f_z,w_x,w_y,w_z\n0,0,0,9.8,0,0,0\n1,1,0,9.8,0,0,0.1\n",
            "m.csv",
            &Default::default(),
        )
        .expect("parses");
        assert_eq!(s.kind(), ScenarioKind::Motion);
        assert_eq!(s.duration_s(), 1.0);
    }

    #[test]
    fn byte_order_mark_is_ignored() {
        let s = Scenario::from_csv_str(
            "\u{feff}t_s,steer_rad,pedal_torque_nm,brake\n0,0,1,0\n",
            "bom.csv",
            &Default::default(),
        )
        .expect("parses");
        assert_eq!(s.kind(), ScenarioKind::Driver);
    }

    #[test]
    fn implausible_motion_is_refused_at_its_line_and_column() {
        let (line, column, message) =
            err_at("t_s,f_x,f_y,f_z,w_x,w_y,w_z\n0,0,0,9.8,0,0,0\n1,1e9,0,9.8,0,0,0\n");
        assert_eq!((line, column), (3, 2), "{message}");
        assert!(message.contains("max_specific_force_mps2"), "{message}");
        let (line, column, message) = err_at("t_s,f_x,f_y,f_z,w_x,w_y,w_z\n0,0,0,9.8,0,0,25\n");
        assert_eq!((line, column), (2, 5), "{message}");
    }

    #[test]
    fn malformed_number_names_line_and_column() {
        let (l, c, m) = err_at("t_s,steer_rad,pedal_torque_nm,brake\n0,0,0,0\n1,0,abc,0\n");
        assert_eq!((l, c), (3, 3));
        assert!(m.contains("pedal_torque_nm"), "{m}");
    }

    #[test]
    fn wrong_field_count_and_bad_header_and_time_order() {
        let (l, _, m) = err_at("t_s,steer_rad,pedal_torque_nm,brake\n0,0,0\n");
        assert_eq!(l, 2);
        assert!(m.contains("expected 4 fields"), "{m}");
        let (l, c, m) = err_at("t_s,steer,pedal_torque_nm,brake\n0,0,0,0\n");
        assert_eq!((l, c), (1, 2));
        assert!(m.contains("expected"), "{m}");
        let (l, c, _) = err_at("t_s,steer_rad,pedal_torque_nm,brake\n1,0,0,0\n0.5,0,0,0\n");
        assert_eq!((l, c), (3, 1));
        let (l, c, _) = err_at("t_s,steer_rad,pedal_torque_nm,brake\n0,0,0,1.5\n");
        assert_eq!((l, c), (2, 4));
        let (_, _, m) = err_at("t_s,f_x,f_y,f_z,w_x,w_y,w_z\n0,NaN,0,9.8,0,0,0\n");
        assert!(m.contains("finite"), "{m}");
        let (_, _, m) = err_at("");
        assert!(m.contains("header"), "{m}");
    }
}

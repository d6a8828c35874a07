//! A [`GaitSpec`] written back as a gait file (docs/gait-format.md), so that
//! a gait found by `spider-gait tune` is a file like any other: read by
//! [`super::load_str`] to the same spec, edited by hand, checked in.
//!
//! Every field is written, defaults included, so the file does not depend on
//! a later version's defaults. Numbers are written in Rust's shortest
//! round-trip form, so reading the file back gives the same `f64`s.

use std::fmt::Write as _;

use super::{GaitSpec, NeutralRule, Timing};

/// The gait file of `spec`, after `comment` (each line written as a YAML
/// comment, `# ` prefixed; may be empty).
pub fn to_yaml(spec: &GaitSpec, comment: &str) -> String {
    let mut s = String::new();
    for line in comment.lines() {
        if line.is_empty() {
            s.push_str("#\n");
        } else {
            let _ = writeln!(s, "# {line}");
        }
    }
    let _ = writeln!(s, "name: {}", spec.name);
    if !spec.description.is_empty() {
        let _ = writeln!(s, "description: {}", quoted(&spec.description));
    }
    let in_place = spec.turn.is_some_and(|t| t.radius_mm.is_none());
    match spec.direction.name {
        _ if in_place => {}
        Some(d) => {
            let _ = writeln!(s, "direction: {}", d.name());
        }
        None => {
            let u = spec.direction.unit_body;
            let _ = writeln!(s, "direction: [{}, {}]", num(u.x), num(u.y));
        }
    }
    if let Some(t) = spec.turn {
        let cap = t.max_angle_rad.map_or(String::new(), |a| {
            format!(", max_deg_per_cycle: {}", num(crate::units::rad_to_deg(a)))
        });
        match t.radius_mm {
            Some(r) => {
                let _ = writeln!(
                    s,
                    "turn: {{towards: {}, radius_mm: {}{cap}}}",
                    t.sense.name(),
                    num(r)
                );
            }
            None => {
                let c = t.centre_body_mm;
                let _ = writeln!(
                    s,
                    "turn: {{towards: {}, centre_mm: [{}, {}]{cap}}}",
                    t.sense.name(),
                    num(c.x),
                    num(c.y)
                );
            }
        }
    }
    let order: Vec<String> = spec
        .swing_order
        .iter()
        .map(|l| l.number().to_string())
        .collect();
    let _ = writeln!(s, "swing_order: [{}]", order.join(", "));
    let _ = writeln!(s, "reach_fraction: {}", num(spec.reach_fraction));
    let _ = writeln!(s, "reach_clearance_mm: {}", num(spec.reach_clearance_mm));
    let _ = writeln!(s, "stance_height_mm: {}", num(spec.stance_height_mm));
    let _ = writeln!(s, "lift_height_mm: {}", num(spec.lift_height_mm));
    match spec.neutral {
        NeutralRule::Robot => s.push_str("neutral: robot\n"),
        NeutralRule::ReachMm(r) => {
            let _ = writeln!(s, "neutral: {{reach_mm: {}}}", num(r));
        }
        NeutralRule::FeetBody(feet) => {
            let pairs: Vec<String> = feet
                .iter()
                .map(|p| format!("[{}, {}]", num(p.x), num(p.y)))
                .collect();
            let _ = writeln!(s, "neutral: {{feet_body_mm: [{}]}}", pairs.join(", "));
        }
    }
    let f = spec.frames;
    let _ = writeln!(
        s,
        "frames: {{swing: {}, push: {}, sway: {}}}",
        f.swing, f.push, f.sway
    );
    let _ = writeln!(s, "push: {}", spec.push.name());
    let _ = writeln!(s, "sway: {}", spec.sway);
    match spec.timing {
        Timing::Uniform { cycle_time_ms } => {
            let _ = writeln!(s, "cycle_time_ms: {}", num(cycle_time_ms));
        }
        Timing::Servo(t) => {
            let _ = writeln!(
                s,
                "timing: {{frame_period_ms: {}, limit_fraction: {}}}",
                num(t.frame_period_ms),
                num(t.limit_fraction)
            );
            if let Some(floor) = t.min_cycle_time_ms {
                let _ = writeln!(s, "cycle_time_ms: {}", num(floor));
            }
        }
    }
    let _ = writeln!(
        s,
        "min_stability_margin_mm: {}",
        num(spec.min_stability_margin_mm)
    );
    let _ = writeln!(s, "max_joint_step_deg: {}", num(spec.max_joint_step_deg));
    let _ = writeln!(
        s,
        "min_swing_clearance_mm: {}",
        num(spec.min_swing_clearance_mm)
    );
    let _ = writeln!(s, "sag_compensation: {}", spec.sag_compensation);
    if let Some(k) = spec.knee {
        let _ = writeln!(s, "knee: {}", k.name());
    }
    s
}

/// The shortest text that reads back as `v` (`-150`, `0.75`).
fn num(v: f64) -> String {
    // `-0` would read back as 0.0 with the other sign; the value is the same
    // distance.
    if v == 0.0 {
        return "0".to_string();
    }
    format!("{v}")
}

/// A YAML double-quoted scalar of `text` (one line, JSON escapes, which
/// YAML's double-quoted style reads the same way).
fn quoted(text: &str) -> String {
    serde_json::to_string(text).unwrap_or_else(|_| "\"\"".to_string())
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::gait::load_str;

    fn round_trip(text: &str) {
        let p = Path::new("g.yaml");
        let spec = load_str(text, p).unwrap_or_else(|e| panic!("{e}"));
        let written = to_yaml(&spec, "found by a test\n\nsecond line");
        let back = load_str(&written, p).unwrap_or_else(|e| panic!("{e}\n{written}"));
        assert_eq!(back, spec, "{written}");
        assert!(written.starts_with("# found by a test\n#\n# second line\nname: "));
    }

    #[test]
    fn every_shipped_gait_and_example_reads_back_to_the_same_spec() {
        let mut n = 0;
        for dir in ["gaits", "docs/examples"] {
            for e in std::fs::read_dir(crate::test_support::shipped_path(dir)).unwrap() {
                let path = e.unwrap().path();
                if path.extension().is_some_and(|x| x == "yaml") {
                    let text = std::fs::read_to_string(&path).unwrap();
                    if text.starts_with("format:") || !text.contains("stance_height_mm") {
                        continue;
                    }
                    round_trip(&text);
                    n += 1;
                }
            }
        }
        assert!(n >= 6, "{n} gait files");
    }

    #[test]
    fn unnamed_directions_explicit_feet_floors_and_knees_read_back() {
        round_trip(
            "name: odd\ndescription: 'a \"quoted\" # text: with colons'\ndirection: [0.6, -0.8]\nswing_order: [2, 4, 3, 1]\nreach_fraction: 0.3\nstance_height_mm: -120.125\nlift_height_mm: 0.1\nneutral: {feet_body_mm: [[200, -150], [200, 150], [-200, 150], [-200, -150]]}\nframes: {swing: 4, push: 2}\ntiming: {frame_period_ms: 15, limit_fraction: 0.45}\ncycle_time_ms: 9000\nmin_stability_margin_mm: 0\nmax_joint_step_deg: 7.5\nknee: down\n",
        );
        round_trip(
            "name: plain\ndirection: left\nstance_height_mm: -100\nlift_height_mm: 30\nneutral: {reach_mm: 120}\nframes: {swing: 12, push: 4, sway: 2}\npush: shared\nsway: false\ncycle_time_ms: 4000\nmin_stability_margin_mm: 10\n",
        );
        round_trip(
            "name: arc\ndirection: [0.6, 0.8]\nturn: {towards: right, radius_mm: 733.25}\nstance_height_mm: -100\nlift_height_mm: 30\nframes: {swing: 12, push: 4, sway: 2}\ncycle_time_ms: 4000\nmin_stability_margin_mm: 10\n",
        );
        round_trip(
            "name: spin\nturn: {towards: left, centre_mm: [12.5, -3], max_deg_per_cycle: 20}\nstance_height_mm: -100\nlift_height_mm: 30\nframes: {swing: 12, push: 4, sway: 2}\ncycle_time_ms: 4000\nmin_stability_margin_mm: 10\n",
        );
    }
}

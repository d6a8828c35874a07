//! `spider-gait tune`: the fastest variant of a gait file that passes every
//! check, found by an exhaustive search of a small grid of its free
//! parameters (docs/gaits.md#tuning-spider-gait-tune).
//!
//! Every candidate is the gait file with the grid's values put in and
//! servo timing ([`Timing::Servo`]) in place of a uniform cycle time, so
//! that its speed is the fastest its servos allow at the file's share of
//! the limits. A candidate counts when it plans and passes
//! [`check`](super::check), whose `load` check holds every servo within
//! its allowance (`max_load_fraction`). The objective
//! orders them; ties keep grid order, so the result does not depend on the
//! number of threads.

use std::sync::atomic::{AtomicUsize, Ordering};

use super::check::ServoLoadPeak;
use super::{
    FrameCounts, GaitSpec, IssueKind, NeutralRule, PushStyle, ServoTiming, Timing, check, plan,
};
use crate::robot::Robot;

/// What `tune` maximises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Objective {
    /// Body speed (stride / cycle time), or for a turning gait its turning
    /// rate (°/s); ties go to the larger of the smaller of the static and
    /// zero-moment-point margins.
    #[default]
    Speed,
}

/// The values each free parameter takes; the grid is their product.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSpace {
    /// `reach_fraction`, at most 0.75 (the paper's ¾ rule).
    pub reach_fraction: Vec<f64>,
    /// `reach_clearance_mm`.
    pub reach_clearance_mm: Vec<f64>,
    /// `stance_height_mm`.
    pub stance_height_mm: Vec<f64>,
    /// `lift_height_mm`.
    pub lift_height_mm: Vec<f64>,
    /// `neutral`.
    pub neutral: Vec<NeutralRule>,
    /// `push`.
    pub push: Vec<PushStyle>,
    /// `sway`.
    pub sway: Vec<bool>,
}

/// A free parameter of the search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    /// `reach_fraction`.
    ReachFraction,
    /// `reach_clearance_mm`.
    ReachClearance,
    /// `stance_height_mm`.
    StanceHeight,
    /// `lift_height_mm`.
    LiftHeight,
    /// `neutral`.
    Neutral,
    /// `push`.
    Push,
    /// `sway`.
    Sway,
}

/// The paper's rule: a stride uses at most ¾ of the reachable segment.
pub const MAX_REACH_FRACTION: f64 = 0.75;

/// The step of the clearances tried around the file's (mm).
pub const CLEARANCE_STEP_MM: f64 = 15.0;

/// The lowest lift the default search tries (mm), unless the file's own
/// lift is lower.
pub const DEFAULT_MIN_LIFT_MM: f64 = 20.0;

impl SearchSpace {
    /// The grid around `base` (docs/gaits.md#tuning-spider-gait-tune): reach fractions
    /// 0.625 and 0.75 (and the file's, when at most 0.75); clearances the
    /// file's and 15 mm less (if not negative) and more; stance heights the file's −60, −40, −20, 0
    /// and +20 mm (below the body only); lifts the file's and 80 % and
    /// 60 % of it, none below `min_lift_mm` (or the file's lift, if lower);
    /// the neutral stance the file's and its reach 15 % shorter and longer
    /// (explicit feet stay as given); both push styles; sway on and off.
    pub fn around(base: &GaitSpec, robot: &Robot, min_lift_mm: f64) -> SearchSpace {
        let mut reach_fraction = vec![0.625, MAX_REACH_FRACTION];
        if base.reach_fraction <= MAX_REACH_FRACTION {
            reach_fraction.push(base.reach_fraction);
        }
        let c = base.reach_clearance_mm;
        let mut reach_clearance_mm: Vec<f64> = [c - CLEARANCE_STEP_MM, c, c + CLEARANCE_STEP_MM]
            .into_iter()
            .filter(|&v| v >= 0.0)
            .collect();
        let mut stance_height_mm: Vec<f64> = [-60.0, -40.0, -20.0, 0.0, 20.0]
            .iter()
            .map(|d| base.stance_height_mm + d)
            .filter(|&h| h < 0.0)
            .collect();
        let floor = min_lift_mm.min(base.lift_height_mm);
        let mut lift_height_mm: Vec<f64> = [1.0, 0.8, 0.6]
            .iter()
            .map(|k| base.lift_height_mm * k)
            .filter(|&l| l >= floor)
            .collect();
        let neutral = match base.neutral {
            NeutralRule::FeetBody(_) => vec![base.neutral],
            NeutralRule::Robot => {
                let r = robot.legs[0].neutral_reach_mm;
                vec![
                    NeutralRule::Robot,
                    NeutralRule::ReachMm(0.85 * r),
                    NeutralRule::ReachMm(1.15 * r),
                ]
            }
            NeutralRule::ReachMm(r) => vec![
                NeutralRule::ReachMm(0.85 * r),
                NeutralRule::ReachMm(r),
                NeutralRule::ReachMm(1.15 * r),
            ],
        };
        for v in [
            &mut reach_fraction,
            &mut reach_clearance_mm,
            &mut stance_height_mm,
            &mut lift_height_mm,
        ] {
            v.sort_by(f64::total_cmp);
            v.dedup();
        }
        SearchSpace {
            reach_fraction,
            reach_clearance_mm,
            stance_height_mm,
            lift_height_mm,
            neutral,
            push: vec![PushStyle::Single, PushStyle::Shared],
            sway: vec![true, false],
        }
    }

    /// Keeps `parameter` at `base`'s value (even a reach fraction above
    /// ¾: the file asked for it).
    pub fn fix(&mut self, parameter: Parameter, base: &GaitSpec) {
        match parameter {
            Parameter::ReachFraction => self.reach_fraction = vec![base.reach_fraction],
            Parameter::ReachClearance => self.reach_clearance_mm = vec![base.reach_clearance_mm],
            Parameter::StanceHeight => self.stance_height_mm = vec![base.stance_height_mm],
            Parameter::LiftHeight => self.lift_height_mm = vec![base.lift_height_mm],
            Parameter::Neutral => self.neutral = vec![base.neutral],
            Parameter::Push => self.push = vec![base.push],
            Parameter::Sway => self.sway = vec![base.sway],
        }
    }

    /// The number of candidates.
    pub fn len(&self) -> usize {
        self.radices().iter().product()
    }

    /// True when some parameter has no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn radices(&self) -> [usize; 7] {
        [
            self.reach_fraction.len(),
            self.reach_clearance_mm.len(),
            self.stance_height_mm.len(),
            self.lift_height_mm.len(),
            self.neutral.len(),
            self.push.len(),
            self.sway.len(),
        ]
    }

    /// Candidate `index` (0..len, the last parameter fastest): `base` with
    /// the grid's values and servo timing.
    pub fn candidate(&self, base: &GaitSpec, index: usize) -> GaitSpec {
        let mut digits = [0usize; 7];
        let mut rest = index;
        for (d, r) in digits.iter_mut().zip(self.radices()).rev() {
            *d = rest % r;
            rest /= r;
        }
        let mut spec = servo_timed(base);
        spec.reach_fraction = self.reach_fraction[digits[0]];
        spec.reach_clearance_mm = self.reach_clearance_mm[digits[1]];
        spec.stance_height_mm = self.stance_height_mm[digits[2]];
        spec.lift_height_mm = self.lift_height_mm[digits[3]];
        spec.neutral = self.neutral[digits[4]];
        spec.push = self.push[digits[5]];
        spec.sway = self.sway[digits[6]];
        spec
    }
}

/// `base` with servo timing: a servo-timed file keeps its timing and
/// frames; a uniformly timed one gets the default frame period and share of
/// the limits, the default fewest frames, and its cycle time as a floor
/// only when asked (`spider-gait tune` drops it: the point is speed).
pub fn servo_timed(base: &GaitSpec) -> GaitSpec {
    let mut spec = base.clone();
    if let Timing::Uniform { .. } = base.timing {
        spec.timing = Timing::Servo(ServoTiming {
            frame_period_ms: ServoTiming::DEFAULT_FRAME_PERIOD_MS,
            limit_fraction: ServoTiming::DEFAULT_LIMIT_FRACTION,
            min_cycle_time_ms: None,
        });
        spec.frames = FrameCounts {
            swing: 3,
            push: 1,
            sway: 1,
        };
    }
    spec
}

/// How one candidate did.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Its place in the grid.
    pub index: usize,
    /// The candidate.
    pub spec: GaitSpec,
    /// Its figures, or why it could not be planned.
    pub outcome: Result<Scores, String>,
    /// True when the figures are those of the [`screen`] (the candidate's
    /// path failed there, so it was not servo-timed).
    pub screened_out: bool,
}

/// The frames per phase of the [`screen`]: those of the shipped gaits.
pub const SCREEN_FRAMES: FrameCounts = FrameCounts {
    swing: 20,
    push: 8,
    sway: 8,
};

/// The checks whose result depends on the path alone, not on its timing.
pub const PATH_CHECKS: [IssueKind; 8] = [
    IssueKind::Plan,
    IssueKind::OutOfReach,
    IssueKind::JointLimit,
    IssueKind::FkMismatch,
    IssueKind::Slip,
    IssueKind::Stride,
    IssueKind::Margin,
    IssueKind::ServoLoad,
];

/// The first, cheap look at a candidate: its path planned with uniform
/// timing at [`SCREEN_FRAMES`] over a cycle long enough for no speed limit
/// to matter, and checked (after a quicker test of its sways,
/// [`first_sway_shortfall`](super::plan::first_sway_shortfall)). A
/// candidate whose path fails a [`PATH_CHECKS`]
/// check there (a servo over its load allowance among them) has a path
/// that fails somewhere, whatever its timing; servo timing (several times
/// slower to plan) is spent only on the others. `None` when it passes.
pub fn screen(robot: &Robot, spec: &GaitSpec, index: usize) -> Option<Evaluation> {
    let dropped = |outcome| Evaluation {
        index,
        spec: spec.clone(),
        outcome,
        screened_out: true,
    };
    // A sway that falls short is a `plan` failure; found without planning
    // the rest of the cycle.
    match super::plan::first_sway_shortfall(robot, spec) {
        Err(e) => return Some(dropped(Err(e.to_string()))),
        Ok(Some(note)) => return Some(dropped(Err(note))),
        Ok(None) => {}
    }
    let mut quick = spec.clone();
    quick.frames = SCREEN_FRAMES;
    quick.timing = Timing::Uniform {
        cycle_time_ms: 3_600_000.0,
    };
    let mut e = evaluate(robot, &quick, index);
    let fails = match &e.outcome {
        Err(_) => true,
        Ok(s) => s.failed.iter().any(|k| PATH_CHECKS.contains(k)),
    };
    fails.then(|| {
        e.spec = spec.clone();
        e.screened_out = true;
        e
    })
}

/// The figures of a planned candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Scores {
    /// Stride (mm).
    pub stride_mm: f64,
    /// Cycle time (ms).
    pub cycle_time_ms: f64,
    /// Speed (mm/s).
    pub speed_mm_s: f64,
    /// Turning rate (°/s, its size; 0 for a straight gait).
    pub turn_deg_s: f64,
    /// Frames per cycle.
    pub frames: usize,
    /// Smallest static margin (mm).
    pub min_margin_mm: f64,
    /// Smallest zero-moment-point margin (mm).
    pub min_zmp_margin_mm: f64,
    /// The servo that uses most of its load allowance.
    pub load: Option<ServoLoadPeak>,
    /// The kinds of check that failed, each once, in check order.
    pub failed: Vec<IssueKind>,
}

impl Scores {
    /// True when every check passed (every servo within its allowance
    /// among them).
    pub fn passes(&self) -> bool {
        self.failed.is_empty()
    }
}

impl Evaluation {
    /// The figures of a candidate that passes.
    pub fn passing(&self) -> Option<&Scores> {
        if self.screened_out {
            return None;
        }
        self.outcome.as_ref().ok().filter(|s| s.passes())
    }
}

/// Plans and checks `spec`.
pub fn evaluate(robot: &Robot, spec: &GaitSpec, index: usize) -> Evaluation {
    let outcome = plan(robot, spec).map_err(|e| e.to_string()).map(|table| {
        let report = check(robot, &table);
        let mut failed: Vec<IssueKind> = Vec::new();
        for i in &report.issues {
            if !failed.contains(&i.kind) {
                failed.push(i.kind);
            }
        }
        Scores {
            stride_mm: table.stride_mm,
            cycle_time_ms: table.cycle_time_ms,
            speed_mm_s: table.speed_mm_s(),
            turn_deg_s: table.turn_rate_deg_s().abs(),
            frames: table.frames.len(),
            min_margin_mm: report.min_margin.0,
            min_zmp_margin_mm: report.min_zmp_margin.0,
            load: report.max_servo_load,
            failed,
        }
    });
    Evaluation {
        index,
        spec: spec.clone(),
        outcome,
        screened_out: false,
    }
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneReport {
    /// The file as given, evaluated as it is (its own timing).
    pub base: Evaluation,
    /// Candidates evaluated.
    pub evaluated: usize,
    /// Of those, the ones the [`screen`] dropped.
    pub screened_out: usize,
    /// The candidates that pass, best first.
    pub ranked: Vec<Evaluation>,
    /// Why the others fail: each check's name (`plan` also for a candidate
    /// that cannot be planned) with
    /// the number of candidates it fails, most first.
    pub failures: Vec<(&'static str, usize)>,
}

impl TuneReport {
    /// The best candidate, if any passes.
    pub fn best(&self) -> Option<&Evaluation> {
        self.ranked.first()
    }
}

/// Evaluates every candidate of `space` around `base` on `threads` threads
/// (at least one), calling `progress` with the count done so far; the
/// report does not depend on `threads`.
pub fn tune(
    robot: &Robot,
    base: &GaitSpec,
    space: &SearchSpace,
    objective: Objective,
    threads: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> TuneReport {
    let n = space.len();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let mut all: Vec<Evaluation> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads.max(1))
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= n {
                            break;
                        }
                        let spec = space.candidate(base, i);
                        let e =
                            screen(robot, &spec, i).unwrap_or_else(|| evaluate(robot, &spec, i));
                        mine.push(e);
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                    }
                    mine
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    all.sort_by_key(|e| e.index);
    let evaluated = all.len();
    let screened_out = all.iter().filter(|e| e.screened_out).count();
    let failures = failure_counts(&all);
    let mut ranked: Vec<Evaluation> = all.into_iter().filter(|e| e.passing().is_some()).collect();
    let key = |e: &Evaluation| {
        let s = e.passing().expect("ranked candidates pass");
        match objective {
            // A turning gait (all candidates of one turn) by its turning
            // rate.
            Objective::Speed if s.turn_deg_s > 0.0 => {
                (s.turn_deg_s, s.min_margin_mm.min(s.min_zmp_margin_mm))
            }
            Objective::Speed => (s.speed_mm_s, s.min_margin_mm.min(s.min_zmp_margin_mm)),
        }
    };
    ranked.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        kb.0.total_cmp(&ka.0)
            .then(kb.1.total_cmp(&ka.1))
            .then(a.index.cmp(&b.index))
    });
    TuneReport {
        base: evaluate(robot, base, usize::MAX),
        evaluated,
        screened_out,
        ranked,
        failures,
    }
}

/// The failures of the candidates that do not pass (see
/// [`TuneReport::failures`]).
fn failure_counts(all: &[Evaluation]) -> Vec<(&'static str, usize)> {
    let mut counts: Vec<(&'static str, usize)> = Vec::new();
    let mut add = |name: &'static str| match counts.iter_mut().find(|(n, _)| *n == name) {
        Some((_, c)) => *c += 1,
        None => counts.push((name, 1)),
    };
    for e in all.iter().filter(|e| e.passing().is_none()) {
        match &e.outcome {
            Err(_) => add(IssueKind::Plan.name()),
            Ok(s) => {
                // A screened-out candidate's timing checks are those of the
                // screen's timing, not its own: only its path checks count.
                for k in s
                    .failed
                    .iter()
                    .filter(|k| !e.screened_out || PATH_CHECKS.contains(k))
                {
                    add(k.name());
                }
            }
        }
    }
    counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first shipped forward gait (-110 mm stance, 40 mm lift).
    fn paper_stance() -> (Robot, GaitSpec) {
        let robot = crate::test_support::shipped_robot();
        let spec = crate::test_support::gait_file("docs/examples/forward-paper-stance.yaml");
        (robot, spec)
    }

    #[test]
    fn the_grid_around_the_paper_stance_forward_gait() {
        let (robot, spec) = paper_stance();
        let space = SearchSpace::around(&spec, &robot, DEFAULT_MIN_LIFT_MM);
        assert_eq!(space.reach_fraction, [0.625, 0.75]);
        assert_eq!(space.reach_clearance_mm, [15.0, 30.0, 45.0]);
        assert_eq!(
            space.stance_height_mm,
            [-170.0, -150.0, -130.0, -110.0, -90.0]
        );
        assert_eq!(space.lift_height_mm, [24.0, 32.0, 40.0]);
        assert_eq!(space.neutral.len(), 3);
        assert_eq!(space.len(), 2 * 3 * 5 * 3 * 3 * 2 * 2);
        // Every index decodes to a distinct candidate, and the last
        // parameter varies fastest.
        let a = space.candidate(&spec, 0);
        let b = space.candidate(&spec, 1);
        assert!(a.sway && !b.sway);
        assert_eq!(a.reach_fraction, 0.625);
        let last = space.candidate(&spec, space.len() - 1);
        assert_eq!(
            (last.reach_fraction, last.stance_height_mm, last.sway),
            (0.75, -90.0, false)
        );
        assert!(matches!(a.timing, Timing::Servo(_)));
    }

    #[test]
    fn a_fixed_parameter_keeps_the_file_value() {
        let (robot, mut spec) = paper_stance();
        spec.reach_fraction = 0.9;
        let mut space = SearchSpace::around(&spec, &robot, DEFAULT_MIN_LIFT_MM);
        let n = space.len();
        for p in [Parameter::ReachFraction, Parameter::Push, Parameter::Sway] {
            space.fix(p, &spec);
        }
        assert_eq!(space.len(), n / 2 / 2 / 2);
        for i in 0..space.len() {
            let c = space.candidate(&spec, i);
            assert_eq!((c.reach_fraction, c.push, c.sway), (0.9, spec.push, true));
        }
    }

    #[test]
    fn a_lift_below_the_floor_is_not_tried_and_a_high_fraction_is_capped() {
        let (robot, mut spec) = paper_stance();
        spec.reach_fraction = 0.9;
        spec.lift_height_mm = 30.0;
        spec.stance_height_mm = -20.0;
        let space = SearchSpace::around(&spec, &robot, 20.0);
        assert_eq!(space.reach_fraction, [0.625, 0.75]);
        assert_eq!(space.lift_height_mm, [24.0, 30.0]);
        // -20 + 20 = 0 is not below the body.
        assert_eq!(space.stance_height_mm, [-80.0, -60.0, -40.0, -20.0]);
    }
}

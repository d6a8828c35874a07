//! Kinematic calibration from measured foot positions (`spider-ik
//! calibrate`, docs/calibration.md). The only module that uses faer.
//!
//! Per leg, the model is the robot's forward kinematics with
//!
//! - joint zero offsets δ (servo horn misalignment): the joint stands at
//!   `q_cmd + δ` when `q_cmd` is commanded through the current calibration;
//! - optionally the link lengths a1, a2, a3 (DH `a_mm`);
//! - optionally the mount position x, y, z (the mount yaw is not estimated:
//!   it turns the leg about the same vertical axis as the coxa offset, so
//!   the two cannot be told apart).
//!
//! The parameters minimise the stacked residuals `FK(params, q_cmd) − p_meas`
//! (body frame, mm) by Levenberg–Marquardt. Each step is the least-squares
//! solution of the column-scaled, damped system `[J D⁻¹; √λ I] y = [−r; 0]`
//! by faer's QR. At the solution, faer's SVD of `J D⁻¹` gives the rank, the
//! condition number and the covariance `σ² D⁻¹ V S⁻² Vᵀ D⁻¹` with
//! `σ² = RSS / (m − n)`, whose diagonal gives the standard errors.
//!
//! nalgebra's dense matrices are column-major, so faer views them without a
//! copy through `MatRef::from_column_major_slice` (faer-ext does not support
//! nalgebra 0.35).

use std::io::Read;
use std::path::Path;

use faer::MatRef;
use faer::linalg::solvers::SolveLstsq;
use nalgebra::{DMatrix, DVector, Point3, Vector3};
use serde::Serialize;

use crate::io::columns::{LineError, NamedCsv};
use crate::kinematics::joint_frames_leg;
use crate::robot::{Leg, LegId, Robot};
use crate::units::{deg_to_rad, rad_to_deg};

/// Which parameters are estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamSet {
    /// The three joint zero offsets.
    Offsets,
    /// Offsets and the link lengths a1, a2, a3.
    OffsetsLinks,
    /// Offsets, link lengths and the mount position x, y, z.
    All,
}

impl ParamSet {
    /// Parameters per leg.
    pub fn count(self) -> usize {
        match self {
            ParamSet::Offsets => 3,
            ParamSet::OffsetsLinks => 6,
            ParamSet::All => 9,
        }
    }

    /// `offsets`, `offsets+links` or `all`.
    pub fn name(self) -> &'static str {
        match self {
            ParamSet::Offsets => "offsets",
            ParamSet::OffsetsLinks => "offsets+links",
            ParamSet::All => "all",
        }
    }
}

/// One measured foot position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Line in the measurement file (1-based; 0 when made in code).
    pub line: u64,
    /// The leg.
    pub leg: LegId,
    /// The commanded joint angles q1, q2, q3 (°).
    pub q_cmd_deg: [f64; 3],
    /// The foot as measured, body frame (mm).
    pub foot_body_mm: Point3<f64>,
}

/// A bad measurement file (unreadable, or a bad line with its number).
pub type MeasurementError = crate::io::CsvFileError;

/// The columns of a measurement file.
pub const COLUMNS: [&str; 7] = ["leg", "q1", "q2", "q3", "x", "y", "z"];

/// Reads a measurement file: a header naming the columns
/// `leg,q1,q2,q3,x,y,z` (any order), then one measurement per line.
pub fn read_measurements(path: &Path) -> Result<Vec<Measurement>, MeasurementError> {
    parse_measurements(MeasurementError::open(path, "measurements")?, path)
}

/// Parses measurements from `input`; `path` names it in errors.
pub fn parse_measurements(
    input: impl Read,
    path: &Path,
) -> Result<Vec<Measurement>, MeasurementError> {
    let err = |line: u64, message: String| MeasurementError::at(path, (line, message));
    let to_err = |e: LineError| MeasurementError::at(path, e);
    let mut csv = NamedCsv::new(input, &COLUMNS, "a measurement file").map_err(to_err)?;
    let mut out = Vec::new();
    while let Some(row) = csv.next_row().map_err(to_err)? {
        let line = row.line;
        let leg: LegId = row.text(0).parse().map_err(|e| err(line, format!("{e}")))?;
        let mut v = [0.0; 6];
        for (k, slot) in v.iter_mut().enumerate() {
            *slot = row.number(k + 1).map_err(to_err)?;
            // Angles within a turn either way, feet within 10 m: anything a
            // measured robot gives, and no overflow in the fit.
            let (limit, unit) = if k < 3 {
                (360.0, "deg")
            } else {
                (10_000.0, "mm")
            };
            if slot.abs() > limit {
                return Err(err(
                    line,
                    format!(
                        "{} {} must lie within [-{limit}, {limit}] {unit}",
                        COLUMNS[k + 1],
                        crate::io::validate::number(*slot)
                    ),
                ));
            }
        }
        out.push(Measurement {
            line,
            leg,
            q_cmd_deg: [v[0], v[1], v[2]],
            foot_body_mm: Point3::new(v[3], v[4], v[5]),
        });
    }
    if out.is_empty() {
        return Err(err(1, "the file has no measurements".to_string()));
    }
    Ok(out)
}

/// One estimated parameter, in display units (° or mm).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamEstimate {
    /// `L11 offset`, `a2`, `mount x`, …
    pub name: String,
    /// `deg` or `mm`.
    pub unit: &'static str,
    /// Value in the robot file.
    pub nominal: f64,
    /// Estimated value.
    pub estimate: f64,
    /// Standard error, when it can be estimated (identifiable and more
    /// equations than parameters).
    pub std_error: Option<f64>,
}

/// A residual statistic: RMS and the worst measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Residuals {
    /// Root mean square of the foot position errors (mm).
    pub rms_mm: f64,
    /// Largest foot position error (mm).
    pub worst_mm: f64,
    /// Its line in the measurement file.
    pub worst_line: u64,
}

/// The calibration of one leg.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LegReport {
    /// The leg (1..4).
    pub leg: u8,
    /// Its short name.
    pub name: &'static str,
    /// Measurements used.
    pub measurements: usize,
    /// Distinct commanded poses among them.
    pub distinct_poses: usize,
    /// With the robot file's values.
    pub before: Residuals,
    /// With the estimates.
    pub after: Residuals,
    /// The parameters.
    pub params: Vec<ParamEstimate>,
    /// Singular values of the column-scaled Jacobian at the solution.
    pub singular_values: Vec<f64>,
    /// Largest over smallest singular value (infinite when rank-deficient).
    pub condition_number: f64,
    /// True when the data determine every parameter.
    pub identifiable: bool,
    /// Why not, or other doubts.
    pub warnings: Vec<String>,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    #[serde(skip)]
    estimate: Vec<f64>,
}

/// The calibration of every leg that has measurements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// `offsets`, `offsets+links` or `all`.
    pub params: &'static str,
    /// Per leg, Leg1 first.
    pub legs: Vec<LegReport>,
    #[serde(skip)]
    set: Option<ParamSet>,
}

impl CalibrationReport {
    /// True when every leg's parameters are identifiable.
    pub fn identifiable(&self) -> bool {
        self.legs.iter().all(|l| l.identifiable)
    }
}

/// Condition number above which the parameters count as not identifiable.
pub const MAX_CONDITION: f64 = 1e6;
/// Singular values below this fraction of the largest count as zero.
const RANK_TOLERANCE: f64 = 1e-10;

/// The leg with parameter vector `p` (internal units: rad, mm) applied to
/// its DH lengths and mount; the offsets stay separate.
fn leg_with(leg: &Leg, set: ParamSet, p: &[f64]) -> Leg {
    let mut dh = leg.dh;
    let mut mount = leg.mount;
    if set != ParamSet::Offsets {
        for j in 0..3 {
            dh[j].a_mm = p[3 + j];
        }
    }
    if set == ParamSet::All {
        mount.x_mm = p[6];
        mount.y_mm = p[7];
        mount.z_mm = p[8];
    }
    Leg::new(
        leg.id,
        leg.name.clone(),
        mount,
        dh,
        leg.limits,
        leg.max_speed_deg_s,
        leg.neutral_reach_mm,
        leg.servo,
    )
    .with_dynamics(leg.dynamics)
}

/// Foot position (body frame) for commanded `q_cmd_rad` and the Jacobian
/// columns with respect to the parameters.
fn model(
    leg: &Leg,
    set: ParamSet,
    p: &[f64],
    q_cmd_rad: [f64; 3],
) -> (Point3<f64>, Vec<Vector3<f64>>) {
    let l = leg_with(leg, set, p);
    let q = [
        q_cmd_rad[0] + p[0],
        q_cmd_rad[1] + p[1],
        q_cmd_rad[2] + p[2],
    ];
    let frames = joint_frames_leg(&l, &q);
    let origin = |k: usize| -> Vector3<f64> {
        if k == 0 {
            Vector3::zeros()
        } else {
            frames[k - 1].fixed_view::<3, 1>(0, 3).into_owned()
        }
    };
    let z_axis = |k: usize| -> Vector3<f64> {
        if k == 0 {
            Vector3::z()
        } else {
            frames[k - 1].fixed_view::<3, 1>(0, 2).into_owned()
        }
    };
    let foot_leg = frames[2].fixed_view::<3, 1>(0, 3).into_owned();
    let rot = l.body_from_leg().rotation;
    let mut cols = Vec::with_capacity(set.count());
    // Joint offsets: revolute joint k turns about z(k−1) through o(k−1).
    for k in 0..3 {
        cols.push(rot * z_axis(k).cross(&(foot_leg - origin(k))));
    }
    if set != ParamSet::Offsets {
        // Link lengths: a_k moves the foot along x(k).
        for f in &frames {
            cols.push(rot * f.fixed_view::<3, 1>(0, 0).into_owned());
        }
    }
    if set == ParamSet::All {
        cols.push(Vector3::x());
        cols.push(Vector3::y());
        cols.push(Vector3::z());
    }
    (l.body_from_leg_point(&Point3::from(foot_leg)), cols)
}

fn residuals(
    leg: &Leg,
    set: ParamSet,
    p: &[f64],
    data: &[&Measurement],
) -> (DVector<f64>, DMatrix<f64>) {
    let n = set.count();
    let mut r = DVector::zeros(3 * data.len());
    let mut j = DMatrix::zeros(3 * data.len(), n);
    for (k, m) in data.iter().enumerate() {
        let q = m.q_cmd_deg.map(deg_to_rad);
        let (foot, cols) = model(leg, set, p, q);
        let e = foot - m.foot_body_mm;
        for i in 0..3 {
            r[3 * k + i] = e[i];
            for (c, col) in cols.iter().enumerate() {
                j[(3 * k + i, c)] = col[i];
            }
        }
    }
    (r, j)
}

fn stats(r: &DVector<f64>, data: &[&Measurement]) -> Residuals {
    let mut worst = (0.0, 0);
    let mut sum = 0.0;
    for (k, m) in data.iter().enumerate() {
        let e = (r[3 * k].powi(2) + r[3 * k + 1].powi(2) + r[3 * k + 2].powi(2)).sqrt();
        sum += e * e;
        if e > worst.0 {
            worst = (e, m.line);
        }
    }
    Residuals {
        rms_mm: (sum / data.len().max(1) as f64).sqrt(),
        worst_mm: worst.0,
        worst_line: worst.1,
    }
}

/// A faer view of a nalgebra matrix (both column-major), without a copy.
fn view(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// One damped, scaled least-squares step: `argmin |J D⁻¹ y + r|² + λ|y|²`,
/// returned as `Δ = D⁻¹ y`.
fn lm_step(j: &DMatrix<f64>, r: &DVector<f64>, scale: &[f64], lambda: f64) -> DVector<f64> {
    let (m, n) = j.shape();
    let mut a = DMatrix::zeros(m + n, n);
    let mut b = DMatrix::zeros(m + n, 1);
    for c in 0..n {
        for i in 0..m {
            a[(i, c)] = j[(i, c)] / scale[c];
        }
        a[(m + c, c)] = lambda.sqrt();
    }
    for i in 0..m {
        b[(i, 0)] = -r[i];
    }
    let y = view(&a).qr().solve_lstsq(view(&b));
    DVector::from_fn(n, |c, _| y[(c, 0)] / scale[c])
}

/// Calibrates every leg that has measurements.
pub fn calibrate(robot: &Robot, data: &[Measurement], set: ParamSet) -> CalibrationReport {
    let legs = LegId::ALL
        .iter()
        .filter_map(|&id| {
            let mine: Vec<&Measurement> = data.iter().filter(|m| m.leg == id).collect();
            (!mine.is_empty()).then(|| calibrate_leg(robot.leg(id), &mine, set))
        })
        .collect();
    CalibrationReport {
        params: set.name(),
        legs,
        set: Some(set),
    }
}

fn nominal(leg: &Leg, set: ParamSet) -> Vec<f64> {
    let mut p = vec![0.0, 0.0, 0.0];
    if set != ParamSet::Offsets {
        p.extend(leg.dh.iter().map(|d| d.a_mm));
    }
    if set == ParamSet::All {
        p.extend([leg.mount.x_mm, leg.mount.y_mm, leg.mount.z_mm]);
    }
    p
}

fn names(leg: LegId, set: ParamSet) -> Vec<(String, &'static str)> {
    let mut v: Vec<(String, &'static str)> = (1..=3)
        .map(|j| (format!("{} offset", leg.joint_name(j)), "deg"))
        .collect();
    if set != ParamSet::Offsets {
        v.extend((1..=3).map(|j| (format!("a{j} (L{j})"), "mm")));
    }
    if set == ParamSet::All {
        v.extend(["mount x", "mount y", "mount z"].map(|s| (s.to_string(), "mm")));
    }
    v
}

fn calibrate_leg(leg: &Leg, data: &[&Measurement], set: ParamSet) -> LegReport {
    let n = set.count();
    let m = 3 * data.len();
    let p0 = nominal(leg, set);
    let (r0, _) = residuals(leg, set, &p0, data);
    let before = stats(&r0, data);
    let (p, iterations) = levenberg_marquardt(leg, set, &p0, data);
    let (r, j) = residuals(leg, set, p.as_slice(), data);
    let after = stats(&r, data);
    let scale = column_scale(&j);
    let mut warnings = Vec::new();
    let svd = ScaledSvd::of(&j, &scale, &mut warnings);
    let param_names = names(leg.id, set);
    let mut identifiable = svd.v.is_some();
    if svd.rank < n || svd.condition_number > MAX_CONDITION {
        identifiable = false;
        warnings.push(svd.not_identifiable(&param_names, m));
    }
    let finite = p.iter().chain(r.iter()).all(|v| v.is_finite());
    if !finite {
        identifiable = false;
        warnings.push(
            "the fit did not converge to finite values; check the measurements for outliers"
                .to_string(),
        );
    }
    let distinct_poses = distinct_poses(data);
    let needed = n.div_ceil(3) + 1;
    if distinct_poses < needed {
        identifiable = false;
        warnings.push(format!(
            "not identifiable: {distinct_poses} distinct pose{} for {n} parameters; measure at least {needed} different poses, spread over the joint ranges",
            if distinct_poses == 1 { "" } else { "s" }
        ));
    }
    let std_errors = if identifiable {
        svd.standard_errors(&r, &scale, m)
    } else {
        vec![None; n]
    };
    let params = param_names
        .into_iter()
        .enumerate()
        .map(|(i, (name, unit))| {
            let to_display = |x: f64| if unit == "deg" { rad_to_deg(x) } else { x };
            ParamEstimate {
                name,
                unit,
                nominal: to_display(p0[i]),
                estimate: to_display(p[i]),
                std_error: std_errors[i].map(to_display),
            }
        })
        .collect();
    LegReport {
        leg: leg.id.number(),
        name: leg.id.short_name(),
        measurements: data.len(),
        distinct_poses,
        before,
        after,
        params,
        singular_values: svd.singular_values,
        condition_number: svd.condition_number,
        identifiable,
        warnings,
        iterations,
        estimate: p.as_slice().to_vec(),
    }
}

/// Levenberg–Marquardt from `p0`: the parameters and the iterations used.
fn levenberg_marquardt(
    leg: &Leg,
    set: ParamSet,
    p0: &[f64],
    data: &[&Measurement],
) -> (DVector<f64>, usize) {
    let n = set.count();
    let mut p = DVector::from_vec(p0.to_vec());
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for _ in 0..200 {
        iterations += 1;
        let (r, j) = residuals(leg, set, p.as_slice(), data);
        let cost = r.norm_squared();
        if cost < 1e-26 {
            break;
        }
        let scale = column_scale(&j);
        let mut improved = false;
        while lambda < 1e12 {
            let step = lm_step(&j, &r, &scale, lambda);
            let trial = &p + &step;
            let (rt, _) = residuals(leg, set, trial.as_slice(), data);
            if rt.norm_squared() < cost {
                let scaled: f64 = (0..n)
                    .map(|c| (step[c] * scale[c]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                p = trial;
                lambda = (lambda / 10.0).max(1e-12);
                improved = scaled > 1e-13 * (1.0 + cost.sqrt());
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (p, iterations)
}

/// The norm of each Jacobian column (at least 1e-12): the scaling that
/// makes the parameters' units comparable.
fn column_scale(j: &DMatrix<f64>) -> Vec<f64> {
    (0..j.ncols())
        .map(|c| j.column(c).norm().max(1e-12))
        .collect()
}

/// Two commanded poses closer than this in every joint (°) count as one:
/// a hobby servo resolves about 0.1° (1 µs at 10 µs per degree), so they
/// give the fit no new direction.
pub const POSE_TOLERANCE_DEG: f64 = 0.1;

/// Distinct commanded poses among the measurements: poses within
/// [`POSE_TOLERANCE_DEG`] of an earlier one in every joint are the same.
fn distinct_poses(data: &[&Measurement]) -> usize {
    let mut poses: Vec<[f64; 3]> = data.iter().map(|d| d.q_cmd_deg).collect();
    poses.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut kept: Vec<[f64; 3]> = Vec::new();
    for p in poses {
        // `kept` is sorted by q1: only the tail can be within the tolerance.
        let same = kept
            .iter()
            .rev()
            .take_while(|k| p[0] - k[0] < POSE_TOLERANCE_DEG)
            .any(|k| (0..3).all(|j| (p[j] - k[j]).abs() < POSE_TOLERANCE_DEG));
        if !same {
            kept.push(p);
        }
    }
    kept.len()
}

/// faer's SVD of the column-scaled Jacobian at the solution.
struct ScaledSvd {
    singular_values: Vec<f64>,
    /// The right singular vectors (`None` when the SVD failed).
    v: Option<DMatrix<f64>>,
    rank: usize,
    /// Largest over smallest singular value (infinite when rank-deficient).
    condition_number: f64,
    n: usize,
}

impl ScaledSvd {
    fn of(j: &DMatrix<f64>, scale: &[f64], warnings: &mut Vec<String>) -> ScaledSvd {
        let (m, n) = j.shape();
        let js = DMatrix::from_fn(m, n, |i, c| j[(i, c)] / scale[c]);
        let (singular_values, v) = match view(&js).thin_svd() {
            Ok(svd) => {
                let s: Vec<f64> = (0..svd.S().dim()).map(|k| svd.S()[k]).collect();
                let vm = svd.V();
                let v = DMatrix::from_fn(vm.nrows(), vm.ncols(), |i, k| vm[(i, k)]);
                (s, Some(v))
            }
            Err(e) => {
                warnings.push(format!("the SVD of the Jacobian failed ({e:?})"));
                (Vec::new(), None)
            }
        };
        let s_max = singular_values.first().copied().unwrap_or(0.0);
        let rank = singular_values
            .iter()
            .filter(|&&s| s > s_max * RANK_TOLERANCE)
            .count();
        let condition_number = match singular_values.last() {
            Some(&s_min) if singular_values.len() == n && s_min > s_max * RANK_TOLERANCE => {
                s_max / s_min
            }
            _ => f64::INFINITY,
        };
        ScaledSvd {
            singular_values,
            v,
            rank,
            condition_number,
            n,
        }
    }

    /// The warning for parameters the data cannot determine, naming those
    /// the weakest direction mixes.
    fn not_identifiable(&self, param_names: &[(String, &'static str)], m: usize) -> String {
        let n = self.n;
        let mixed: Vec<String> = self
            .v
            .as_ref()
            .map(|v| {
                let k = v.ncols().saturating_sub(1);
                (0..n)
                    .filter(|&i| v.ncols() > 0 && v[(i, k)].abs() >= 0.2)
                    .map(|i| param_names[i].0.clone())
                    .collect()
            })
            .unwrap_or_default();
        format!(
            "not identifiable from these measurements: {m} equations for {n} parameters, rank {}, condition number {}; the data cannot separate {}",
            self.rank,
            if self.condition_number.is_finite() {
                format!("{:.3e}", self.condition_number)
            } else {
                "infinite".to_string()
            },
            if mixed.is_empty() {
                "the parameters".to_string()
            } else {
                mixed.join(", ")
            }
        )
    }

    /// Standard errors from `σ² D⁻¹ V S⁻² Vᵀ D⁻¹` with `σ² = RSS / (m − n)`;
    /// `None` without more equations than parameters.
    fn standard_errors(&self, r: &DVector<f64>, scale: &[f64], m: usize) -> Vec<Option<f64>> {
        let n = self.n;
        let dof = m.saturating_sub(n);
        let sigma2 = (dof > 0).then(|| r.norm_squared() / dof as f64);
        match (&self.v, sigma2) {
            (Some(v), Some(s2)) => (0..n)
                .map(|i| {
                    let var: f64 = (0..n)
                        .map(|k| (v[(i, k)] / self.singular_values[k]).powi(2))
                        .sum::<f64>()
                        * s2;
                    Some(var.sqrt() / scale[i])
                })
                .collect(),
            _ => vec![None; n],
        }
    }
}

/// What [`corrected_robot`] changed, one line per change.
pub type Changes = Vec<String>;

/// The robot with the estimates of every identifiable leg applied: joint
/// offsets into the servo centres (`centre_us − direction · us_per_deg ·
/// δ°`, so that a commanded angle puts the joint there), link lengths into
/// the DH `a_mm`, the mount position into the mount. Legs that are not
/// identifiable keep their values.
pub fn corrected_robot(robot: &Robot, report: &CalibrationReport) -> (Robot, Changes) {
    let mut out = robot.clone();
    let mut changes = Vec::new();
    let Some(set) = report.set else {
        return (out, changes);
    };
    for lr in report.legs.iter().filter(|l| l.identifiable) {
        let Some(id) = LegId::from_number(lr.leg) else {
            continue;
        };
        let leg = robot.leg(id);
        let mut servo = leg.servo;
        for (j, s) in servo.iter_mut().enumerate() {
            let delta_deg = rad_to_deg(lr.estimate[j]);
            let centre = s.centre_us - f64::from(s.direction) * s.us_per_deg * delta_deg;
            changes.push(format!(
                "{}: offset {delta_deg:+.4} deg, servo centre_us {} -> {centre:.4}",
                id.joint_name(j + 1),
                s.centre_us
            ));
            s.centre_us = centre;
        }
        let changed = leg_with(leg, set, &lr.estimate);
        if set != ParamSet::Offsets {
            for j in 0..3 {
                changes.push(format!(
                    "leg {} a{} {} -> {:.4} mm",
                    id.number(),
                    j + 1,
                    leg.dh[j].a_mm,
                    changed.dh[j].a_mm
                ));
            }
        }
        if set == ParamSet::All {
            changes.push(format!(
                "leg {} mount ({}, {}, {}) -> ({:.4}, {:.4}, {:.4}) mm",
                id.number(),
                leg.mount.x_mm,
                leg.mount.y_mm,
                leg.mount.z_mm,
                changed.mount.x_mm,
                changed.mount.y_mm,
                changed.mount.z_mm
            ));
        }
        out.legs[id.index()] = Leg::new(
            id,
            leg.name.clone(),
            changed.mount,
            changed.dh,
            leg.limits,
            leg.max_speed_deg_s,
            leg.neutral_reach_mm,
            servo,
        )
        .with_dynamics(leg.dynamics);
    }
    (out, changes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::foot_body;
    use crate::test_support::shipped_robot;

    fn measurement(line: u64, leg: LegId, q_cmd_deg: [f64; 3], foot: [f64; 3]) -> Measurement {
        Measurement {
            line,
            leg,
            q_cmd_deg,
            foot_body_mm: Point3::from(foot),
        }
    }

    /// The exact measurement of the leg at commanded `q_cmd_deg` when its
    /// joints stand `offsets_deg` off.
    fn exact(
        robot: &Robot,
        id: LegId,
        line: u64,
        q_cmd_deg: [f64; 3],
        offsets_deg: [f64; 3],
    ) -> Measurement {
        let q_true = [0, 1, 2].map(|j| deg_to_rad(q_cmd_deg[j] + offsets_deg[j]));
        let p = foot_body(robot, id, &q_true);
        measurement(line, id, q_cmd_deg, [p.x, p.y, p.z])
    }

    /// Asserts that one of the leg's warnings begins with `prefix`.
    fn assert_warns(report: &LegReport, prefix: &str) {
        assert!(
            report.warnings.iter().any(|w| w.starts_with(prefix)),
            "no warning '{prefix}…' in {:?}",
            report.warnings
        );
    }

    #[test]
    fn measurement_files_are_read_within_their_bounds() {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = dir.path().join("m.csv");
        let head = "leg,q1,q2,q3,x,y,z\n";
        // At the bounds: a turn either way, 10 m; a foot at 400 mm is no angle.
        std::fs::write(
            &path,
            format!("{head}FL,360,-360,0,10000,-10000,400\n2,1,2,3,4,5,6\n"),
        )
        .expect("written");
        let got = read_measurements(&path).expect("a good file");
        let want = [
            measurement(
                2,
                LegId::FrontLeft,
                [360.0, -360.0, 0.0],
                [10000.0, -10000.0, 400.0],
            ),
            measurement(3, LegId::FrontLeft, [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]),
        ];
        assert_eq!(got, want);
        let missing = dir.path().join("none.csv");
        let e = read_measurements(&missing).expect_err("no such file");
        assert!(e.to_string().contains("none.csv"), "{e}");
        for (row, want) in [
            (
                "1,360.5,0,0,0,0,0",
                "m.csv:2: q1 360.5 must lie within [-360, 360] deg",
            ),
            (
                "1,0,0,-400,0,0,0",
                "m.csv:2: q3 -400 must lie within [-360, 360] deg",
            ),
            (
                "1,0,0,0,-10000.5,0,0",
                "m.csv:2: x -10000.5 must lie within [-10000, 10000] mm",
            ),
            (
                "1,0,0,0,0,0,10001",
                "m.csv:2: z 10001 must lie within [-10000, 10000] mm",
            ),
        ] {
            let text = format!("{head}{row}\n");
            let e = parse_measurements(text.as_bytes(), Path::new("m.csv")).expect_err(row);
            assert_eq!(e.to_string(), want);
        }
    }

    #[test]
    fn each_parameter_set_names_and_starts_its_parameters() {
        let robot = shipped_robot();
        let leg = robot.leg(LegId::BackLeft);
        let all_names = [
            ("L31 offset", "deg"),
            ("L32 offset", "deg"),
            ("L33 offset", "deg"),
            ("a1 (L1)", "mm"),
            ("a2 (L2)", "mm"),
            ("a3 (L3)", "mm"),
            ("mount x", "mm"),
            ("mount y", "mm"),
            ("mount z", "mm"),
        ];
        let (d, m) = (leg.dh, leg.mount);
        let all_nominal = [
            0.0, 0.0, 0.0, d[0].a_mm, d[1].a_mm, d[2].a_mm, m.x_mm, m.y_mm, m.z_mm,
        ];
        for (set, n, name) in [
            (ParamSet::Offsets, 3, "offsets"),
            (ParamSet::OffsetsLinks, 6, "offsets+links"),
            (ParamSet::All, 9, "all"),
        ] {
            assert_eq!((set.count(), set.name()), (n, name));
            let got: Vec<(String, &str)> = names(leg.id, set);
            let want: Vec<(String, &str)> = all_names[..n]
                .iter()
                .map(|&(s, u)| (s.to_string(), u))
                .collect();
            assert_eq!(got, want, "{name}");
            assert_eq!(nominal(leg, set), all_nominal[..n], "{name}");
        }
    }

    #[test]
    fn leg_with_applies_the_links_and_the_mount_only_in_their_sets() {
        let robot = shipped_robot();
        let leg = robot.leg(LegId::FrontLeft);
        let mut p = nominal(leg, ParamSet::All);
        for (k, v) in p.iter_mut().enumerate() {
            *v += 0.5 + k as f64;
        }
        let a = |l: &Leg| l.dh.map(|d| d.a_mm);
        let mount = |l: &Leg| [l.mount.x_mm, l.mount.y_mm, l.mount.z_mm, l.mount.yaw_rad];
        let offsets = leg_with(leg, ParamSet::Offsets, &p);
        assert_eq!((a(&offsets), mount(&offsets)), (a(leg), mount(leg)));
        let links = leg_with(leg, ParamSet::OffsetsLinks, &p);
        assert_eq!(a(&links), [p[3], p[4], p[5]]);
        assert_eq!(mount(&links), mount(leg));
        let all = leg_with(leg, ParamSet::All, &p);
        assert_eq!(a(&all), [p[3], p[4], p[5]]);
        assert_eq!(mount(&all), [p[6], p[7], p[8], leg.mount.yaw_rad]);
        // The offsets are not joint angles of the leg: its DH offsets stay.
        assert_eq!(
            all.dh.map(|d| d.theta_offset_rad),
            leg.dh.map(|d| d.theta_offset_rad)
        );
    }

    #[test]
    fn the_model_is_the_fk_and_its_jacobian_is_its_derivative() {
        let robot = shipped_robot();
        for id in LegId::ALL {
            let leg = robot.leg(id);
            for q_deg in [
                [10.0, 20.0, -60.0],
                [-25.0, 5.0, -30.0],
                [0.0, -10.0, -90.0],
            ] {
                let q = q_deg.map(deg_to_rad);
                let p0 = nominal(leg, ParamSet::All);
                let (foot, _) = model(leg, ParamSet::All, &p0, q);
                assert!((foot - foot_body(&robot, id, &q)).norm() < 1e-12, "{id}");
                // Offsets add to the commanded angles.
                let mut p = p0.clone();
                let delta = [0.01, -0.02, 0.03];
                p[..3].copy_from_slice(&delta);
                let moved = foot_body(&robot, id, &[q[0] + 0.01, q[1] - 0.02, q[2] + 0.03]);
                assert!((model(leg, ParamSet::All, &p, q).0 - moved).norm() < 1e-12);
                for set in [ParamSet::Offsets, ParamSet::OffsetsLinks, ParamSet::All] {
                    let p = nominal(leg, set);
                    let (_, cols) = model(leg, set, &p, q);
                    assert_eq!(cols.len(), set.count());
                    for (c, col) in cols.iter().enumerate() {
                        let h = 1e-6;
                        let mut hi = p.clone();
                        let mut lo = p.clone();
                        hi[c] += h;
                        lo[c] -= h;
                        let fd =
                            (model(leg, set, &hi, q).0 - model(leg, set, &lo, q).0) / (2.0 * h);
                        assert!(
                            (col - fd).norm() < 1e-5 * (1.0 + fd.norm()),
                            "{id} {q_deg:?} {} column {c}: {col:?} vs {fd:?}",
                            set.name()
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn residuals_stack_the_errors_and_the_jacobian_rows_per_measurement() {
        let robot = shipped_robot();
        let leg = robot.leg(LegId::FrontRight);
        let q = [[10.0, 20.0, -60.0], [-20.0, 0.0, -40.0]];
        let data: Vec<Measurement> = q
            .iter()
            .enumerate()
            .map(|(k, q)| measurement(k as u64 + 2, leg.id, *q, [100.0, -50.0 * k as f64, -80.0]))
            .collect();
        let refs: Vec<&Measurement> = data.iter().collect();
        let p = nominal(leg, ParamSet::OffsetsLinks);
        let (r, j) = residuals(leg, ParamSet::OffsetsLinks, &p, &refs);
        assert_eq!((r.len(), j.shape()), (6, (6, 6)));
        for (k, m) in data.iter().enumerate() {
            let (foot, cols) = model(leg, ParamSet::OffsetsLinks, &p, m.q_cmd_deg.map(deg_to_rad));
            for i in 0..3 {
                assert_eq!(r[3 * k + i], foot[i] - m.foot_body_mm[i]);
                for (c, col) in cols.iter().enumerate() {
                    assert_eq!(j[(3 * k + i, c)], col[i]);
                }
            }
        }
    }

    #[test]
    fn stats_give_the_rms_and_the_first_worst_line() {
        let data = [
            measurement(5, LegId::FrontRight, [0.0; 3], [0.0; 3]),
            measurement(9, LegId::FrontRight, [0.0; 3], [0.0; 3]),
            measurement(12, LegId::FrontRight, [0.0; 3], [0.0; 3]),
        ];
        let refs: Vec<&Measurement> = data.iter().collect();
        let r = DVector::from_vec(vec![0.0, 0.0, 3.0, 3.0, 4.0, 0.0, 1.0, 2.0, 2.0]);
        let s = stats(&r, &refs);
        assert_eq!((s.worst_mm, s.worst_line), (5.0, 9));
        assert!((s.rms_mm - (43.0f64 / 3.0).sqrt()).abs() < 1e-15, "{s:?}");
        // Ties keep the first; all zero keeps none.
        let r = DVector::from_vec(vec![0.0, 2.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(stats(&r, &refs).worst_line, 5);
        let s = stats(&DVector::zeros(9), &refs);
        assert_eq!((s.rms_mm, s.worst_mm, s.worst_line), (0.0, 0.0, 0));
    }

    #[test]
    fn poses_within_the_tolerance_in_every_joint_count_once() {
        let count = |poses: &[[f64; 3]]| {
            let data: Vec<Measurement> = poses
                .iter()
                .map(|&q| measurement(0, LegId::FrontRight, q, [0.0; 3]))
                .collect();
            distinct_poses(&data.iter().collect::<Vec<_>>())
        };
        let base = [30.0, -20.0, 40.0];
        assert_eq!(count(&[base, base]), 1);
        for j in 0..3 {
            for (d, want) in [(0.09, 1), (-0.09, 1), (0.11, 2), (-0.11, 2), (0.5, 2)] {
                let mut p = base;
                p[j] += d;
                assert_eq!(count(&[base, p]), want, "joint {j} off by {d}");
                assert_eq!(count(&[p, base]), want, "joint {j} off by {d}, reversed");
            }
        }
        // Exactly the tolerance apart: distinct.
        assert_eq!(count(&[[0.0; 3], [0.0, 0.0, POSE_TOLERANCE_DEG]]), 2);
        // A kept pose two back in q1 order still merges a later one.
        assert_eq!(
            count(&[[30.0, 0.0, 0.0], [30.05, 5.0, 0.0], [30.08, 0.0, 0.0]]),
            2
        );
        assert_eq!(
            count(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.0, 0.05]]),
            3
        );
    }

    /// A small full-rank Jacobian and residual (6 equations, 3 unknowns).
    fn system() -> (DMatrix<f64>, DVector<f64>) {
        let j = DMatrix::from_row_slice(
            6,
            3,
            &[
                1.0, 2.0, 0.5, //
                -3.0, 0.0, 1.0, //
                0.5, 4.0, -2.0, //
                2.0, -1.0, 3.0, //
                0.0, 1.5, 1.0, //
                1.0, 1.0, -1.0,
            ],
        );
        let r = DVector::from_vec(vec![0.3, -0.2, 0.5, 0.1, -0.4, 0.25]);
        (j, r)
    }

    #[test]
    fn an_lm_step_solves_the_damped_scaled_normal_equations() {
        let (j, r) = system();
        let scale = column_scale(&j);
        for (c, s) in scale.iter().enumerate() {
            assert!((s - j.column(c).norm()).abs() < 1e-15);
        }
        let d2 = DMatrix::from_diagonal(&DVector::from_iterator(3, scale.iter().map(|s| s * s)));
        for lambda in [0.0, 1e-3, 0.5, 10.0] {
            let step = lm_step(&j, &r, &scale, lambda);
            // (JᵀJ + λ D²) Δ = −Jᵀ r
            let lhs = (j.transpose() * &j + &d2 * lambda) * &step;
            let rhs = -(j.transpose() * &r);
            assert!(
                (lhs - &rhs).norm() < 1e-12 * (1.0 + rhs.norm()),
                "λ = {lambda}"
            );
        }
        // A zero column is scaled by the floor, not by zero.
        let zero = DMatrix::zeros(4, 2);
        assert_eq!(column_scale(&zero), [1e-12, 1e-12]);
    }

    #[test]
    fn the_scaled_svd_gives_rank_condition_and_the_covariance_errors() {
        let (j, r) = system();
        let scale = column_scale(&j);
        let mut warnings = Vec::new();
        let svd = ScaledSvd::of(&j, &scale, &mut warnings);
        assert!(warnings.is_empty());
        let js = DMatrix::from_fn(6, 3, |i, c| j[(i, c)] / scale[c]);
        let s = js.clone().svd(false, false).singular_values;
        let (s_max, s_min) = (s.max(), s.min());
        assert_eq!(svd.rank, 3);
        assert!((svd.condition_number - s_max / s_min).abs() < 1e-9 * s_max / s_min);
        let mut sorted = svd.singular_values.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        assert_eq!(sorted, svd.singular_values, "largest first");
        // σ² (JᵀJ)⁻¹ with σ² = RSS / (m − n).
        let cov = (j.transpose() * &j).try_inverse().expect("full rank") * (r.norm_squared() / 3.0);
        let se = svd.standard_errors(&r, &scale, 6);
        for i in 0..3 {
            let want = cov[(i, i)].sqrt();
            let got = se[i].expect("an error");
            assert!((got - want).abs() < 1e-9 * want, "{i}: {got} vs {want}");
        }
        // No more equations than parameters: no errors.
        assert_eq!(svd.standard_errors(&r, &scale, 3), vec![None; 3]);
    }

    #[test]
    fn a_jacobian_of_zeros_has_rank_zero_and_an_infinite_condition_number() {
        let j = DMatrix::zeros(6, 3);
        let scale = column_scale(&j);
        let mut warnings = Vec::new();
        let svd = ScaledSvd::of(&j, &scale, &mut warnings);
        assert_eq!(svd.singular_values, [0.0; 3]);
        assert_eq!((svd.rank, svd.condition_number), (0, f64::INFINITY));
    }

    #[test]
    fn a_rank_deficient_jacobian_names_the_parameters_it_mixes() {
        let (mut j, _) = system();
        // Column 3 a multiple of column 1: parameters 1 and 3 mix, 2 does not.
        for i in 0..6 {
            j[(i, 2)] = 2.0 * j[(i, 0)];
        }
        let scale = column_scale(&j);
        let mut warnings = Vec::new();
        let svd = ScaledSvd::of(&j, &scale, &mut warnings);
        assert_eq!((svd.rank, svd.condition_number), (2, f64::INFINITY));
        let names: Vec<(String, &'static str)> =
            ["A", "B", "C"].map(|s| (s.to_string(), "mm")).into();
        assert_eq!(
            svd.not_identifiable(&names, 6),
            "not identifiable from these measurements: 6 equations for 3 parameters, rank 2, \
             condition number infinite; the data cannot separate A, C"
        );
        // Nearly dependent: full rank, but a condition number beyond the
        // limit, printed.
        let (mut j, _) = system();
        for i in 0..6 {
            j[(i, 2)] = 2.0 * j[(i, 0)] + 1e-8 * j[(i, 1)] * (i as f64 - 2.5);
        }
        let scale = column_scale(&j);
        let svd = ScaledSvd::of(&j, &scale, &mut warnings);
        assert_eq!(svd.rank, 3);
        assert!(svd.condition_number > MAX_CONDITION && svd.condition_number.is_finite());
        let msg = svd.not_identifiable(&names, 6);
        assert!(
            msg.contains(&format!(
                "rank 3, condition number {:.3e};",
                svd.condition_number
            )),
            "{msg}"
        );
    }

    #[test]
    fn too_few_distinct_poses_make_a_leg_not_identifiable() {
        let robot = shipped_robot();
        let id = LegId::BackRight;
        let leg = robot.leg(id);
        let poses = [
            [10.0, 20.0, -60.0],
            [-25.0, 5.0, -30.0],
            [0.0, -10.0, -90.0],
            [20.0, 30.0, -45.0],
        ];
        // Exact measurements of the leg with offsets (1°, −2°, 1.5°).
        let delta = [1.0, -2.0, 1.5];
        let data: Vec<Measurement> = poses
            .iter()
            .enumerate()
            .map(|(k, q)| exact(&robot, id, k as u64 + 2, *q, delta))
            .collect();
        let refs: Vec<&Measurement> = data.iter().collect();
        // Offsets need two poses.
        let two = calibrate_leg(leg, &refs[..2], ParamSet::Offsets);
        assert!(two.identifiable, "{:?}", two.warnings);
        for (p, d) in two.params.iter().zip(delta) {
            assert!((p.estimate - d).abs() < 1e-7, "{p:?}");
        }
        assert!(two.after.worst_mm < 1e-9 && two.before.worst_mm > 1.0);
        let one = calibrate_leg(leg, &refs[..1], ParamSet::Offsets);
        assert!(!one.identifiable);
        assert!(
            one.warnings.iter().any(|w| w
                == "not identifiable: 1 distinct pose for 3 parameters; measure at least 2 \
                    different poses, spread over the joint ranges"),
            "{:?}",
            one.warnings
        );
        assert_eq!(
            one.params.iter().map(|p| p.std_error).collect::<Vec<_>>(),
            [None; 3]
        );
        // All nine need four.
        let three = calibrate_leg(leg, &refs[..3], ParamSet::All);
        assert!(!three.identifiable);
        assert_warns(
            &three,
            "not identifiable: 3 distinct poses for 9 parameters; measure at least 4",
        );
        assert_eq!(three.distinct_poses, 3);
        assert_eq!(three.measurements, 3);

        // The report covers the legs that have measurements, Leg1 first,
        // and is identifiable only when every one of them is.
        let report = calibrate(&robot, &data[..2], ParamSet::Offsets);
        assert_eq!(report.params, "offsets");
        assert_eq!(report.legs.len(), 1);
        assert_eq!(report.legs[0], two);
        assert!(report.identifiable());
        // Offsets alone change the servo centres and nothing else.
        let (_, changes) = corrected_robot(&robot, &report);
        assert_eq!(changes.len(), 3, "{changes:?}");
        for (j, line) in changes.iter().enumerate() {
            assert!(line.starts_with(&format!("L4{}: offset ", j + 1)), "{line}");
        }
        let mut more = data[..2].to_vec();
        more.push(measurement(
            9,
            LegId::FrontRight,
            poses[0],
            [150.0, -100.0, -90.0],
        ));
        let report = calibrate(&robot, &more, ParamSet::Offsets);
        let legs: Vec<u8> = report.legs.iter().map(|l| l.leg).collect();
        assert_eq!(legs, [1, 4]);
        assert!(!report.legs[0].identifiable && report.legs[1].identifiable);
        assert!(!report.identifiable());
    }

    #[test]
    fn levenberg_marquardt_converges_fast_from_the_nominal_values() {
        let robot = shipped_robot();
        let id = LegId::FrontLeft;
        let leg = robot.leg(id);
        let delta = [2.0, -1.0, 3.0];
        let data: Vec<Measurement> = (0..12)
            .map(|k| {
                let k = k as f64;
                let q = [-30.0 + 5.0 * k, 25.0 - 3.0 * k, -90.0 + 4.0 * k];
                exact(&robot, id, 0, q, delta)
            })
            .collect();
        let refs: Vec<&Measurement> = data.iter().collect();
        let p0 = nominal(leg, ParamSet::Offsets);
        let (p, iterations) = levenberg_marquardt(leg, ParamSet::Offsets, &p0, &refs);
        for j in 0..3 {
            assert!((rad_to_deg(p[j]) - delta[j]).abs() < 1e-9, "{p:?}");
        }
        // Gauss–Newton near the answer: a handful of iterations (6 on this
        // machine; faer picks its SIMD path at run time, so the last bits,
        // and where the count stops, may differ on another), not the cap.
        assert!((2..=8).contains(&iterations), "{iterations} iterations");
        // Already at the answer: one iteration, no step.
        let (again, n) = levenberg_marquardt(leg, ParamSet::Offsets, p.as_slice(), &refs);
        assert_eq!(n, 1);
        assert!((again - &p).norm() < 1e-12);

        // With noise the fit is the least-squares minimum: Gauss–Newton's
        // fixed point, computed here with nalgebra's normal equations.
        let noisy: Vec<Measurement> = data
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let e = [0.3, -0.2, 0.25].map(|a| a * ((k * 7 % 5) as f64 - 2.0));
                let mut m = *m;
                m.foot_body_mm += Vector3::from(e);
                m
            })
            .collect();
        let refs: Vec<&Measurement> = noisy.iter().collect();
        let (p, iterations) = levenberg_marquardt(
            leg,
            ParamSet::OffsetsLinks,
            &nominal(leg, ParamSet::OffsetsLinks),
            &refs,
        );
        let mut gn = DVector::from_vec(nominal(leg, ParamSet::OffsetsLinks));
        for _ in 0..50 {
            let (r, j) = residuals(leg, ParamSet::OffsetsLinks, gn.as_slice(), &refs);
            let jt = j.transpose();
            let step = (&jt * &j).lu().solve(&(-(&jt * &r))).expect("full rank");
            gn += step;
        }
        let m = 3 * noisy.len();
        let (r, _) = residuals(leg, ParamSet::OffsetsLinks, p.as_slice(), &refs);
        let (r_gn, _) = residuals(leg, ParamSet::OffsetsLinks, gn.as_slice(), &refs);
        assert!(
            (r.norm_squared() - r_gn.norm_squared()).abs() < 1e-9 * r_gn.norm_squared(),
            "{m}"
        );
        for c in 0..6 {
            assert!(
                (p[c] - gn[c]).abs() < 1e-6,
                "parameter {c}: {} vs {}",
                p[c],
                gn[c]
            );
        }
        // 15 on this machine; not the cap of 200.
        assert!((2..=30).contains(&iterations), "{iterations} iterations");
    }

    #[test]
    fn the_warning_counts_the_equations_and_the_parameters() {
        let robot = shipped_robot();
        let id = LegId::FrontRight;
        let leg = robot.leg(id);
        // One pose measured three times: nine equations for nine parameters
        // that two of them cannot separate.
        let q = [10.0, 20.0, -60.0];
        let p = foot_body(&robot, id, &q.map(deg_to_rad));
        let data: Vec<Measurement> = (0..3)
            .map(|k| measurement(k + 2, id, q, [p.x, p.y, p.z]))
            .collect();
        let refs: Vec<&Measurement> = data.iter().collect();
        let report = calibrate_leg(leg, &refs, ParamSet::All);
        assert!(!report.identifiable);
        assert_warns(
            &report,
            "not identifiable from these measurements: 9 equations for 9 parameters, rank ",
        );
        assert_eq!(report.distinct_poses, 1);
    }
}

//! An independent checker of gait tables, for the tests only.
//!
//! It reads nothing but JSON: a resolved robot (`spider-ik check-robot
//! --format json`) and a table (`spider-gait generate --format json`, or an
//! exported `NAME.json`), and recomputes with its own small code every
//! property the library claims of a table: FK of every frame's angles
//! (less a sag-compensated frame's `sag_offset_deg`) against the stated
//! feet (its own DH product), joint limits, the body and
//! feet frames agreeing, stance feet not slipping in the world, the support
//! polygon and the stability margin of the centre of mass (its own hull),
//! joint speeds, accelerations and steps from angles and times, the
//! zero-moment point of the body's accelerations (cart-table model) and its
//! margin, the swing order, and the ¾ rule of the reach segments. It shares no code with `spider_kit` but
//! serde_json, so a bug in the library's checks cannot hide itself here.

// `!(a <= b)` on purpose: a NaN must fail every check. Indices follow the
// document's legs and joints.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use serde_json::Value;

/// What the checker found in one table.
#[derive(Debug, Default, Clone)]
pub struct Findings {
    /// Every property that does not hold, with frame and leg.
    pub problems: Vec<String>,
    /// The smallest margin recomputed from the feet and the CoM, and its
    /// frame.
    pub min_margin: (f64, usize),
    /// The largest difference between a recomputed and a stated margin.
    pub margin_disagreement: f64,
    /// The fastest joint (°/s) and the largest step (°), from the angles.
    pub max_speed_deg_s: f64,
    /// The largest joint step (°).
    pub max_step_deg: f64,
    /// The largest FK miss (mm).
    pub max_fk_miss_mm: f64,
    /// The largest joint acceleration (°/s²), from the angles.
    pub max_accel_deg_s2: f64,
    /// The smallest zero-moment-point margin and its frame.
    pub min_zmp_margin: (f64, usize),
}

type V3 = [f64; 3];

/// `p` turned by `yaw` (rad) about the vertical axis through `centre`.
fn turned(p: V3, centre: [f64; 2], yaw: f64) -> V3 {
    let (s, c) = yaw.sin_cos();
    let (x, y) = (p[0] - centre[0], p[1] - centre[1]);
    [centre[0] + c * x - s * y, centre[1] + s * x + c * y, p[2]]
}

/// A frame's yaw (rad): 0 unless the table turns.
fn yaw_of(fr: &Value) -> f64 {
    fr.get("body_yaw_deg").map_or(0.0, |v| num(v).to_radians())
}

/// A body-frame point of a frame in the world.
fn world_of(fr: &Value, p_body: V3) -> V3 {
    let b = v3(&fr["body_world_mm"]);
    let q = turned(p_body, [0.0, 0.0], yaw_of(fr));
    [b[0] + q[0], b[1] + q[1], b[2] + q[2]]
}

/// How the world moves from one cycle to the next: a stride along the
/// direction, or a turn about the turning centre (fixed in the body; in
/// the world where the last frame's body puts it, that frame ending the
/// cycle's last push).
#[derive(Debug, Clone, Copy)]
struct Wrap {
    shift: V3,
    centre: [f64; 2],
    angle: f64,
}

impl Wrap {
    fn of(t: &Value, frames: &[Value]) -> Wrap {
        let stride = num(&t["stride_mm"]);
        let dir = [num(&t["direction_body"][0]), num(&t["direction_body"][1])];
        match (t.get("turn"), frames.last()) {
            (Some(turn), Some(last)) => {
                let c = [
                    num(&turn["centre_body_mm"][0]),
                    num(&turn["centre_body_mm"][1]),
                    0.0,
                ];
                let w = world_of(last, c);
                Wrap {
                    shift: [0.0; 3],
                    centre: [w[0], w[1]],
                    angle: num(&turn["deg_per_cycle"]).to_radians(),
                }
            }
            _ => Wrap {
                shift: [dir[0] * stride, dir[1] * stride, 0.0],
                centre: [0.0, 0.0],
                angle: 0.0,
            },
        }
    }

    /// `p` moved `cycles` cycles on (−1: back).
    fn apply(&self, p: V3, cycles: f64) -> V3 {
        let q = turned(p, self.centre, self.angle * cycles);
        [
            q[0] + self.shift[0] * cycles,
            q[1] + self.shift[1] * cycles,
            q[2] + self.shift[2] * cycles,
        ]
    }

    /// No motion: what joins frames inside a table.
    const NONE: Wrap = Wrap {
        shift: [0.0; 3],
        centre: [0.0, 0.0],
        angle: 0.0,
    };
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn v3(v: &Value) -> V3 {
    [num(&v[0]), num(&v[1]), num(&v[2])]
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: V3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// A 4×4 homogeneous matrix, row major.
type M4 = [[f64; 4]; 4];

fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// Eq. (1): Rz(θ) Tz(d) Tx(a) Rx(α).
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> M4 {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    [
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

/// The robot as the checker needs it, from its JSON.
pub struct Robot {
    legs: Vec<Leg>,
    com: V3,
}

struct Leg {
    mount: (f64, f64, f64, f64),   // x, y, z, yaw (rad)
    dh: [(f64, f64, f64, f64); 3], // a, alpha, d, theta offset (rad)
    limits_deg: [[f64; 2]; 3],
    speed_deg_s: [f64; 3],
    accel_deg_s2: [f64; 3],
}

impl Robot {
    /// Reads `spider-ik check-robot --format json`.
    pub fn from_json(v: &Value) -> Robot {
        let rad = |x: &Value| num(x).to_radians();
        let legs = v["legs"]
            .as_array()
            .expect("legs")
            .iter()
            .map(|l| {
                let m = &l["mount"];
                Leg {
                    mount: (
                        num(&m["x_mm"]),
                        num(&m["y_mm"]),
                        num(&m["z_mm"]),
                        rad(&m["yaw_deg"]),
                    ),
                    dh: std::array::from_fn(|j| {
                        let d = &l["dh"][j];
                        (
                            num(&d["a_mm"]),
                            rad(&d["alpha_deg"]),
                            num(&d["d_mm"]),
                            rad(&d["theta_offset_deg"]),
                        )
                    }),
                    limits_deg: std::array::from_fn(|j| {
                        [num(&l["limits_deg"][j][0]), num(&l["limits_deg"][j][1])]
                    }),
                    speed_deg_s: std::array::from_fn(|j| num(&l["max_speed_deg_s"][j])),
                    accel_deg_s2: std::array::from_fn(|j| num(&l["max_accel_deg_s2"][j])),
                }
            })
            .collect();
        Robot {
            legs,
            com: v3(&v["body"]["com_mm"]),
        }
    }

    /// The foot of leg `i` (0..4) in the body frame for angles `q_deg`.
    pub fn foot_body(&self, i: usize, q_deg: V3) -> V3 {
        let l = &self.legs[i];
        let mut t: M4 = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for (j, &(a, alpha, d, off)) in l.dh.iter().enumerate() {
            t = mul(&t, &dh(q_deg[j].to_radians() + off, d, a, alpha));
        }
        let (x, y, z) = (t[0][3], t[1][3], t[2][3]);
        let (mx, my, mz, yaw) = l.mount;
        let (s, c) = yaw.sin_cos();
        [mx + c * x - s * y, my + s * x + c * y, mz + z]
    }
}

/// Convex hull of points (Andrew's monotone chain), counter-clockwise.
fn hull(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let pts: Vec<[f64; 2]> = if pass == 0 {
            p.clone()
        } else {
            p.iter().rev().copied().collect()
        };
        for q in pts {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1]];
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

/// The signed distance of `p` from the edges of the convex polygon of
/// `feet`: positive inside, negative outside.
pub fn margin(feet: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let h = hull(feet.to_vec());
    if h.len() < 3 {
        return -h
            .windows(2)
            .map(|w| segment_distance(p, w[0], w[1]))
            .chain(
                h.iter()
                    .map(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()),
            )
            .fold(f64::INFINITY, f64::min);
    }
    let n = h.len();
    let mut inside = true;
    let mut nearest = f64::INFINITY;
    for k in 0..n {
        let (a, b) = (h[k], h[(k + 1) % n]);
        let side = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        inside &= side >= 0.0;
        nearest = nearest.min(segment_distance(p, a, b));
    }
    if inside { nearest } else { -nearest }
}

/// How the checker treats the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A gait's cycle: played in a loop, each leg swings once by the stride.
    Cycle,
    /// A transition table: played once; each foot moves at most once.
    Transition,
}

/// Checks one table (its JSON) for `robot`.
pub fn check(robot: &Robot, t: &Value, kind: Kind) -> Findings {
    let mut f = Findings {
        min_margin: (f64::INFINITY, 0),
        min_zmp_margin: (f64::INFINITY, 0),
        ..Findings::default()
    };
    let frames = t["frames"].as_array().expect("frames");
    let period_s = num(&t["frame_period_ms"]) / 1000.0;
    let required = num(&t["required_margin_mm"]);
    let max_step = num(&t["max_joint_step_deg"]);
    let wrap = Wrap::of(t, frames);
    for fr in frames {
        check_frame(robot, fr, required, &mut f);
    }
    // Consecutive frames; a cycle's last frame is followed by its first,
    // one stride on.
    let n = frames.len();
    let pairs = match kind {
        Kind::Cycle => n,
        Kind::Transition => n.saturating_sub(1),
    };
    for k in 0..pairs {
        let (a, b) = (&frames[k], &frames[(k + 1) % n]);
        let across = if k + 1 == n { wrap } else { Wrap::NONE };
        check_pair(robot, a, b, across, period_s, max_step, &mut f);
    }
    check_dynamics(robot, frames, kind, wrap, period_s, required, &mut f);
    check_swings(t, frames, kind, &mut f);
    if kind == Kind::Cycle {
        check_reach_rule(t, &mut f);
    }
    f
}

/// Second differences over each frame and its neighbours (a cycle wraps,
/// its next cycle one `stride` on; a transition's first and last frames,
/// whose neighbours are in other tables, count as unaccelerated): joint
/// accelerations against the servo limits, and the zero-moment point
/// `c − z·a/(g + a_z)` of the centre of mass against the polygon of the
/// feet on the ground (stance feet, and a swing foot at ground height).
fn check_dynamics(
    robot: &Robot,
    frames: &[Value],
    kind: Kind,
    wrap: Wrap,
    period_s: f64,
    required: f64,
    f: &mut Findings,
) {
    const G_MM_S2: f64 = 9806.65;
    let n = frames.len();
    let p2 = period_s * period_s;
    for k in 0..n {
        let inner = k > 0 && k + 1 < n;
        let neighbours = match kind {
            Kind::Cycle => Some(((k + n - 1) % n, (k + 1) % n)),
            Kind::Transition if inner => Some((k - 1, k + 1)),
            Kind::Transition => None,
        };
        let fr = &frames[k];
        // The centre of mass, turned with the body.
        let com = world_of(fr, robot.com);
        let mut accel = [0.0; 3];
        if let Some((a, c)) = neighbours {
            let before = world_of(&frames[a], robot.com);
            let after = world_of(&frames[c], robot.com);
            // Across the wrap the neighbour lies a cycle before or after.
            let before = if k == 0 {
                wrap.apply(before, -1.0)
            } else {
                before
            };
            let after = if k + 1 == n {
                wrap.apply(after, 1.0)
            } else {
                after
            };
            for d in 0..3 {
                accel[d] = (after[d] - 2.0 * com[d] + before[d]) / p2;
            }
            for i in 0..4 {
                let (qa, qb, qc) = (
                    &frames[a]["joints_deg"][i],
                    &fr["joints_deg"][i],
                    &frames[c]["joints_deg"][i],
                );
                if qa.is_null() || qb.is_null() || qc.is_null() {
                    continue;
                }
                let (qa, qb, qc) = (v3(qa), v3(qb), v3(qc));
                for j in 0..3 {
                    let acc = ((qc[j] - qb[j]) - (qb[j] - qa[j])).abs() / p2;
                    f.max_accel_deg_s2 = f.max_accel_deg_s2.max(acc);
                    let limit = robot.legs[i].accel_deg_s2[j];
                    if !(acc <= limit) {
                        f.problems.push(format!(
                            "accel frame {k} leg {} joint {}: {acc} deg/s^2 above {limit}",
                            i + 1,
                            j + 1
                        ));
                    }
                }
            }
        }
        let on_ground: Vec<[f64; 2]> = (0..4)
            .filter(|&i| {
                fr["stance"][i].as_bool() == Some(true)
                    || num(&fr["feet_world_mm"][i][2]).abs() <= 1e-9
            })
            .map(|i| {
                [
                    num(&fr["feet_world_mm"][i][0]),
                    num(&fr["feet_world_mm"][i][1]),
                ]
            })
            .collect();
        let scale = com[2] / (G_MM_S2 + accel[2]);
        let zmp = [com[0] - scale * accel[0], com[1] - scale * accel[1]];
        let m = margin(&on_ground, zmp);
        if m < f.min_zmp_margin.0 {
            f.min_zmp_margin = (m, k);
        }
        if !(m >= required) {
            f.problems.push(format!(
                "zmp frame {k}: zero-moment point margin {m} mm below the required {required} mm"
            ));
        }
    }
}

fn check_frame(robot: &Robot, fr: &Value, required: f64, f: &mut Findings) {
    let k = fr["index"].as_u64().unwrap_or(0) as usize;
    let mut stance_feet = Vec::new();
    for i in 0..4 {
        let foot_body = v3(&fr["feet_body_mm"][i]);
        let foot_world = v3(&fr["feet_world_mm"][i]);
        let moved = sub(foot_world, world_of(fr, foot_body));
        if norm(moved) > 1e-9 {
            f.problems.push(format!(
                "frame {k} leg {}: body and world feet disagree by {} mm",
                i + 1,
                norm(moved)
            ));
        }
        let stance = fr["stance"][i].as_bool().unwrap_or(false);
        if stance {
            if foot_world[2].abs() > 1e-9 {
                f.problems.push(format!(
                    "frame {k} leg {}: a stance foot {} mm off the ground",
                    i + 1,
                    foot_world[2]
                ));
            }
            stance_feet.push([foot_world[0], foot_world[1]]);
        }
        let q = &fr["joints_deg"][i];
        if q.is_null() {
            f.problems
                .push(format!("reach frame {k} leg {}: no joint angles", i + 1));
            continue;
        }
        // A sag-compensated table's angles are commands: the plan is the
        // command less the frame's `sag_offset_deg`; both keep the limits.
        let q = v3(q);
        let offset = &fr["sag_offset_deg"][i];
        let planned = if offset.is_null() {
            q
        } else {
            sub(q, v3(offset))
        };
        let miss = norm(sub(robot.foot_body(i, planned), foot_body));
        f.max_fk_miss_mm = f.max_fk_miss_mm.max(miss);
        if !(miss <= 1e-6) {
            f.problems.push(format!(
                "fk frame {k} leg {}: FK misses the foot by {miss} mm",
                i + 1
            ));
        }
        for angles in [q, planned] {
            for j in 0..3 {
                let [lo, hi] = robot.legs[i].limits_deg[j];
                if !(angles[j] >= lo - 1e-7 && angles[j] <= hi + 1e-7) {
                    f.problems.push(format!(
                        "limits frame {k} leg {} joint {}: {} deg outside [{lo}, {hi}]",
                        i + 1,
                        j + 1,
                        angles[j]
                    ));
                }
            }
        }
    }
    let com = world_of(fr, robot.com);
    let m = margin(&stance_feet, [com[0], com[1]]);
    let stated = num(&fr["stability_margin_mm"]);
    f.margin_disagreement = f.margin_disagreement.max((m - stated).abs());
    if !((m - stated).abs() <= 1e-6) {
        f.problems.push(format!(
            "margin frame {k}: recomputed {m} mm, the table says {stated} mm"
        ));
    }
    if m < f.min_margin.0 {
        f.min_margin = (m, k);
    }
    if m < required {
        f.problems.push(format!(
            "margin frame {k}: {m} mm below the required {required} mm"
        ));
    }
}

fn check_pair(
    robot: &Robot,
    a: &Value,
    b: &Value,
    across: Wrap,
    period_s: f64,
    max_step: f64,
    f: &mut Findings,
) {
    let k = b["index"].as_u64().unwrap_or(0) as usize;
    for i in 0..4 {
        let both = a["stance"][i].as_bool() == Some(true) && b["stance"][i].as_bool() == Some(true);
        if both {
            let pa = v3(&a["feet_world_mm"][i]);
            let pb = v3(&b["feet_world_mm"][i]);
            // The first frame of the next cycle stands one cycle on.
            let slip = norm(sub(across.apply(pb, 1.0), pa));
            if slip > 1e-9 {
                f.problems.push(format!(
                    "slip frame {k} leg {}: a stance foot moves {slip} mm",
                    i + 1
                ));
            }
        }
        let (qa, qb) = (&a["joints_deg"][i], &b["joints_deg"][i]);
        if qa.is_null() || qb.is_null() {
            continue;
        }
        let (qa, qb) = (v3(qa), v3(qb));
        for j in 0..3 {
            let step = (qb[j] - qa[j]).abs();
            let speed = step / period_s;
            f.max_speed_deg_s = f.max_speed_deg_s.max(speed);
            f.max_step_deg = f.max_step_deg.max(step);
            let limit = robot.legs[i].speed_deg_s[j];
            if speed > limit {
                f.problems.push(format!(
                    "speed frame {k} leg {} joint {}: {speed} deg/s above {limit}",
                    i + 1,
                    j + 1
                ));
            }
            if step > max_step {
                f.problems.push(format!(
                    "step frame {k} leg {} joint {}: {step} deg above {max_step}",
                    i + 1,
                    j + 1
                ));
            }
        }
    }
}

/// One leg in the air at a time, in the table's swing order, each once; in
/// a cycle every leg swings and moves its foot by the stride.
fn check_swings(t: &Value, frames: &[Value], kind: Kind, f: &mut Findings) {
    let mut order: Vec<u64> = Vec::new();
    for fr in frames {
        let k = fr["index"].as_u64().unwrap_or(0);
        let up: Vec<usize> = (0..4)
            .filter(|&i| fr["stance"][i].as_bool() != Some(true))
            .collect();
        let swing = fr["swing_leg"].as_u64();
        match (up.as_slice(), swing) {
            ([], None) => {}
            ([i], Some(l)) if *i as u64 + 1 == l => {
                if order.last() != Some(&l) {
                    order.push(l);
                }
            }
            _ => f
                .problems
                .push(format!("frame {k}: feet up {up:?}, swing leg {swing:?}")),
        }
    }
    let mut seen = order.clone();
    seen.sort();
    seen.dedup();
    if seen.len() != order.len() {
        f.problems
            .push(format!("swing order {order:?}: a leg swings twice"));
    }
    let stated: Vec<u64> = t["swing_order"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_u64).collect())
        .unwrap_or_default();
    let follows = order.iter().all(|l| stated.contains(l))
        && order.windows(2).all(|w| {
            stated.iter().position(|x| *x == w[0]) < stated.iter().position(|x| *x == w[1])
        });
    if kind == Kind::Cycle && order != stated || !follows {
        f.problems
            .push(format!("swing order {order:?}, the table says {stated:?}"));
    }
    if kind == Kind::Cycle {
        let wrap = Wrap::of(t, frames);
        let n = frames.len();
        for leg in 0..4 {
            let ks: Vec<usize> = (0..n)
                .filter(|&k| frames[k]["stance"][leg].as_bool() != Some(true))
                .collect();
            let (Some(&first), Some(&last)) = (ks.first(), ks.last()) else {
                continue;
            };
            let before = if first == 0 {
                wrap.apply(v3(&frames[n - 1]["feet_world_mm"][leg]), -1.0)
            } else {
                v3(&frames[first - 1]["feet_world_mm"][leg])
            };
            let after = v3(&frames[last]["feet_world_mm"][leg]);
            // A swing moves its foot by one cycle's motion.
            let miss = norm(sub(after, wrap.apply(before, 1.0)));
            if miss > 1e-9 {
                f.problems.push(format!(
                    "stride leg {}: the swing misses the stride by {miss} mm",
                    leg + 1
                ));
            }
        }
    }
}

/// The ¾ rule: each leg's used part is `reach_fraction` of its segment
/// after `reach_clearance_mm` at both ends, on the end away from the body
/// centre along the travel direction, and its stroke (one stride long)
/// lies inside the used part.
fn check_reach_rule(t: &Value, f: &mut Findings) {
    if let Some(turn) = t.get("turn") {
        return check_arc_rule(t, turn, f);
    }
    let fraction = num(&t["reach_fraction"]);
    let clearance = num(&t["reach_clearance_mm"]);
    let stride = num(&t["stride_mm"]);
    let dir = [
        num(&t["direction_body"][0]),
        num(&t["direction_body"][1]),
        0.0,
    ];
    let along = |p: V3| p[0] * dir[0] + p[1] * dir[1];
    for r in t["reach"].as_array().into_iter().flatten() {
        let leg = r["leg"].as_u64().unwrap_or(0);
        let (s0, s1) = (along(v3(&r["segment"][0])), along(v3(&r["segment"][1])));
        let (u0, u1) = (along(v3(&r["used"][0])), along(v3(&r["used"][1])));
        let (k0, k1) = (along(v3(&r["stroke"][0])), along(v3(&r["stroke"][1])));
        let usable = (s1 - s0) - 2.0 * clearance;
        if ((u1 - u0) - fraction * usable).abs() > 1e-6 {
            f.problems.push(format!(
                "reach leg {leg}: the used part is {} mm, {fraction} of {usable} is {}",
                u1 - u0,
                fraction * usable
            ));
        }
        let outer_is_end = along(v3(&r["neutral_mm"])) >= 0.0;
        let (edge, want) = if outer_is_end {
            (u1, s1 - clearance)
        } else {
            (u0, s0 + clearance)
        };
        if (edge - want).abs() > 1e-6 {
            f.problems.push(format!(
                "reach leg {leg}: the used part does not start {clearance} mm from the outer end"
            ));
        }
        if ((k1 - k0) - stride).abs() > 1e-6 || k0 < u0 - 1e-6 || k1 > u1 + 1e-6 {
            f.problems.push(format!(
                "reach leg {leg}: the stroke [{k0}, {k1}] is not a stride inside [{u0}, {u1}]"
            ));
        }
    }
}

/// The ¾ rule on the reach arcs of a turning table: along each leg's arc
/// about the turning centre (lengths along the arc), the used part is
/// `reach_fraction` of the arc after `reach_clearance_mm` at both ends; it
/// is at the end the body moves towards for a leg ahead of the body centre
/// in that motion (n · v > 0, v the body point's velocity at the neutral
/// foot n), at the other end for a leg behind, in the middle for a leg
/// level with it; the stroke sweeps the turn per cycle inside it.
fn check_arc_rule(t: &Value, turn: &Value, f: &mut Findings) {
    let fraction = num(&t["reach_fraction"]);
    let clearance = num(&t["reach_clearance_mm"]);
    let c = [
        num(&turn["centre_body_mm"][0]),
        num(&turn["centre_body_mm"][1]),
    ];
    let angle = num(&turn["deg_per_cycle"]).to_radians();
    let sign = angle.signum();
    for r in t["reach"].as_array().into_iter().flatten() {
        let leg = r["leg"].as_u64().unwrap_or(0);
        let n = v3(&r["neutral_mm"]);
        let rel = [n[0] - c[0], n[1] - c[1]];
        let radius = rel[0].hypot(rel[1]);
        // Arc length from the neutral foot to p, counter-clockwise positive.
        let along = |p: V3| {
            let q = [p[0] - c[0], p[1] - c[1]];
            let cross = rel[0] * q[1] - rel[1] * q[0];
            let dot = rel[0] * q[0] + rel[1] * q[1];
            radius * cross.atan2(dot)
        };
        let (s0, s1) = (along(v3(&r["segment"][0])), along(v3(&r["segment"][1])));
        let (u0, u1) = (along(v3(&r["used"][0])), along(v3(&r["used"][1])));
        let (k0, k1) = (along(v3(&r["stroke"][0])), along(v3(&r["stroke"][1])));
        let usable = (s1 - s0) - 2.0 * clearance;
        if ((u1 - u0) - fraction * usable).abs() > 1e-6 {
            f.problems.push(format!(
                "reach leg {leg}: the used arc is {} mm, {fraction} of {usable} is {}",
                u1 - u0,
                fraction * usable
            ));
        }
        let v = [-rel[1] * sign, rel[0] * sign];
        let ahead = n[0] * v[0] + n[1] * v[1];
        let level = ahead.abs() <= 1e-9 * (n[0].hypot(n[1]) * v[0].hypot(v[1])).max(1.0);
        // The counter-clockwise end is the one a left turn moves towards.
        let towards_end = (ahead > 0.0) == (sign > 0.0);
        let (edge, want) = if level {
            (0.5 * (u0 + u1), 0.5 * (s0 + s1))
        } else if towards_end {
            (u1, s1 - clearance)
        } else {
            (u0, s0 + clearance)
        };
        if (edge - want).abs() > 1e-6 {
            f.problems.push(format!(
                "reach leg {leg}: the used arc is not where the rule puts it ({edge} mm, not {want} mm)"
            ));
        }
        // Lift-off behind, touch-down ahead in the sense of the turn.
        let swept = (k1 - k0) * sign;
        if (swept - angle.abs() * radius).abs() > 1e-6
            || k0.min(k1) < u0 - 1e-6
            || k0.max(k1) > u1 + 1e-6
        {
            f.problems.push(format!(
                "reach leg {leg}: the stroke [{k0}, {k1}] does not sweep the turn inside [{u0}, {u1}]"
            ));
        }
    }
}

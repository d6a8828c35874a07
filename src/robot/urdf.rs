//! URDF export of a robot (`spider-ik urdf`): the body and, per leg, coxa,
//! femur, tibia and foot links joined by the three revolute joints, with
//! origins from the mount and DH parameters, limits from the robot file,
//! and simple visuals, collision shapes and inertias, so that the robot
//! loads in ROS tools, PyBullet and MuJoCo. The only module that writes
//! URDF (docs/urdf.md).
//!
//! Frames: the link frame of each moving link is the DH frame before the
//! link's `Tz(d) · Tx(a) · Rx(α)`, turned by the joint. With `θ = q +
//! θ_offset`, the joints' origins are
//!
//! ```text
//! L{i}1: base_link → coxa   body_from_leg · Rz(θ_offset,1)
//! L{i}2: coxa → femur       Tz(d1) · Tx(a1) · Rx(α1) · Rz(θ_offset,2)
//! L{i}3: femur → tibia      Tz(d2) · Tx(a2) · Rx(α2) · Rz(θ_offset,3)
//! foot (fixed): tibia → foot  Tz(d3) · Tx(a3) · Rx(α3)
//! ```
//!
//! each turning about its z axis by q, so the foot frame's origin is the
//! foot of eq. (2). URDF is in metres and radians.

use std::fmt::Write as _;

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::robot::{DhJoint, Leg, Robot};

/// Share of the robot's mass given to each of a leg's three moving links:
/// 3 %, 66 g of the shipped 2.2 kg (an MG996R-class servo of 55 g and its
/// bracket).
pub const LINK_MASS_FRACTION: f64 = 0.03;
/// Share of the robot's mass given to each foot: 0.5 %.
pub const FOOT_MASS_FRACTION: f64 = 0.005;
/// Radius of the links' cylinders (mm).
pub const LINK_RADIUS_MM: f64 = 12.0;
/// Radius of the tibia's collision cylinder (mm): narrower than the foot
/// sphere, so that a tibia lying close to horizontal cannot touch a floor
/// its foot stands on (only the foot does, at any tibia angle).
pub const TIBIA_COLLISION_RADIUS_MM: f64 = 8.0;
/// Radius of the foot sphere (mm).
pub const FOOT_RADIUS_MM: f64 = 10.0;
/// Height of the body box (mm).
pub const BODY_HEIGHT_MM: f64 = 30.0;

fn rz(theta: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    )
}

/// `Tz(d) · Tx(a) · Rx(α)` of a DH joint.
fn link_transform(j: &DhJoint) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(j.a_mm, 0.0, j.d_mm),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), j.alpha_rad),
    )
}

/// XML-escaped text.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// `<origin xyz="…" rpy="…"/>` of a transform given in mm.
fn origin(t: &Isometry3<f64>) -> String {
    let p = t.translation.vector / 1000.0;
    let (r, pi, y) = Rotation3::from(t.rotation).euler_angles();
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        clean(p.x),
        clean(p.y),
        clean(p.z),
        clean(r),
        clean(pi),
        clean(y)
    )
}

/// `v` with a negative zero made positive (stable text).
fn clean(v: f64) -> f64 {
    if v == 0.0 { 0.0 } else { v }
}

/// The moment of inertia (kg·m²) of a leg's tibia and foot about the knee
/// axis, as this URDF models them (a solid cylinder of `LINK_RADIUS_MM`
/// along the link length `a`, and the foot sphere at its end): the smallest
/// inertia a servo of the leg drives on its own, which bounds the time step
/// of the physics model's explicit servo torques.
pub fn knee_chain_inertia_kg_m2(robot: &Robot, leg: &Leg) -> f64 {
    let a = leg.dh[2].a_mm / 1000.0;
    let r = LINK_RADIUS_MM / 1000.0;
    let r_foot = FOOT_RADIUS_MM / 1000.0;
    let m = LINK_MASS_FRACTION * robot.body.mass_kg;
    let m_foot = FOOT_MASS_FRACTION * robot.body.mass_kg;
    m * (3.0 * r * r + a * a) / 12.0
        + m * (a / 2.0) * (a / 2.0)
        + m_foot * a * a
        + 0.4 * m_foot * r_foot * r_foot
}

/// Inertia of a solid cylinder of mass `m` (kg), radius `r` and length `l`
/// (m) about its centre, axis along z.
fn cylinder_inertia(m: f64, r: f64, l: f64) -> String {
    let ixx = m * (3.0 * r * r + l * l) / 12.0;
    let izz = m * r * r / 2.0;
    format!("<inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"{ixx}\" iyz=\"0\" izz=\"{izz}\"/>")
}

/// How a link's collision cylinder differs from its visual one.
#[derive(Clone, Copy)]
enum Collision {
    /// The same cylinder.
    AsVisual,
    /// A cylinder of this radius (mm) that stops this far (mm) short of the
    /// next joint: the tibia, which must leave the floor to its foot.
    Trimmed { radius_mm: f64, short_mm: f64 },
}

/// A cylinder of `radius_mm` along `v` (mm) from the link origin, stopping
/// `short_mm` before its end: `(origin, geometry)` elements.
fn cylinder_along(v: &Vector3<f64>, radius_mm: f64, short_mm: f64) -> (String, String) {
    // A tibia shorter than twice the foot radius keeps half its length.
    let len_mm = (v.norm() - short_mm).max(v.norm() / 2.0);
    let u = v.normalize();
    // The cylinder's axis (z) turned onto the segment: about y.
    let beta = v.x.atan2(v.z);
    let at = Isometry3::from_parts(
        Translation3::from(u * len_mm / 2.0),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), beta),
    );
    (
        origin(&at),
        format!(
            "<geometry><cylinder radius=\"{}\" length=\"{}\"/></geometry>",
            radius_mm / 1000.0,
            len_mm / 1000.0
        ),
    )
}

/// A link that is a cylinder from its origin to the next joint (`Tz(d)Tx(a)`).
fn segment_link(out: &mut String, name: &str, j: &DhJoint, mass: f64, collision: Collision) {
    let v = Vector3::new(j.a_mm, 0.0, j.d_mm);
    let len_mm = v.norm();
    let r_m = LINK_RADIUS_MM / 1000.0;
    let _ = writeln!(out, "  <link name=\"{}\">", esc(name));
    if len_mm > 0.0 {
        // The cylinder's axis (z) turned onto the segment: about y.
        let beta = v.x.atan2(v.z);
        let at = Isometry3::from_parts(
            Translation3::from(v / 2.0),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), beta),
        );
        let o = origin(&at);
        let geometry = format!(
            "<geometry><cylinder radius=\"{r_m}\" length=\"{}\"/></geometry>",
            len_mm / 1000.0
        );
        let _ = writeln!(
            out,
            "    <inertial>{o}<mass value=\"{mass}\"/>{}</inertial>",
            cylinder_inertia(mass, r_m, len_mm / 1000.0)
        );
        let _ = writeln!(
            out,
            "    <visual>{o}{geometry}<material name=\"aluminium\"/></visual>"
        );
        match collision {
            Collision::AsVisual => {
                let _ = writeln!(out, "    <collision>{o}{geometry}</collision>");
            }
            Collision::Trimmed {
                radius_mm,
                short_mm,
            } => {
                let (o, geometry) = cylinder_along(&v, radius_mm, short_mm);
                let _ = writeln!(out, "    <collision>{o}{geometry}</collision>");
            }
        }
    } else {
        let i = 0.4 * mass * r_m * r_m;
        let _ = writeln!(
            out,
            "    <inertial><mass value=\"{mass}\"/><inertia ixx=\"{i}\" ixy=\"0\" ixz=\"0\" iyy=\"{i}\" iyz=\"0\" izz=\"{i}\"/></inertial>"
        );
    }
    let _ = writeln!(out, "  </link>");
}

fn revolute(
    out: &mut String,
    name: &str,
    parent: &str,
    child: &str,
    at: &Isometry3<f64>,
    leg: &Leg,
    j: usize,
) {
    let lim = leg.limits[j];
    let _ = writeln!(
        out,
        "  <joint name=\"{}\" type=\"revolute\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    {}\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>\n  </joint>",
        esc(name),
        esc(parent),
        esc(child),
        origin(at),
        lim.min_rad,
        lim.max_rad,
        leg.dynamics[j].stall_torque_nm,
        leg.max_speed_deg_s[j].to_radians()
    );
}

/// Link names of leg `i` (1..4): coxa, femur, tibia, foot.
pub fn link_names(i: u8) -> [String; 4] {
    ["coxa", "femur", "tibia", "foot"].map(|n| format!("leg{i}_{n}"))
}

/// The URDF document of `robot`.
pub fn to_urdf(robot: &Robot) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        out,
        "<!-- generated by spider-kit {} from robot '{}'; metres, radians; joint L{{i}}{{j}} is joint j of leg i (docs/urdf.md) -->",
        env!("CARGO_PKG_VERSION"),
        esc(&robot.name).replace("--", "- -")
    );
    let _ = writeln!(out, "<robot name=\"{}\">", esc(&robot.name));
    let _ = writeln!(
        out,
        "  <material name=\"aluminium\"><color rgba=\"0.75 0.75 0.78 1\"/></material>\n  <material name=\"board\"><color rgba=\"0.1 0.4 0.2 1\"/></material>\n  <material name=\"rubber\"><color rgba=\"0.1 0.1 0.1 1\"/></material>"
    );

    // The body: a box, its mass what the legs leave of the total.
    let b = &robot.body;
    let link_mass = LINK_MASS_FRACTION * b.mass_kg;
    let foot_mass = FOOT_MASS_FRACTION * b.mass_kg;
    let body_mass = b.mass_kg - 4.0 * (3.0 * link_mass + foot_mass);
    let (lx, ly, lz) = (
        b.length_mm / 1000.0,
        b.width_mm / 1000.0,
        BODY_HEIGHT_MM / 1000.0,
    );
    let com = Isometry3::translation(b.com_body_mm.x, b.com_body_mm.y, b.com_body_mm.z);
    let box_geometry = format!("<geometry><box size=\"{lx} {ly} {lz}\"/></geometry>");
    let _ = writeln!(out, "  <link name=\"base_link\">");
    let _ = writeln!(
        out,
        "    <inertial>{}<mass value=\"{body_mass}\"/><inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/></inertial>",
        origin(&com),
        body_mass * (ly * ly + lz * lz) / 12.0,
        body_mass * (lx * lx + lz * lz) / 12.0,
        body_mass * (lx * lx + ly * ly) / 12.0
    );
    let _ = writeln!(
        out,
        "    <visual><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>{box_geometry}<material name=\"board\"/></visual>"
    );
    let _ = writeln!(
        out,
        "    <collision><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>{box_geometry}</collision>"
    );
    let _ = writeln!(out, "  </link>");

    for leg in &robot.legs {
        let i = leg.id.number();
        let [coxa, femur, tibia, foot] = link_names(i);
        let _ = writeln!(
            out,
            "  <!-- Leg{i} ({}) -->",
            esc(&leg.name).replace("--", "- -")
        );
        segment_link(&mut out, &coxa, &leg.dh[0], link_mass, Collision::AsVisual);
        segment_link(&mut out, &femur, &leg.dh[1], link_mass, Collision::AsVisual);
        let tibia_collision = Collision::Trimmed {
            radius_mm: TIBIA_COLLISION_RADIUS_MM,
            short_mm: FOOT_RADIUS_MM,
        };
        segment_link(&mut out, &tibia, &leg.dh[2], link_mass, tibia_collision);
        let r_m = FOOT_RADIUS_MM / 1000.0;
        let inertia = 0.4 * foot_mass * r_m * r_m;
        let sphere = format!("<geometry><sphere radius=\"{r_m}\"/></geometry>");
        let _ = writeln!(
            out,
            "  <link name=\"{foot}\">\n    <inertial><mass value=\"{foot_mass}\"/><inertia ixx=\"{inertia}\" ixy=\"0\" ixz=\"0\" iyy=\"{inertia}\" iyz=\"0\" izz=\"{inertia}\"/></inertial>\n    <visual><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>{sphere}<material name=\"rubber\"/></visual>\n    <collision><origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>{sphere}</collision>\n  </link>"
        );
        let [j1, j2, j3] = &leg.dh;
        let o1 = leg.mount.body_from_leg() * rz(j1.theta_offset_rad);
        let o2 = link_transform(j1) * rz(j2.theta_offset_rad);
        let o3 = link_transform(j2) * rz(j3.theta_offset_rad);
        revolute(&mut out, &format!("L{i}1"), "base_link", &coxa, &o1, leg, 0);
        revolute(&mut out, &format!("L{i}2"), &coxa, &femur, &o2, leg, 1);
        revolute(&mut out, &format!("L{i}3"), &femur, &tibia, &o3, leg, 2);
        let _ = writeln!(
            out,
            "  <joint name=\"leg{i}_foot_joint\" type=\"fixed\">\n    <parent link=\"{tibia}\"/>\n    <child link=\"{foot}\"/>\n    {}\n  </joint>",
            origin(&link_transform(j3))
        );
    }
    let _ = writeln!(out, "</robot>");
    out
}

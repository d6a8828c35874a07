//! The rigid-body engine behind `spider-run physics`: the only module that
//! uses rapier3d and rapier3d-urdf (docs/physics.md#engine).
//!
//! The robot is the URDF of `spider-ik urdf`, loaded as one multibody
//! (reduced coordinates: a free base and twelve revolute joints, the foot
//! welded to its tibia), standing on a fixed floor at z = 0. The servos'
//! torques (src/physics/servo.rs) are applied to the joints explicitly,
//! each step. Units are SI (metres, radians, seconds); rapier computes in
//! `f32`.

use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot, UrdfRobotHandles};

use crate::spider_table::JOINTS;

/// The floor's half thickness (m): a box whose top face is z = 0.
const FLOOR_HALF_THICKNESS_M: f32 = 0.05;
/// A shape closer to the floor than this touches it (m): rapier keeps
/// resting contacts within a fraction of a millimetre.
const TOUCH_DISTANCE_M: f64 = 1e-4;
/// Solver substeps per step (rapier's `num_solver_iterations`; default 4)
/// and Gauss-Seidel iterations in each (default 1): docs/physics.md#engine
/// shows these agree with 16 substeps within 1 % of the stride, at an
/// eighth of the cost.
const SOLVER_SUBSTEPS: usize = 2;
const PGS_ITERATIONS: usize = 4;
/// The floor's half extent (m).
const FLOOR_HALF_EXTENT_M: f32 = 50.0;

/// What the engine could not build.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineError {
    /// rapier3d-urdf rejected the URDF.
    #[error("the robot's URDF does not load in the physics engine: {0}")]
    Urdf(String),
    /// A link or joint the model needs is missing from the URDF.
    #[error("the robot's URDF has no {0}")]
    Missing(String),
}

/// The state of the robot after a step, in the world frame (m, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Base link origin (m).
    pub base_m: [f64; 3],
    /// Base orientation: roll, pitch, yaw (rad; intrinsic XYZ).
    pub roll_pitch_yaw_rad: [f64; 3],
    /// Joint angles L11 … L43 (rad).
    pub q_rad: [f64; JOINTS],
    /// Joint speeds L11 … L43 (rad/s).
    pub qd_rad_s: [f64; JOINTS],
    /// Foot sphere centres, legs 1..4 (m).
    pub feet_m: [[f64; 3]; 4],
    /// Feet touching the floor, legs 1..4.
    pub foot_contact: [bool; 4],
}

/// A robot standing on a floor.
pub struct Engine {
    world: PhysicsWorld,
    /// Multibody handle and link id of each joint L11 … L43.
    joints: Vec<(MultibodyJointHandle, usize)>,
    /// Every rigid body of the robot.
    bodies: Vec<RigidBodyHandle>,
    base: RigidBodyHandle,
    floor: ColliderHandle,
    feet: [ColliderHandle; 4],
    /// Every other collider of the robot and its URDF link name.
    others: Vec<(ColliderHandle, String)>,
}

/// An empty world under gravity with the solver settings of
/// docs/physics.md#engine, stepping `dt_s`.
fn new_world(dt_s: f64) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    let ip = &mut world.integration_parameters;
    ip.dt = dt_s as f32;
    ip.num_solver_iterations = SOLVER_SUBSTEPS;
    ip.num_internal_pgs_iterations = PGS_ITERATIONS;
    ip.friction_model = FrictionModel::Coulomb;
    // Recycled contacts go stale by up to 5 cm at rapier's default: a
    // whole foot lift. Every contact is recomputed at every step.
    ip.contact_recycling = false;
    // Friction also in the bias pass: without it a robot holding a
    // still pose creeps over the floor (about 2 mm/s with the shipped
    // robot's stiff legs), as rapier's friction is a velocity constraint.
    ip.friction_in_bias_pass = true;
    world
}

/// Inserts the floor (its top face at z = 0) and returns its collider.
fn insert_floor(world: &mut PhysicsWorld, friction: f64) -> ColliderHandle {
    let floor_body = world
        .bodies
        .insert(RigidBodyBuilder::fixed().translation(Vector::new(
            0.0,
            0.0,
            -FLOOR_HALF_THICKNESS_M,
        )));
    world.colliders.insert_with_parent(
        ColliderBuilder::cuboid(
            FLOOR_HALF_EXTENT_M,
            FLOOR_HALF_EXTENT_M,
            FLOOR_HALF_THICKNESS_M,
        )
        .friction(friction as f32),
        floor_body,
        &mut world.bodies,
    )
}

/// The multibody handle and link id of each joint L11 … L43.
fn find_joints(
    world: &PhysicsWorld,
    joint_names: &[String],
    handles: &UrdfRobotHandles<Option<MultibodyJointHandle>>,
) -> Result<Vec<(MultibodyJointHandle, usize)>, EngineError> {
    let mut joints = Vec::with_capacity(JOINTS);
    for k in 0..JOINTS {
        let name = format!("L{}{}", k / 3 + 1, k % 3 + 1);
        let n = joint_names
            .iter()
            .position(|j| *j == name)
            .ok_or_else(|| EngineError::Missing(format!("joint {name}")))?;
        let handle = handles.joints[n]
            .joint
            .ok_or_else(|| EngineError::Missing(format!("multibody joint {name}")))?;
        let link = world
            .multibody_joints
            .get(handle)
            .map(|(_, link)| link)
            .ok_or_else(|| EngineError::Missing(format!("multibody joint {name}")))?;
        joints.push((handle, link));
    }
    Ok(joints)
}

impl Engine {
    /// Builds the world: the robot of `urdf` with its base at `base_m`
    /// (upright), its joints at `q0_rad` and every motor holding them, on a
    /// floor of friction `friction`, stepping `dt_s`.
    pub fn new(
        urdf: &str,
        q0_rad: &[f64; JOINTS],
        base_m: [f64; 3],
        friction: f64,
        dt_s: f64,
    ) -> Result<Engine, EngineError> {
        let mut world = new_world(dt_s);
        let options = UrdfLoaderOptions {
            // Masses and inertias come from the URDF's <inertial>.
            collider_blueprint: ColliderBuilder::default()
                .density(0.0)
                .friction(friction as f32),
            ..Default::default()
        };
        let (mut robot, urdf_doc) = UrdfRobot::from_str(urdf, options, std::path::Path::new("."))
            .map_err(|e| EngineError::Urdf(e.to_string()))?;
        robot.append_transform(&Pose::from_translation(Vector::new(
            base_m[0] as f32,
            base_m[1] as f32,
            base_m[2] as f32,
        )));
        let joint_names: Vec<String> = robot
            .joints
            .iter()
            .map(|j| urdf_doc.joints[j.urdf_joint_index].name.clone())
            .collect();
        let link_names: Vec<String> = robot
            .links
            .iter()
            .map(|l| urdf_doc.links[l.urdf_link_index].name.clone())
            .collect();
        let handles = robot.insert_using_multibody_joints(
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
            UrdfMultibodyOptions::empty(),
        );
        let floor = insert_floor(&mut world, friction);

        let joints = find_joints(&world, &joint_names, &handles)?;
        let link_collider = |name: &str| -> Result<Vec<ColliderHandle>, EngineError> {
            let n = link_names
                .iter()
                .position(|l| l == name)
                .ok_or_else(|| EngineError::Missing(format!("link {name}")))?;
            Ok(handles.links[n]
                .colliders
                .iter()
                .map(|c| c.handle)
                .collect())
        };
        let mut feet = [floor; 4];
        for (i, foot) in feet.iter_mut().enumerate() {
            let name = format!("leg{}_foot", i + 1);
            *foot = *link_collider(&name)?
                .first()
                .ok_or_else(|| EngineError::Missing(format!("collision shape on {name}")))?;
        }
        let mut others = Vec::new();
        for (n, link) in handles.links.iter().enumerate() {
            for c in &link.colliders {
                if !feet.contains(&c.handle) {
                    others.push((c.handle, link_names[n].clone()));
                }
            }
            // A robot that stops moving must not fall asleep: its motors'
            // targets change without waking it.
            if let Some(rb) = world.bodies.get_mut(link.body) {
                *rb.activation_mut() = RigidBodyActivation::cannot_sleep();
            }
        }
        let base = handles
            .links
            .first()
            .map(|l| l.body)
            .ok_or_else(|| EngineError::Missing("base link".into()))?;

        let mut engine = Engine {
            world,
            joints,
            bodies: handles.links.iter().map(|l| l.body).collect(),
            base,
            floor,
            feet,
            others,
        };
        engine.pose_joints(q0_rad);
        Ok(engine)
    }

    /// Puts the joints at `q_rad` (the base where it is), without dynamics.
    fn pose_joints(&mut self, q_rad: &[f64; JOINTS]) {
        let Some(&(h0, _)) = self.joints.first() else {
            return;
        };
        let joints = self.joints.clone();
        let Some((mb, _)) = self.world.multibody_joints.get_mut(h0) else {
            return;
        };
        let mut disp = vec![0.0; mb.ndofs()];
        for (k, &(_, link)) in joints.iter().enumerate() {
            if let Some(l) = mb.link(link) {
                disp[l.assembly_id()] = q_rad[k] as f32;
            }
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
    }

    /// The torque of each joint's servo for the next step (N·m, about the
    /// joint axis, positive turning the joint's angle up): a couple on the
    /// joint's child link and its parent, which the multibody turns into
    /// exactly that generalised force on the joint.
    pub fn apply_joint_torques(&mut self, torque_nm: &[f64; JOINTS]) {
        for &h in &self.bodies {
            if let Some(rb) = self.world.bodies.get_mut(h) {
                rb.reset_torques(false);
            }
        }
        for (k, &(handle, link)) in self.joints.iter().enumerate() {
            let Some((mb, _)) = self.world.multibody_joints.get(handle) else {
                continue;
            };
            let Some(l) = mb.link(link) else {
                continue;
            };
            let Some(parent) = l.parent_id().and_then(|p| mb.link(p)) else {
                continue;
            };
            let axis =
                l.local_to_world().rotation * (l.joint.data.local_frame2.rotation * Vector::X);
            let couple = axis * torque_nm[k] as f32;
            let (child, parent) = (l.rigid_body_handle(), parent.rigid_body_handle());
            if let Some(rb) = self.world.bodies.get_mut(child) {
                rb.add_torque(couple, false);
            }
            if let Some(rb) = self.world.bodies.get_mut(parent) {
                rb.add_torque(-couple, false);
            }
        }
    }

    /// Sets the friction coefficient of the feet and the floor.
    pub fn set_friction(&mut self, friction: f64) {
        for h in self.feet.iter().chain([&self.floor]) {
            if let Some(c) = self.world.colliders.get_mut(*h) {
                c.set_friction(friction as f32);
            }
        }
    }

    /// Advances the world by one time step.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// The robot's state now.
    pub fn state(&self) -> State {
        let rb = &self.world.bodies[self.base];
        let p = rb.translation();
        let (roll, pitch, yaw) = rb.rotation().to_euler(rapier3d::glamx::EulerRot::XYZ);
        let mut q_rad = [0.0; JOINTS];
        let mut qd_rad_s = [0.0; JOINTS];
        for (k, &(handle, link)) in self.joints.iter().enumerate() {
            if let Some((mb, _)) = self.world.multibody_joints.get(handle)
                && let Some(l) = mb.link(link)
            {
                q_rad[k] = f64::from(l.joint.coords()[3]);
                qd_rad_s[k] = mb
                    .joint_velocity(l)
                    .iter()
                    .next()
                    .map_or(0.0, |v| f64::from(*v));
            }
        }
        let feet_m = self.feet.map(|h| {
            let t = self.world.colliders[h].position().translation;
            [f64::from(t.x), f64::from(t.y), f64::from(t.z)]
        });
        let foot_contact = self.feet.map(|h| self.touches_floor(h));
        State {
            base_m: [f64::from(p.x), f64::from(p.y), f64::from(p.z)],
            roll_pitch_yaw_rad: [f64::from(roll), f64::from(pitch), f64::from(yaw)],
            q_rad,
            qd_rad_s,
            feet_m,
            foot_contact,
        }
    }

    /// The links other than the feet that touch the floor now (URDF names).
    pub fn other_contacts(&self) -> Vec<&str> {
        self.others
            .iter()
            .filter(|(h, _)| self.touches_floor(*h))
            .map(|(_, name)| name.as_str())
            .collect()
    }

    fn touches_floor(&self, collider: ColliderHandle) -> bool {
        self.floor_distance_m(collider)
            .is_some_and(|d| d < TOUCH_DISTANCE_M)
    }

    /// The smallest distance (m; negative: penetration) of the contact
    /// points the narrow phase tracks between `collider` and the floor;
    /// `None` when the two are not close.
    fn floor_distance_m(&self, collider: ColliderHandle) -> Option<f64> {
        let pair = self.world.narrow_phase.contact_pair(self.floor, collider)?;
        pair.manifolds()
            .iter()
            .flat_map(|m| m.points.iter().map(|p| f64::from(p.dist)))
            .reduce(f64::min)
    }
}

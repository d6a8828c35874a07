//! The URDF export against an independent implementation: the file is
//! parsed by urdf-rs and its forward kinematics computed by the `k` crate,
//! and every foot must land where spider-kit's FK puts it, within 1e-9 mm,
//! on random joint angles for every leg of three robots (the shipped one,
//! and test robots with α1 = ±90°, non-zero d1 and θ offsets).

use std::path::Path;

use proptest::prelude::*;
use spider_kit::kinematics::foot_body;
use spider_kit::robot::urdf::{link_names, to_urdf};
use spider_kit::robot::{self, LegId, Robot};

fn robot_at(rel: &str) -> Robot {
    robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

fn robots() -> Vec<Robot> {
    vec![
        robot_at("robots/spider.yaml"),
        robot_at("tests/fixtures/wide.yaml"),
        robot_at("tests/fixtures/wide-alpha-minus.yaml"),
    ]
}

fn chain(robot: &Robot) -> k::Chain<f64> {
    let parsed = urdf_rs::read_from_string(&to_urdf(robot)).expect("urdf-rs parses the URDF");
    k::Chain::from(&parsed)
}

#[test]
fn the_urdf_has_the_links_joints_and_limits_of_the_robot() {
    for robot in robots() {
        let parsed = urdf_rs::read_from_string(&to_urdf(&robot)).unwrap();
        assert_eq!(parsed.name, robot.name);
        assert_eq!(parsed.links.len(), 1 + 4 * 4);
        assert_eq!(parsed.joints.len(), 4 * 4);
        for leg in LegId::ALL {
            let l = robot.leg(leg);
            for j in 0..3 {
                let name = leg.joint_name(j + 1);
                let joint = parsed.joints.iter().find(|x| x.name == name).unwrap();
                assert!(matches!(joint.joint_type, urdf_rs::JointType::Revolute));
                assert_eq!(joint.axis.xyz.0, [0.0, 0.0, 1.0]);
                assert_eq!(joint.limit.lower, l.limits[j].min_rad);
                assert_eq!(joint.limit.upper, l.limits[j].max_rad);
                assert!(joint.limit.velocity > 0.0 && joint.limit.effort > 0.0);
            }
            let [coxa, femur, tibia, foot] = link_names(leg.number());
            for name in [&coxa, &femur, &tibia, &foot] {
                let link = parsed.links.iter().find(|x| &x.name == name).unwrap();
                assert!(link.inertial.mass.value > 0.0, "{name}");
            }
            let tibia_link = parsed.links.iter().find(|x| x.name == tibia).unwrap();
            assert_eq!(tibia_link.visual.len(), 1);
            assert_eq!(tibia_link.collision.len(), 1);
        }
        let total: f64 = parsed.links.iter().map(|l| l.inertial.mass.value).sum();
        assert!((total - robot.body.mass_kg).abs() < 1e-9, "{total}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn k_forward_kinematics_of_the_urdf_equals_spider_kit_fk(
        which in 0usize..3,
        fractions in proptest::collection::vec(0.0f64..=1.0, 12),
    ) {
        let robot = &robots()[which];
        let chain = chain(robot);
        let mut q = [[0.0; 3]; 4];
        for leg in LegId::ALL {
            let l = robot.leg(leg);
            for j in 0..3 {
                let lim = l.limits[j];
                let v = lim.min_rad + fractions[leg.index() * 3 + j] * (lim.max_rad - lim.min_rad);
                q[leg.index()][j] = v;
                let node = chain.find(&leg.joint_name(j + 1)).expect("joint in the chain");
                node.set_joint_position(v).expect("inside the URDF limits");
            }
        }
        chain.update_transforms();
        for leg in LegId::ALL {
            let foot = chain
                .find(&format!("leg{}_foot_joint", leg.number()))
                .unwrap()
                .world_transform()
                .unwrap();
            let t = foot.translation.vector * 1000.0;
            let expected = foot_body(robot, leg, &q[leg.index()]);
            let err = ((t.x - expected.x).powi(2) + (t.y - expected.y).powi(2) + (t.z - expected.z).powi(2)).sqrt();
            prop_assert!(err < 1e-9, "{} {leg}: {err:e} mm", robot.name);
        }
    }
}

/// Only the foot can touch a floor the foot stands on: the tibia's
/// collision cylinder is narrower than the foot sphere and stops a foot
/// radius short of its centre, so its lowest point stays above the
/// sphere's bottom at any tibia angle.
#[test]
fn the_tibia_collision_shape_stays_clear_of_the_floor_under_its_foot() {
    for robot in robots() {
        let parsed = urdf_rs::read_from_string(&to_urdf(&robot)).unwrap();
        for leg in &robot.legs {
            let [_, _, tibia, foot] = link_names(leg.id.number());
            let find = |name: &str| parsed.links.iter().find(|l| l.name == name).unwrap();
            let foot_r = match find(&foot).collision[0].geometry {
                urdf_rs::Geometry::Sphere { radius } => radius,
                ref g => panic!("{g:?}"),
            };
            let c = &find(&tibia).collision[0];
            let (r, len) = match c.geometry {
                urdf_rs::Geometry::Cylinder { radius, length } => (radius, length),
                ref g => panic!("{g:?}"),
            };
            let tibia_len_m = leg.dh[2].a_mm.hypot(leg.dh[2].d_mm) / 1000.0;
            assert!(
                r < foot_r,
                "{tibia}: radius {r} against the foot's {foot_r}"
            );
            // The cylinder is centred on the segment from the knee: it ends
            // at 2 * origin along the tibia.
            let end = 2.0 * c.origin.xyz.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((end - len).abs() < 1e-9, "{tibia}: {end} vs {len}");
            if tibia_len_m >= 2.0 * foot_r {
                assert!(
                    tibia_len_m - end >= foot_r - 1e-9,
                    "{tibia} ends {end} m of {tibia_len_m}"
                );
            }
            // Lowest point of the rim above the sphere's bottom, tibia at
            // angle phi below horizontal, foot centre at height foot_r.
            for deg in 0..=90 {
                let phi = f64::from(deg).to_radians();
                let short = tibia_len_m - end;
                let rim = foot_r + short * phi.sin() - r * phi.cos();
                assert!(rim > 0.0, "{tibia} at {deg} deg: rim at {rim} m");
            }
        }
    }
}

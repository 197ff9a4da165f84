//! The robot model: loading, forward kinematics, Jacobians, centre of mass and gravity.

mod common;

use approx::assert_relative_eq;
use common::{Lcg, random_configuration, shared_file};
use crawlgait_core::Error;
use crawlgait_core::kinematics::center_of_mass::{center_of_mass, center_of_mass_jacobian};
use crawlgait_core::kinematics::forward::{forward_kinematics, frame_placement};
use crawlgait_core::kinematics::jacobian::{frame_jacobian, point_jacobian};
use crawlgait_core::model::{RobotModel, Workspace, load_robot, nao};
use crawlgait_core::statics::gravity::{
    default_gravity, generalized_gravity_fixed, generalized_gravity_floating, potential_energy,
};
use nalgebra::{IsometryMatrix3, Point3, Rotation3, Translation3, Unit, Vector3};

fn placements(model: &RobotModel, base: &IsometryMatrix3<f64>, q: &[f64]) -> Workspace {
    let mut ws = Workspace::new(model);
    forward_kinematics(model, &mut ws, base, q);
    center_of_mass(model, &mut ws);
    ws
}

fn frame_position(model: &RobotModel, ws: &Workspace, name: &str) -> Vector3<f64> {
    frame_placement(model, ws, model.frame_id(name).unwrap())
        .translation
        .vector
}

#[test]
fn nao_mass_and_joints() {
    let model = nao();
    assert_relative_eq!(model.total_mass(), 5.3054, epsilon = 5e-5);
    // 26 moving joints (head 2, legs 12, arms 10, hands 2); RHipYawPitch mimics LHipYawPitch.
    assert_eq!(model.nq(), 26);
    assert_eq!(model.degrees_of_freedom(), 25);
    let r = model.joint_id("RHipYawPitch").unwrap();
    let l = model.joint_id("LHipYawPitch").unwrap();
    let mimic = model.joints()[r].mimic.expect("RHipYawPitch mimics");
    assert_eq!(mimic.leader, l);
    assert_relative_eq!(mimic.multiplier, 1.0);
    for joint in model.joints() {
        assert!(
            joint.parent_body < joint.child_body,
            "{} breaks the body order",
            joint.name
        );
    }
}

#[test]
fn nao_zero_pose_hand_computed_positions() {
    let model = nao();
    let ws = placements(
        &model,
        &IsometryMatrix3::identity(),
        &model.neutral_configuration(),
    );
    // Torso frame = world. Sums of the official joint origins:
    // l_sole: hip (0, 0.05, -0.085) + knee (0, 0, -0.1) + ankle (0, 0, -0.1029) + sole (0, 0, -0.04511).
    assert_relative_eq!(
        frame_position(&model, &ws, "l_sole"),
        Vector3::new(0.0, 0.05, -0.33301),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        frame_position(&model, &ws, "r_sole"),
        Vector3::new(0.0, -0.05, -0.33301),
        epsilon = 1e-12
    );
    // Left elbow joint: shoulder (0, 0.098, 0.1) + elbow-yaw origin (0.105, 0.015, 0).
    let elbow = ws.joint_origins[model.joint_id("LElbowYaw").unwrap()];
    assert_relative_eq!(
        elbow.coords,
        Vector3::new(0.105, 0.113, 0.1),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        frame_position(&model, &ws, "Head"),
        Vector3::new(0.0, 0.0, 0.1265),
        epsilon = 1e-12
    );
}

/// A base placement away from the identity, to catch frame mix-ups.
fn tilted_base() -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(0.3, -0.2, 0.15),
        Rotation3::from_euler_angles(0.3, -1.2, 0.5),
    )
}

#[test]
fn point_and_com_jacobians_match_finite_differences() {
    let model = nao();
    let mut rng = Lcg(7);
    let base = tilted_base();
    let frame = model.frame_id("l_wrist").unwrap();
    let body = model.frame(frame).body;
    let local = Point3::new(0.02, -0.01, 0.03);
    for _ in 0..5 {
        let q = random_configuration(&model, &mut rng);
        let ws = placements(&model, &base, &q);
        let point = frame_placement(&model, &ws, frame) * local;
        let jac = point_jacobian(&model, &ws, body, &point, true);
        let com_jac = center_of_mass_jacobian(&model, &ws);
        let h = 1e-6;
        for j in 0..model.nq() {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[j] += h;
            qm[j] -= h;
            let (mut wp, mut wm) = (
                placements(&model, &base, &qp),
                placements(&model, &base, &qm),
            );
            let d = ((frame_placement(&model, &wp, frame) * local)
                - (frame_placement(&model, &wm, frame) * local))
                / (2.0 * h);
            assert_relative_eq!(
                jac.fixed_view::<3, 1>(0, 6 + j).into_owned(),
                d,
                epsilon = 1e-8
            );
            let dc =
                (center_of_mass(&model, &mut wp) - center_of_mass(&model, &mut wm)) / (2.0 * h);
            assert_relative_eq!(
                com_jac.fixed_view::<3, 1>(0, 6 + j).into_owned(),
                dc,
                epsilon = 1e-8
            );
        }
        // Base columns: translate, and rotate about the base origin in the world frame.
        for k in 0..6 {
            let perturb = |s: f64| -> IsometryMatrix3<f64> {
                if k < 3 {
                    let mut t = Vector3::zeros();
                    t[k] = s;
                    Translation3::from(t) * base
                } else {
                    let mut axis = Vector3::zeros();
                    axis[k - 3] = 1.0;
                    let o = base.translation.vector;
                    Translation3::from(o)
                        * Rotation3::from_axis_angle(&Unit::new_normalize(axis), s)
                        * Translation3::from(-o)
                        * base
                }
            };
            let (mut wp, mut wm) = (
                placements(&model, &perturb(h), &q),
                placements(&model, &perturb(-h), &q),
            );
            let d = ((frame_placement(&model, &wp, frame) * local)
                - (frame_placement(&model, &wm, frame) * local))
                / (2.0 * h);
            assert_relative_eq!(jac.fixed_view::<3, 1>(0, k).into_owned(), d, epsilon = 1e-8);
            let dc =
                (center_of_mass(&model, &mut wp) - center_of_mass(&model, &mut wm)) / (2.0 * h);
            assert_relative_eq!(
                com_jac.fixed_view::<3, 1>(0, k).into_owned(),
                dc,
                epsilon = 1e-8
            );
        }
    }
}

#[test]
fn frame_jacobian_angular_rows_match_finite_differences() {
    let model = nao();
    let mut rng = Lcg(11);
    let frame = model.frame_id("r_sole").unwrap();
    let q = random_configuration(&model, &mut rng);
    let base = tilted_base();
    let ws = placements(&model, &base, &q);
    let jac = frame_jacobian(&model, &ws, frame, false);
    let r0 = *frame_placement(&model, &ws, frame).rotation.matrix();
    let h = 1e-6;
    for j in 0..model.nq() {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[j] += h;
        qm[j] -= h;
        let rp = *frame_placement(&model, &placements(&model, &base, &qp), frame)
            .rotation
            .matrix();
        let rm = *frame_placement(&model, &placements(&model, &base, &qm), frame)
            .rotation
            .matrix();
        // dR/dq R^T is the skew matrix of the angular velocity column.
        let w = (rp - rm) / (2.0 * h) * r0.transpose();
        let omega = Vector3::new(
            w[(2, 1)] - w[(1, 2)],
            w[(0, 2)] - w[(2, 0)],
            w[(1, 0)] - w[(0, 1)],
        ) / 2.0;
        assert_relative_eq!(
            jac.fixed_view::<3, 1>(3, j).into_owned(),
            omega,
            epsilon = 1e-8
        );
    }
}

/// Richardson-extrapolated central difference (error O(h^4)).
fn derivative(f: impl Fn(f64) -> f64) -> f64 {
    let h = 1e-3;
    let d1 = (f(h) - f(-h)) / (2.0 * h);
    let d2 = (f(h / 2.0) - f(-h / 2.0)) / h;
    (4.0 * d2 - d1) / 3.0
}

#[test]
fn gravity_torques_are_the_gradient_of_potential_energy() {
    let model = nao();
    let g = default_gravity();
    let mut rng = Lcg(3);
    let base = tilted_base();
    for _ in 0..5 {
        let q = random_configuration(&model, &mut rng);
        let ws = placements(&model, &base, &q);
        let mut tau = vec![0.0; model.nq()];
        generalized_gravity_fixed(&model, &ws, &g, &mut tau);
        let floating = generalized_gravity_floating(&model, &ws, &g);
        for j in 0..model.nq() {
            let numeric = derivative(|s| {
                let mut qs = q.clone();
                qs[j] += s;
                potential_energy(&model, &placements(&model, &base, &qs), &g)
            });
            assert!(
                (tau[j] - numeric).abs() < 1e-9,
                "{}: {} vs {}",
                model.joints()[j].name,
                tau[j],
                numeric
            );
            assert!((floating[6 + j] - tau[j]).abs() < 1e-15);
        }
        for k in 0..6 {
            let numeric = derivative(|s| {
                let o = base.translation.vector;
                let moved = if k < 3 {
                    let mut t = Vector3::zeros();
                    t[k] = s;
                    Translation3::from(t) * base
                } else {
                    let mut axis = Vector3::zeros();
                    axis[k - 3] = 1.0;
                    Translation3::from(o)
                        * Rotation3::from_axis_angle(&Unit::new_normalize(axis), s)
                        * Translation3::from(-o)
                        * base
                };
                potential_energy(&model, &placements(&model, &moved, &q), &g)
            });
            assert!(
                (floating[k] - numeric).abs() < 1e-9,
                "base {k}: {} vs {}",
                floating[k],
                numeric
            );
        }
    }
}

#[test]
fn embedded_nao_matches_the_official_urdf() {
    let Some(path) = shared_file("robots/nao/nao-h25-v50.urdf") else {
        return;
    };
    let official = load_robot(path.to_str().unwrap()).unwrap();
    let ours = nao();
    assert_relative_eq!(official.total_mass(), ours.total_mass(), epsilon = 1e-6);
    // Same moving joints except the official finger joints (which mimic LHand/RHand).
    let official_joints: Vec<_> = official
        .joints()
        .iter()
        .filter(|j| !j.name.contains("Finger") && !j.name.contains("Thumb"))
        .collect();
    assert_eq!(official_joints.len(), ours.nq());
    for oj in official_joints {
        let j = ours.joint_id(&oj.name).unwrap();
        let mj = &ours.joints()[j];
        assert_eq!(mj.kind, oj.kind, "{}", oj.name);
        assert_relative_eq!(mj.limits.lower, oj.limits.lower, epsilon = 1e-6);
        assert_relative_eq!(mj.limits.upper, oj.limits.upper, epsilon = 1e-6);
        assert_relative_eq!(mj.limits.effort, oj.limits.effort, epsilon = 1e-6);
        assert_relative_eq!(mj.limits.velocity, oj.limits.velocity, epsilon = 1e-6);
        assert_eq!(mj.mimic.is_some(), oj.mimic.is_some(), "{}", oj.name);
        // Masses of the bodies the joints move (the official hand bodies carry the fingers).
        let (mb, ob) = (
            &ours.bodies()[mj.child_body],
            &official.bodies()[oj.child_body],
        );
        let official_subtree: f64 = official
            .bodies()
            .iter()
            .enumerate()
            .filter(|(b, _)| {
                official
                    .supporting_joints(*b)
                    .contains(&official.joint_id(&oj.name).unwrap())
            })
            .map(|(_, b)| b.mass)
            .sum();
        let ours_subtree: f64 = ours
            .bodies()
            .iter()
            .enumerate()
            .filter(|(b, _)| ours.supporting_joints(*b).contains(&j))
            .map(|(_, b)| b.mass)
            .sum();
        // The official finger links hang off their own joints; ours are welded to the grippers.
        if !oj.name.ends_with("Hand") {
            assert_relative_eq!(ours_subtree, official_subtree, epsilon = 1e-6);
            assert_relative_eq!(mb.mass, ob.mass, epsilon = 1e-6);
        }
    }
    // Same forward kinematics of random poses for every official frame that is not a finger.
    let mut rng = Lcg(99);
    for _ in 0..20 {
        let q_ours = random_configuration(&ours, &mut rng);
        let mut q_official = official.neutral_configuration();
        for (j, joint) in ours.joints().iter().enumerate() {
            q_official[official.joint_id(&joint.name).unwrap()] = q_ours[j];
        }
        official.enforce_mimic(&mut q_official);
        let base = tilted_base();
        let (wo, wm) = (
            placements(&official, &base, &q_official),
            placements(&ours, &base, &q_ours),
        );
        for frame in official.frames() {
            if frame.name.contains("Finger") || frame.name.contains("Thumb") {
                continue;
            }
            let a = frame_position(&official, &wo, &frame.name);
            let b = frame_position(&ours, &wm, &frame.name);
            assert!((a - b).norm() < 1e-9, "{}: {a} vs {b}", frame.name);
        }
    }
}

proptest::proptest! {
    #[test]
    fn forward_kinematics_keeps_link_lengths(seed in 0u64..10_000) {
        let model = nao();
        let mut rng = Lcg(seed);
        let q = random_configuration(&model, &mut rng);
        let zero = placements(&model, &IsometryMatrix3::identity(), &model.neutral_configuration());
        let moved = placements(&model, &tilted_base(), &q);
        for joint in model.joints() {
            if let Some(parent_joint) = model.bodies()[joint.parent_body].parent_joint {
                let j = model.joint_id(&joint.name).unwrap();
                let d0 = (zero.joint_origins[j] - zero.joint_origins[parent_joint]).norm();
                let d1 = (moved.joint_origins[j] - moved.joint_origins[parent_joint]).norm();
                proptest::prop_assert!((d0 - d1).abs() < 1e-12);
            }
        }
        for placement in &moved.body_placements {
            let r = placement.rotation.matrix();
            proptest::prop_assert!((r * r.transpose() - nalgebra::Matrix3::identity()).norm() < 1e-12);
        }
        // The centre of mass is the mass-weighted mean of the body centres.
        let mut ws = moved.clone();
        let com = center_of_mass(&model, &mut ws);
        let weighted: Vector3<f64> = model.bodies().iter().zip(&ws.body_centers_of_mass).map(|(b, c)| b.mass * c.coords).sum();
        proptest::prop_assert!((com.coords - weighted / model.total_mass()).norm() < 1e-12);
    }
}

// ---- bad input ----

const TWO_LINKS: &str = r#"<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><mass value="MASS"/><inertia ixx="IXX" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j" type="revolute"><parent link="PARENT"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;

fn two_links(mass: &str, ixx: &str, parent: &str) -> String {
    TWO_LINKS
        .replace("MASS", mass)
        .replace("IXX", ixx)
        .replace("PARENT", parent)
}

fn error_of(text: &str) -> String {
    crawlgait_core::model::urdf::from_urdf_str(text, "test.urdf")
        .unwrap_err()
        .to_string()
}

#[test]
fn a_valid_two_link_robot_loads() {
    let model =
        crawlgait_core::model::urdf::from_urdf_str(&two_links("1", "0.01", "a"), "test.urdf")
            .unwrap();
    assert_eq!(model.nq(), 1);
    assert_relative_eq!(model.total_mass(), 2.0);
}

#[test]
fn malformed_xml_is_refused() {
    let e = error_of("<robot name='r'><link name='a'></robot>");
    assert!(e.contains("test.urdf") && e.contains("malformed"), "{e}");
}

#[test]
fn unknown_parent_link_is_named() {
    let e = error_of(&two_links("1", "0.01", "nowhere"));
    assert!(
        e.contains("joint 'j'") && e.contains("parent/link") && e.contains("nowhere"),
        "{e}"
    );
}

#[test]
fn negative_mass_is_refused() {
    let e = error_of(&two_links("-1", "0.01", "a"));
    assert!(
        e.contains("link 'b'") && e.contains("mass") && e.contains("-1"),
        "{e}"
    );
}

#[test]
fn nan_mass_is_refused() {
    let e = error_of(&two_links("nan", "0.01", "a"));
    assert!(
        e.contains("link 'b'") && e.contains("not a finite number"),
        "{e}"
    );
}

#[test]
fn an_indefinite_inertia_is_a_note_and_an_error_where_it_matters() {
    let model =
        crawlgait_core::model::urdf::from_urdf_str(&two_links("1", "-0.05", "a"), "test.urdf")
            .unwrap();
    let problems = model.inertia_problems().join("\n");
    assert!(
        problems.contains("link 'b'") && problems.contains("positive semi-definite"),
        "{problems}"
    );
    let e = model
        .require_valid_inertia("the physics simulation")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("test.urdf") && e.contains("link 'b'") && e.contains("--repair-inertia"),
        "{e}"
    );
}

#[test]
fn triangle_inequality_is_checked() {
    let model =
        crawlgait_core::model::urdf::from_urdf_str(&two_links("1", "0.05", "a"), "test.urdf")
            .unwrap();
    assert!(model.inertia_problems()[0].contains("triangle inequality"));
}

#[test]
fn two_roots_are_refused() {
    let text = two_links("1", "0.01", "a").replace("</robot>", "<link name='c'/></robot>");
    let e = error_of(&text);
    assert!(e.contains("exactly one root") && e.contains('c'), "{e}");
}

#[test]
fn a_cycle_is_refused() {
    let text = two_links("1", "0.01", "a").replace(
        "</robot>",
        r#"<joint name="k" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#,
    );
    let e = error_of(&text);
    assert!(e.contains("cycle"), "{e}");
}

#[test]
fn zero_axis_and_bad_limits_are_refused() {
    let e = error_of(&two_links("1", "0.01", "a").replace("0 1 0", "0 0 0"));
    assert!(e.contains("axis"), "{e}");
    let e = error_of(&two_links("1", "0.01", "a").replace("lower=\"-1\"", "lower=\"2\""));
    assert!(e.contains("lower"), "{e}");
}

#[test]
fn unknown_robot_and_missing_file() {
    let e = load_robot("robbie").unwrap_err();
    assert!(matches!(e, Error::Unknown { kind: "robot", .. }), "{e}");
    let e = load_robot("/no/such/robot.urdf").unwrap_err().to_string();
    assert!(e.contains("/no/such/robot.urdf"), "{e}");
}

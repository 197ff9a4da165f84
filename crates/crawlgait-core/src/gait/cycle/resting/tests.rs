//! Tests of the resting-pose search on the embedded Nao.

use super::*;
use crate::kinematics::crawl_pose::{collision_height_range, limit_excess};

/// The trunk is the chest frame's rigid component wherever on it that frame is: on the head
/// (joined to the torso by joints the crawl holds), the same bodies as on the torso, and no
/// body beyond a moving joint.
#[test]
fn the_trunk_is_the_same_wherever_the_chest_frame_is_on_it() {
    use crate::kinematics::crawl_model::ElbowDistance;
    use crate::kinematics::profile::{ProfileFrame, RobotProfile};
    let (model, _) = CrawlModel::nao().unwrap();
    let on_torso = trunk_bodies(&model);
    let mut profile = RobotProfile::nao();
    profile.frames.insert(
        "chest_on_head".into(),
        ProfileFrame {
            link: "Head".into(),
            xyz_m: [0.0; 3],
            radius_m: None,
        },
    );
    profile.contacts.chest = "chest_on_head".into();
    let (moved, _) =
        CrawlModel::new(crate::model::nao(), profile, ElbowDistance::Given(0.41)).unwrap();
    let robot = &moved.robot;
    let head = robot.frame(moved.frames.chest).body;
    assert_eq!(robot.bodies()[head].name, "Head");
    assert_ne!(head, model.robot.frame(model.frames.chest).body);
    assert_eq!(trunk_bodies(&moved), on_torso);
    let moving = moved.moving_joints();
    for (b, body) in robot.bodies().iter().enumerate() {
        let after_moving = body.parent_joint.is_some_and(|j| moving.contains(&j));
        assert!(!(after_moving && on_torso.contains(&b)), "{}", body.name);
    }
    assert!(on_torso.contains(&0), "the Nao's root, its torso");
}

fn edge_and_hip_supports(model: &CrawlModel) -> Vec<Vec<(usize, f64)>> {
    let robot = &model.robot;
    let edge = ["chest_bottom_left", "chest_bottom_right"]
        .iter()
        .map(|n| (robot.frame_id(n).unwrap(), 0.0))
        .collect();
    let hips = ["l_hip_contact", "r_hip_contact"]
        .iter()
        .map(|n| (robot.frame_id(n).unwrap(), 0.04))
        .collect();
    vec![edge, hips]
}

/// The trunk's height from the planar pose and the trunk's shapes is the one the whole
/// configuration gives, to rounding, where the pose solves and where it does not.
#[test]
fn the_trunk_height_from_the_trunk_alone_is_the_whole_configurations() {
    let (model, _) = CrawlModel::nao().unwrap();
    let trunk_bodies = trunk_bodies(&model);
    let shapes = trunk_shapes(&model, &trunk_bodies);
    assert!(
        shapes.as_ref().is_some_and(|s| s.len() >= 3),
        "the Nao's trunk is rigid with its root and has shapes"
    );
    let make = |trunk_shapes| Evaluator {
        model: &model,
        ws: model.workspace(),
        q: vec![0.0; model.robot.nq()],
        trunk_bodies: trunk_bodies.clone(),
        contact_bodies: contact_bodies(&model),
        supports: edge_and_hip_supports(&model),
        moving: model.moving_joints(),
        ranges_deg: scan_ranges_deg(&model),
        trunk_shapes,
    };
    let (mut fast, mut whole) = (make(shapes), make(None));
    let (mut solved, mut unsolved) = (0, 0);
    for t3 in (-30..=90).step_by(7) {
        for t4 in (-45..=40).step_by(6) {
            for a in (-88..=-40).step_by(8) {
                let p = [t3, t4, a].map(|v| deg_to_rad(f64::from(v)));
                let (f, w) = (fast.trunk_height(p), whole.trunk_height(p));
                assert_eq!(f.is_some(), w.is_some(), "{p:?}");
                if let (Some(f), Some(w)) = (f, w) {
                    assert!((f - w).abs() <= 1e-12, "{p:?}: {f} against {w}");
                    solved += 1;
                } else {
                    unsolved += 1;
                }
            }
        }
    }
    assert!(
        solved > 100 && unsolved > 10,
        "{solved} solved, {unsolved} not"
    );
}

/// The root finder of [`refine`] lands where a bisection of the same bracket to 1e-13 rad
/// does, on every crossing of a scan over theta4 at two alphas, with the trunk on the floor
/// or a picometre above it.
#[test]
fn refine_finds_the_bisections_crossing() {
    let (model, _) = CrawlModel::nao().unwrap();
    let trunk_bodies = trunk_bodies(&model);
    let mut eval = Evaluator {
        model: &model,
        ws: model.workspace(),
        q: vec![0.0; model.robot.nq()],
        trunk_shapes: trunk_shapes(&model, &trunk_bodies),
        trunk_bodies,
        contact_bodies: contact_bodies(&model),
        supports: edge_and_hip_supports(&model),
        moving: model.moving_joints(),
        ranges_deg: scan_ranges_deg(&model),
    };
    let mut crossings = 0;
    for alpha_deg in [-50.0, -80.0] {
        let alpha = deg_to_rad(alpha_deg);
        for i4 in 0..=34 {
            let theta4 = deg_to_rad(-45.0 + 2.5 * f64::from(i4));
            let mut previous: Option<(f64, f64)> = None;
            for i3 in 0..=48 {
                let theta3 = deg_to_rad(-30.0 + 2.5 * f64::from(i3));
                let Some(z) = eval.trunk_height([theta3, theta4, alpha]) else {
                    previous = None;
                    continue;
                };
                if let Some((t, z_t)) = previous.filter(|&(_, z_t)| (z_t > 0.0) != (z > 0.0)) {
                    let (mut a, mut b) = (t, theta3);
                    let positive_a = z_t > 0.0;
                    while (b - a).abs() >= 1e-13 {
                        let m = 0.5 * (a + b);
                        if (eval.trunk_height([m, theta4, alpha]).unwrap() > 0.0) == positive_a {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    let bisected = if positive_a { a } else { b };
                    // The root only; whether the pose is admissible is another matter.
                    let found = refine_root(&mut eval, theta4, alpha, (t, z_t), (theta3, z));
                    let found = found.expect("the bracket holds a crossing");
                    let z_found = eval.trunk_height([found, theta4, alpha]).unwrap();
                    assert!((found - bisected).abs() < 1e-9, "{found} vs {bisected}");
                    assert!(
                        (0.0..1e-9).contains(&z_found) || (found - bisected).abs() < 1e-12,
                        "{z_found}"
                    );
                    crossings += 1;
                }
                previous = Some((theta3, z));
            }
        }
    }
    assert!(crossings > 20, "{crossings} crossings");
}

/// A resting pose found on the embedded Nao: the trunk's lowest point and its support on the
/// floor, every joint within its limits, nothing else in the floor, the toes and forearms on
/// the floor (the closed chain).
#[test]
fn nao_resting_poses_rest_on_the_floor_within_the_limits() {
    let (model, _) = CrawlModel::nao().unwrap();
    let mut ws = model.workspace();
    let supports = edge_and_hip_supports(&model);
    for (alpha_deg, span_deg, choice) in [
        (-45.0, -10.0, RestingChoice::Rearmost),
        (-88.0, 30.0, RestingChoice::Foremost),
    ] {
        let pose = resting_pose(
            &model,
            &supports,
            &[0, 1],
            deg_to_rad(alpha_deg),
            deg_to_rad(span_deg),
            choice,
            f64::INFINITY,
        )
        .unwrap();
        let mut q = vec![0.0; model.robot.nq()];
        closed_chain_configuration(&model, &mut ws, pose.parameters, 0.0, &mut q).unwrap();
        let (low, _) = collision_height_range(&model.robot, &ws);
        assert!(low.abs() < 1e-9, "lowest point {low} m");
        for &(frame, radius) in &supports[pose.support] {
            let z = frame_placement(&model.robot, &ws, frame)
                .translation
                .vector
                .z
                - radius;
            assert!(z.abs() < EDGE_CONTACT_TOLERANCE_M, "support point at {z} m");
        }
        for (j, &value) in q.iter().enumerate() {
            assert!(limit_excess(&model.robot, j, value) <= LIMIT_TOLERANCE);
        }
        assert!(pose.clearance_m > 0.0 && pose.score >= MIN_SCORE);
        println!(
            "{choice:?}: alpha {:.1} deg, support {}, trunk contact x {:.4} m",
            rad_to_deg(pose.parameters[2]),
            pose.support,
            pose.contact_x_m
        );
    }
}

/// With no support set allowed that touches, there is no resting pose: a typed error.
#[test]
fn no_resting_pose_is_an_error() {
    let (model, _) = CrawlModel::nao().unwrap();
    let supports = edge_and_hip_supports(&model);
    let result = resting_pose(
        &model,
        &supports,
        &[],
        deg_to_rad(-60.0),
        deg_to_rad(2.0),
        RestingChoice::Foremost,
        f64::INFINITY,
    );
    let Err(Error::Solver { message, .. }) = result else {
        panic!("{result:?}");
    };
    // The message says why: here every candidate rests on a support not allowed (none is).
    let tail = message
        .split(" and ")
        .last()
        .unwrap_or_default()
        .to_string();
    let count: usize = tail
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(
        message.contains("poses with the trunk's lowest point on the floor")
            && tail.ends_with("rest on a support not allowed here")
            && count > 0,
        "{message}"
    );
}

/// The scan covers the knee's and hip's planar ranges from their limits, widened to the
/// scan's steps.
#[test]
fn the_scan_covers_the_knee_and_hip_ranges_of_the_limits() {
    let (model, _) = CrawlModel::nao().unwrap();
    let [(lo3, hi3), (lo4, hi4)] = scan_ranges_deg(&model);
    for (i, (lo, hi), step) in [
        (1, (lo3, hi3), SCAN_STEP_DEG),
        (2, (lo4, hi4), THETA4_STEP_DEG),
    ] {
        let (a, b) = crate::kinematics::feasibility::planar_range(&model, i);
        let (a, b) = (rad_to_deg(a), rad_to_deg(b));
        assert!(
            lo <= a && a < lo + step && hi >= b && b > hi - step,
            "{lo} {a} {hi} {b}"
        );
        assert!((lo / step).fract().abs() < 1e-12);
        assert!((hi / step).fract().abs() < 1e-12);
    }
}

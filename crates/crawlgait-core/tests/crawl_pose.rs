//! Full-body closed-chain crawl poses (`kinematics::crawl_pose`) checked in 3-D: over the seed's
//! whole Table 1 grid on the embedded Nao (contacts, flat forearms, mirror symmetry, spacing,
//! closure, floor, joint limits), against the planar chain and the thesis figures. Other arms and
//! bad input are in `crawl_pose_arms.rs`, the body against the floor in `crawl_pose_floor.rs`.
//!
//! Numbers are printed; see them with `cargo test -p crawlgait-core --test crawl_pose -- --nocapture`.

use std::collections::BTreeMap;

use approx::assert_abs_diff_eq;
use crawlgait_core::kinematics::arm::seed_arm_angles;
use crawlgait_core::kinematics::closed_chain::ClosedChain;
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_pose;
use crawlgait_core::kinematics::forward::{forward_kinematics, frame_placement};
use crawlgait_core::model::{RobotModel, Workspace};
use crawlgait_core::units::{deg_to_rad, rad_to_deg};
use nalgebra::{IsometryMatrix3, Matrix3, Vector3};

mod crawl_pose_support;
use crawl_pose_support::*;

/// The Nao's left/right joint pairs: (left id, right id, +1 for pitch joints that are equal,
/// -1 for roll and yaw joints that are opposite).
fn nao_joint_pairs(robot: &RobotModel) -> Vec<(usize, usize, f64)> {
    let mut pairs = Vec::new();
    for (l, joint) in robot.joints().iter().enumerate() {
        let Some(rest) = joint.name.strip_prefix('L') else {
            continue;
        };
        let r = robot
            .joint_id(&format!("R{rest}"))
            .expect("right joint exists");
        let sign = if rest.contains("Pitch") {
            1.0 // includes HipYawPitch (RHipYawPitch mimics it with gain 1)
        } else if rest.contains("Roll") || rest.contains("Yaw") {
            -1.0
        } else {
            1.0 // the hands
        };
        pairs.push((l, r, sign));
    }
    pairs
}

/// The mirror image name of a Nao frame (L/R, l_/r_ prefixes; left/right words inside), if any.
fn mirror_name(name: &str) -> Option<String> {
    let (prefix, rest) = if let Some(rest) = name.strip_prefix("l_") {
        ("r_", rest)
    } else if let Some(rest) = name.strip_prefix("r_") {
        ("l_", rest)
    } else if name.len() > 1 && name.starts_with('L') && name[1..].starts_with(char::is_uppercase) {
        ("R", &name[1..])
    } else if name.len() > 1 && name.starts_with('R') && name[1..].starts_with(char::is_uppercase) {
        ("L", &name[1..])
    } else {
        return None;
    };
    let swapped = rest
        .replace("Left", "\u{1}")
        .replace("Right", "Left")
        .replace('\u{1}', "Right")
        .replace("left", "\u{1}")
        .replace("right", "left")
        .replace('\u{1}', "right")
        .replace("FL", "\u{1}")
        .replace("FR", "FL")
        .replace('\u{1}', "FR")
        .replace("RL", "\u{1}")
        .replace("RR", "RL")
        .replace('\u{1}', "RR");
    Some(format!("{prefix}{swapped}"))
}

/// How far `right` is from the mirror image (y -> -y) of `left`: max of the position error (m)
/// and of the rotation matrix entries' error.
fn mirror_error(left: &IsometryMatrix3<f64>, right: &IsometryMatrix3<f64>) -> f64 {
    let m = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let position = (m * left.translation.vector - right.translation.vector).amax();
    let rotation = (m * left.rotation.matrix() * m - right.rotation.matrix()).amax();
    position.max(rotation)
}

/// Left frames (with a left mass body or a crawl contact) whose mirror frames mirror them in the
/// zero pose, as (left id, right id).
fn nao_frame_pairs(robot: &RobotModel) -> Vec<(usize, usize)> {
    let mut ws = Workspace::new(robot);
    forward_kinematics(
        robot,
        &mut ws,
        &IsometryMatrix3::identity(),
        &robot.neutral_configuration(),
    );
    let mut pairs = Vec::new();
    let mut not_mirrored = Vec::new();
    for (l, frame) in robot.frames().iter().enumerate() {
        if !(frame.name.starts_with('L') || frame.name.starts_with("l_")) {
            continue;
        }
        let Some(r) = mirror_name(&frame.name).and_then(|n| robot.frame_id(&n).ok()) else {
            continue;
        };
        let error = mirror_error(
            &frame_placement(robot, &ws, l),
            &frame_placement(robot, &ws, r),
        );
        if error < MIRROR_TOLERANCE {
            pairs.push((l, r));
        } else {
            not_mirrored.push(format!("{} ({error:.2e})", frame.name));
        }
    }
    if !not_mirrored.is_empty() {
        println!(
            "frames that do not mirror in the zero pose (left out of the mirror check): {}",
            not_mirrored.join(", ")
        );
    }
    let names: Vec<&str> = pairs
        .iter()
        .map(|&(l, _)| robot.frames()[l].name.as_str())
        .collect();
    for required in [
        "LShoulder",
        "LBicep",
        "LElbow",
        "LForeArm",
        "l_wrist",
        "LPelvis",
        "LHip",
        "LThigh",
        "LTibia",
        "LAnklePitch",
        "l_ankle",
        "l_sole",
        "l_toe",
        "l_toe_left",
        "l_toe_right",
        "l_elbow_contact",
        "l_wrist_contact",
        "l_knee_contact",
    ] {
        assert!(
            names.contains(&required),
            "{required} mirrors in the zero pose"
        );
    }
    pairs
}

/// Elbow roll beyond its limit at (theta3, theta4, alpha) (degrees)?
fn elbow_roll_violated(model: &CrawlModel, ws: &mut Workspace, degrees: [f64; 3]) -> bool {
    closed_chain_pose(model, ws, radians(degrees), TOE_X)
        .expect("pose solves")
        .limit_violations
        .iter()
        .any(|n| n == "LElbowRoll")
}

#[test]
fn nao_table1_grid_in_3d() {
    let model = nao_model();
    let robot = model.robot.clone();
    // The full grid takes a few seconds in the dev profile; every point is checked.
    let grid = table1_grid(1);
    assert_eq!(grid.len(), 9_975);
    let joint_pairs = nao_joint_pairs(&robot);
    assert_eq!(joint_pairs.len(), 12);
    let frame_pairs = nao_frame_pairs(&robot);
    let mut ws = model.workspace();
    let mut violation_counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut largest_alpha_elbow_roll_violated = f64::NEG_INFINITY;
    let mut worst = [0.0f64; 4]; // contact z, forearm angle, mirror, lowest point below 0
    let mut in_floor = 0;
    for degrees in &grid {
        let label = format!("(theta3, theta4, alpha) = {degrees:?} deg");
        let pose = closed_chain_pose(&model, &mut ws, radians(*degrees), TOE_X)
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        assert_contacts(&model, &ws, &pose, &label);
        for c in &pose.contacts {
            worst[0] = worst[0].max(c.world.z.abs());
        }
        for angle in forearm_angles_deg(&model, &ws) {
            worst[1] = worst[1].max(angle);
        }
        for &(l, r, sign) in &joint_pairs {
            let error = (pose.q[r] - sign * pose.q[l]).abs();
            worst[2] = worst[2].max(error);
            assert!(
                error < MIRROR_TOLERANCE,
                "{label}: {} = {} and {} = {} do not mirror",
                robot.joints()[l].name,
                pose.q[l],
                robot.joints()[r].name,
                pose.q[r]
            );
        }
        for &(l, r) in &frame_pairs {
            let error = mirror_error(
                &frame_placement(&robot, &ws, l),
                &frame_placement(&robot, &ws, r),
            );
            worst[2] = worst[2].max(error);
            assert!(
                error < MIRROR_TOLERANCE,
                "{label}: frames {} and {} do not mirror ({error:e})",
                robot.frames()[l].name,
                robot.frames()[r].name
            );
        }
        worst[3] = worst[3].max(-pose.lowest_point);
        if pose.lowest_point < -CONTACT_TOLERANCE {
            // See `crawl_pose_floor.rs`.
            in_floor += 1;
        }
        for name in &pose.limit_violations {
            *violation_counts.entry(name.clone()).or_default() += 1;
        }
        if pose.limit_violations.iter().any(|n| n == "LElbowRoll") {
            largest_alpha_elbow_roll_violated = largest_alpha_elbow_roll_violated.max(degrees[2]);
        }
        if degrees[2] <= -90.0 {
            assert!(
                pose.limit_violations.iter().any(|n| n == "LElbowRoll"),
                "{label}: LElbowRoll = {} deg is beyond its -88.5 deg limit",
                rad_to_deg(joint_value(&model, &pose, "LElbowRoll"))
            );
        }
    }
    println!(
        "Nao Table 1 grid ({} poses): worst |contact z| {:.2e} m, worst forearm angle {:.2e} deg, \
         worst mirror error {:.2e}, deepest collision point {:.2e} m below the floor",
        grid.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3]
    );
    println!(
        "poses with a collision shape more than 1e-6 m below the floor: {in_floor} of {}",
        grid.len()
    );
    println!("poses violating each joint's limits: {violation_counts:?}");
    println!(
        "largest grid alpha with LElbowRoll beyond its limit: {largest_alpha_elbow_roll_violated} deg"
    );
    assert!(violation_counts.get("LElbowRoll").copied().unwrap_or(0) > 0);
    assert_eq!(
        violation_counts.get("LElbowRoll"),
        violation_counts.get("RElbowRoll"),
        "both elbows are violated at the same poses"
    );

    // Bisection on alpha at the grid centre for the onset of the ElbowRoll violation.
    let (theta3, theta4) = (20.0, -7.5);
    let (mut violated, mut inside) = (-90.0, -30.0);
    assert!(elbow_roll_violated(
        &model,
        &mut ws,
        [theta3, theta4, violated]
    ));
    assert!(!elbow_roll_violated(
        &model,
        &mut ws,
        [theta3, theta4, inside]
    ));
    while inside - violated > 1e-9 {
        let middle = 0.5 * (violated + inside);
        if elbow_roll_violated(&model, &mut ws, [theta3, theta4, middle]) {
            violated = middle;
        } else {
            inside = middle;
        }
    }
    let at_limit = closed_chain_pose(&model, &mut ws, radians([theta3, theta4, inside]), TOE_X)
        .expect("pose solves");
    let limit = robot.joints()[robot.joint_id("LElbowRoll").expect("joint")].limits;
    println!(
        "LElbowRoll reaches its limit {:.4} deg at alpha = {inside:.6} deg (theta3 {theta3}, theta4 \
         {theta4} deg); there LElbowRoll = {:.6} deg",
        rad_to_deg(limit.lower),
        rad_to_deg(joint_value(&model, &at_limit, "LElbowRoll"))
    );
    assert!(inside < -30.0 && inside > -90.0);
    assert_abs_diff_eq!(
        joint_value(&model, &at_limit, "LElbowRoll"),
        limit.lower,
        epsilon = 1e-6
    );
}

#[test]
fn nao_poses_agree_with_the_planar_chain() {
    let model = nao_model();
    let robot = model.robot.clone();
    let mut ws = model.workspace();
    let planar_joints = &model.profile.planar;
    // Planar point index of each planar joint: ankle 1, knee 2, hip 3, shoulder 4.
    let joints = [
        (&planar_joints.ankle, 1),
        (&planar_joints.knee, 2),
        (&planar_joints.hip, 3),
        (&planar_joints.shoulder, 4),
    ];
    let grid = table1_grid(2);
    let mut worst = 0.0f64;
    for degrees in &grid {
        let label = format!("{degrees:?} deg");
        let pose = closed_chain_pose(&model, &mut ws, radians(*degrees), TOE_X)
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        let points = pose.planar.points;
        assert!(
            (pose.hip_height - points[3][1]).abs() < PLANAR_TOLERANCE,
            "{label}: hip height"
        );
        for (joint, index) in joints {
            for name in [&joint.left, &joint.right] {
                let origin = ws.joint_origins[robot.joint_id(name).expect("joint")];
                let error = (origin.x - (points[index][0] + TOE_X))
                    .abs()
                    .max((origin.z - points[index][1]).abs());
                worst = worst.max(error);
                assert!(
                    error < PLANAR_TOLERANCE,
                    "{label}: {name} is {error:e} m off the planar point"
                );
            }
        }
        let contacts = &model.profile.contacts;
        for (name, index) in [
            (&contacts.toe_center.left, 0),
            (&contacts.forearms.left[0], 5),
        ] {
            let p = frame_position(&robot, &ws, name);
            let error = (p.x - (points[index][0] + TOE_X))
                .abs()
                .max((p.z - points[index][1]).abs());
            worst = worst.max(error);
            assert!(
                error < PLANAR_TOLERANCE,
                "{label}: {name} is {error:e} m off the planar point"
            );
        }
        let (toe, elbow) = (points[0][0] + TOE_X, points[5][0] + TOE_X);
        let com = pose.center_of_mass.x;
        assert!(
            toe < com && com < elbow,
            "{label}: centre of mass x = {com} m is not between the toes ({toe}) and elbows ({elbow})"
        );
    }
    println!(
        "{} poses: 3-D joint origins within {worst:.2e} m of the planar points",
        grid.len()
    );
}

#[test]
fn nao_link_lengths_against_the_thesis_code() {
    let model = nao_model();
    let g = &model.geometry;
    // The original thesis code's figures (mm); see robots/README.md [T], [L].
    let thesis_mm = [45.19f64.hypot(93.5), 102.9, 100.0, 188.5, 89.75];
    let names = [
        "foot",
        "tibia",
        "thigh",
        "hip-shoulder",
        "projected humerus",
    ];
    for i in 0..5 {
        println!(
            "{:>17}: model {:9.4} mm, thesis code {:9.4} mm, model - thesis {:+8.4} mm",
            names[i],
            1e3 * g.lengths[i],
            thesis_mm[i],
            1e3 * g.lengths[i] - thesis_mm[i]
        );
    }
    // Tibia and thigh are the official TibiaLength and ThighLength.
    assert_abs_diff_eq!(g.lengths[1], 0.1029, epsilon = 1e-9);
    assert_abs_diff_eq!(g.lengths[2], 0.100, epsilon = 1e-9);
    // The foot uses the URDF's 45.11 mm sole depth ([U]) instead of 45.19 mm: 0.03 mm shorter.
    assert_abs_diff_eq!(g.lengths[0], 0.04511f64.hypot(0.0935), epsilon = 1e-9);
    assert!((1e3 * g.lengths[0] - thesis_mm[0]).abs() < 0.1);
    // Hip to shoulder in the sagittal plane: HipOffsetZ 85 + ShoulderOffsetZ 100 mm.
    assert_abs_diff_eq!(g.lengths[3], 0.185, epsilon = 1e-9);
    // The projected humerus: the 3-D shoulder-to-elbow distance sqrt(105^2 + 15^2) mm under the
    // lateral offset d = d_f / 2 - 98 mm.
    let d = 0.5 * model.profile.arm.forearm_spacing_m - 0.098;
    assert_abs_diff_eq!(g.lateral_offset, d, epsilon = 1e-12);
    assert_abs_diff_eq!(g.humerus_length, 0.105f64.hypot(0.015), epsilon = 1e-12);
    assert_abs_diff_eq!(
        g.lengths[4],
        (0.105f64.powi(2) + 0.015f64.powi(2) - d * d).sqrt(),
        epsilon = 1e-9
    );
}

#[test]
fn nao_arm_against_the_seed_formulas() {
    let model = nao_model();
    let mut ws = model.workspace();
    let d = model.geometry.lateral_offset;
    let mut worst = [0.0f64; 3];
    for k in 0..=24 {
        let alpha_deg = -30.0 - 2.5 * k as f64;
        let pose = closed_chain_pose(&model, &mut ws, radians([20.0, -7.5, alpha_deg]), TOE_X)
            .expect("pose solves");
        let seed = seed_arm_angles(deg_to_rad(alpha_deg), 0.105, d).expect("seed formulas");
        let arm = [
            joint_value(&model, &pose, "LShoulderRoll").abs(),
            joint_value(&model, &pose, "LElbowYaw").abs(),
            joint_value(&model, &pose, "LElbowRoll").abs(),
        ];
        let seed = [seed.shoulder_roll, seed.elbow_yaw, seed.elbow_roll];
        let differences: Vec<f64> = (0..3).map(|i| rad_to_deg(arm[i] - seed[i])).collect();
        for i in 0..3 {
            worst[i] = worst[i].max(differences[i].abs());
        }
        if k % 6 == 0 {
            println!(
                "alpha {alpha_deg:6.1} deg: closed form |roll, yaw, elbow roll| = {:.3?} deg, \
                 seed {:.3?} deg, difference {:+.3?} deg",
                arm.map(rad_to_deg),
                seed.map(rad_to_deg),
                differences
            );
        }
        // Hand-solved: the shoulder roll that puts the elbow (105, 15) mm out from the roll axis
        // at the lateral offset d.
        let exact = (d / 0.105f64.hypot(0.015)).asin() - 0.015f64.atan2(0.105);
        assert_abs_diff_eq!(arm[0], exact, epsilon = 1e-9);
    }
    println!(
        "largest |closed form - seed| over alpha -30..-90 deg: shoulder roll {:.3} deg, elbow yaw \
         {:.3} deg, elbow roll {:.3} deg",
        worst[0], worst[1], worst[2]
    );
    // The seed ignores the 15 mm elbow offset: the shoulder roll differs by about atan(15/105).
    assert!(worst[0] > 5.0 && worst[0] < 12.0, "{worst:?}");
    // Elbow yaw: the seed's yaw axis is the shoulder-to-elbow line, the Nao's the upper arm's x
    // axis (8.1 deg apart); at shallow alpha the forearm is near that axis and the yaw is
    // sensitive to it (44 deg apart at alpha = -30 deg, equal at -90 deg). Elbow roll: within 3.2 deg.
    assert!(worst[1] < 50.0 && worst[2] < 5.0, "{worst:?}");

    // With the seed's l_h = 0.105 m the projected humerus is sqrt(0.105^2 - d^2), shorter than the
    // model's l5: a chain planned with it puts the real elbow (and the flat forearm, hence the
    // wrist) |sin(alpha)| * (l5 - l5_seed) below the floor.
    let l5_seed = (0.105f64.powi(2) - d * d).sqrt();
    let l5 = model.geometry.lengths[4];
    let mut seeded = model.clone();
    seeded.geometry.lengths[4] = l5_seed;
    seeded.chain = ClosedChain::new(
        seeded.geometry.lengths,
        model.chain.elbow_distance,
        model.chain.elbow_height,
    )
    .expect("chain");
    let wrist = &model.profile.contacts.forearms.left[1];
    println!(
        "projected humerus: model l5 {:.4} mm, seed {:.4} mm",
        1e3 * l5,
        1e3 * l5_seed
    );
    for alpha_deg in [-30.0, -60.0, -90.0] {
        let pose = closed_chain_pose(&seeded, &mut ws, radians([20.0, -7.5, alpha_deg]), TOE_X)
            .expect("pose solves");
        let error = frame_position(&seeded.robot, &ws, wrist).z - model.geometry.elbow_height;
        let predicted = (l5 - l5_seed) * deg_to_rad(alpha_deg).sin();
        println!(
            "alpha {alpha_deg} deg with l_h = 0.105 m: wrist {:.4} mm off its height above the floor \
             (predicted {:.4} mm), forearm contact at z = {:.4} mm",
            1e3 * error,
            1e3 * predicted,
            1e3 * pose
                .contacts
                .iter()
                .find(|c| &c.name == wrist)
                .expect("wrist contact")
                .world
                .z
        );
        assert_abs_diff_eq!(error, predicted, epsilon = 1e-9);
        assert!(
            error < -3e-4 && error > -2e-3,
            "about a millimetre below: {error}"
        );
    }
}

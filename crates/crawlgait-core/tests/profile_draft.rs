//! Profiles drafted from the robot model alone (`kinematics::profile_draft`): on the embedded
//! Nao and the test humanoid the draft finds the joints of their hand-written profiles and
//! contact points where the Nao's are, the crawl model accepts it and poses with it; a robot
//! without legs is an error naming what is missing; example-robot-data's humanoids (when
//! `CRAWLGAIT_EXAMPLE_ROBOT_DATA` names its share folder) get their legs found, and what the
//! crawl model says of each draft is printed
//! (`cargo test -p crawlgait-core --test profile_draft -- --nocapture`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crawlgait_core::Error;
use crawlgait_core::kinematics::crawl_model::{CrawlModel, ElbowDistance};
use crawlgait_core::kinematics::crawl_pose::closed_chain_pose;
use crawlgait_core::kinematics::forward::{frame_placement, zero_pose};
use crawlgait_core::kinematics::profile::RobotProfile;
use crawlgait_core::kinematics::profile_draft::{ProfileDraft, draft_profile};
use crawlgait_core::model::mesh::UpAxisHandling;
use crawlgait_core::model::urdf::{
    UrdfOptions, from_urdf_file, from_urdf_file_with, from_urdf_str,
};
use crawlgait_core::model::{RobotModel, Workspace, nao};
use nalgebra::Vector3;

fn data_file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn draft(robot: &RobotModel) -> ProfileDraft {
    let draft = draft_profile(robot).unwrap_or_else(|e| panic!("draft of {}: {e}", robot.name()));
    for finding in &draft.findings {
        println!("{}: {finding}", robot.name());
    }
    draft
}

/// The zero-pose world positions of named frames of `profile` on `robot`.
fn positions(
    robot: &Arc<RobotModel>,
    profile: &RobotProfile,
    names: &[&String],
) -> Vec<Vector3<f64>> {
    let robot = profile
        .complete_model(robot)
        .expect("profile completes the robot");
    let ws = zero_pose(&robot);
    names
        .iter()
        .map(|n| {
            let id = robot.frame_id(n).expect("frame exists");
            frame_placement(&robot, &ws, id).translation.vector
        })
        .collect()
}

/// Each pair of frame names (of `profiles[0]`, of `profiles[1]`) lies within `tolerance` (m) in
/// the zero pose.
fn assert_same_places(
    robot: &Arc<RobotModel>,
    profiles: [&RobotProfile; 2],
    pairs: &[(&String, &String)],
    tolerance: f64,
) {
    let first = positions(
        robot,
        profiles[0],
        &pairs.iter().map(|p| p.0).collect::<Vec<_>>(),
    );
    let second = positions(
        robot,
        profiles[1],
        &pairs.iter().map(|p| p.1).collect::<Vec<_>>(),
    );
    for ((a, b), (name, other)) in first.iter().zip(&second).zip(pairs) {
        let gap = (a - b).norm();
        println!("{name} vs {other}: {:.2} mm", gap * 1e3);
        assert!(
            gap < tolerance,
            "{name} is {:.3} mm from {other}",
            gap * 1e3
        );
    }
}

/// Frames of the same role, drafted and hand-written, as (drafted, hand-written) name pairs.
fn same_role<'a>(a: &'a RobotProfile, b: &'a RobotProfile) -> Vec<(&'a String, &'a String)> {
    let (c, d) = (&a.contacts, &b.contacts);
    let mut pairs = vec![
        (&c.toe_center.left, &d.toe_center.left),
        (&c.toe_center.right, &d.toe_center.right),
        (&c.knees.left, &d.knees.left),
        (&c.knees.right, &d.knees.right),
    ];
    for (x, y) in [
        (&c.toes.left, &d.toes.left),
        (&c.toes.right, &d.toes.right),
        (&c.forearms.left, &d.forearms.left),
        (&c.forearms.right, &d.forearms.right),
    ] {
        assert_eq!(x.len(), y.len());
        pairs.extend(x.iter().zip(y));
    }
    pairs
}

/// The seed's Table 1 grid centre (theta3 20, theta4 -7.5, alpha -60 deg) solves with every
/// toe and forearm contact on the floor.
fn assert_grid_centre_pose_on_floor(model: &CrawlModel) {
    let pose = closed_chain_pose(
        model,
        &mut Workspace::new(&model.robot),
        [
            20f64.to_radians(),
            (-7.5f64).to_radians(),
            (-60f64).to_radians(),
        ],
        0.0,
    )
    .expect("the grid centre's pose solves");
    for contact in &pose.contacts {
        assert!(
            contact.world.z.abs() < 1e-6,
            "{}: {}",
            contact.name,
            contact.world.z
        );
    }
}

#[test]
fn the_nao_draft_has_the_nao_profiles_joints_and_points_and_poses() {
    let robot = nao();
    let d = draft(&robot);
    let reference = RobotProfile::nao();
    assert_eq!(d.profile.planar, reference.planar);
    assert_eq!(d.profile.arm.left, reference.arm.left);
    assert_eq!(d.profile.arm.right, reference.arm.right);
    assert_eq!(d.profile.arm.method, reference.arm.method);
    assert!((d.profile.arm.forearm_spacing_m - 0.26).abs() < 1e-9);
    assert!(
        (d.profile.contacts.forearm_radius_m - reference.contacts.forearm_radius_m).abs() < 1e-6
    );
    assert_eq!(d.profile.fixed_joints_deg, reference.fixed_joints_deg);
    // Toe, knee and forearm points within 1 mm of the Nao's frames of the same role.
    assert_same_places(
        &robot,
        [&d.profile, &reference],
        &same_role(&d.profile, &reference),
        1e-3,
    );
    // The trunk's points and spheres where the Nao's are.
    let c = &d.profile.contacts;
    let r = &reference.contacts;
    let mut names: Vec<&String> = vec![&c.chest];
    names.extend(&c.trunk_edge);
    names.extend(&c.trunk_spheres);
    let mut reference_names: Vec<&String> = vec![&r.chest];
    reference_names.extend(&r.trunk_edge);
    reference_names.extend(&r.trunk_spheres);
    assert_eq!(names.len(), reference_names.len());
    for (a, b) in positions(&robot, &d.profile, &names).iter().zip(positions(
        &robot,
        &reference,
        &reference_names,
    )) {
        assert!((a - b).norm() < 1e-6, "{a:?} vs {b:?}");
    }
    // The crawl model takes it, and the grid centre's pose closes on the floor.
    let (model, _) = CrawlModel::new(robot, d.profile.clone(), ElbowDistance::Given(0.41))
        .expect("the crawl model accepts the Nao's draft");
    assert_grid_centre_pose_on_floor(&model);
    // The TOML reads back as the same profile.
    let text = d.to_toml(model.robot.source()).expect("TOML");
    assert!(text.starts_with("# A DRAFT robot profile"), "{text}");
    let back = RobotProfile::from_toml_str(&text, "draft.toml").expect("the TOML parses");
    assert_eq!(back, d.profile);
}

#[test]
fn the_test_humanoid_draft_has_its_profiles_joints_and_is_accepted() {
    let robot = Arc::new(from_urdf_file(&data_file("test_humanoid.urdf")).expect("URDF"));
    let reference = RobotProfile::from_file(&data_file("test_humanoid.toml")).expect("profile");
    let d = draft(&robot);
    assert_eq!(d.profile.planar, reference.planar);
    assert_eq!(d.profile.arm.left, reference.arm.left);
    assert_eq!(d.profile.arm.right, reference.arm.right);
    assert_eq!(d.profile.arm.method, reference.arm.method);
    assert!((d.profile.contacts.forearm_radius_m - 0.03).abs() < 1e-6);
    // Its hand-written contact frames are where the draft puts its points, but for the toes'
    // width (the draft keeps them inside the foot's front corners).
    let pairs: Vec<_> = same_role(&d.profile, &reference)
        .into_iter()
        .filter(|(a, _)| !(a.contains("toe_left") || a.contains("toe_right")))
        .collect();
    assert_same_places(&robot, [&d.profile, &reference], &pairs, 1e-6);
    let (model, _) = CrawlModel::new(robot, d.profile, ElbowDistance::Given(0.6))
        .expect("the crawl model accepts the test humanoid's draft");
    assert_grid_centre_pose_on_floor(&model);
}

/// Two links hanging from `base` at lateral offset `y`, turning about `axis`.
fn chain(prefix: &str, y: f64, axis: &str) -> String {
    let link = |name: &str| {
        format!(
            r#"<link name="{prefix}{name}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial><collision><geometry><box size="0.05 0.05 0.2"/></geometry></collision></link>"#
        )
    };
    let joint = |name: &str, parent: &str, child: &str, xyz: &str| {
        format!(
            r#"<joint name="{prefix}{name}" type="revolute"><parent link="{parent}"/><child link="{prefix}{child}"/><origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
        )
    };
    [
        link("upper"),
        link("lower"),
        joint("shoulder", "base", "upper", &format!("0 {y} 0")),
        joint("elbow", &format!("{prefix}upper"), "lower", "0 0 -0.2"),
    ]
    .join("\n")
}

fn robot_of(name: &str, chains: &[String]) -> RobotModel {
    let urdf = format!(
        r#"<?xml version="1.0"?><robot name="{name}"><link name="base"/>{}</robot>"#,
        chains.join("\n")
    );
    from_urdf_str(&urdf, &format!("{name}.urdf")).expect("URDF")
}

#[test]
fn a_robot_without_legs_is_an_error_naming_what_is_missing() {
    let arm = robot_of("two_link_arm", &[chain("", 0.0, "0 1 0")]);
    let e = draft_profile(&arm).expect_err("no legs");
    assert!(matches!(e, Error::ProfileDraft { .. }), "{e:?}");
    let message = e.to_string();
    for needle in ["two_link_arm", "no two feet", "lower"] {
        assert!(
            message.contains(needle),
            "{needle:?} missing from: {message}"
        );
    }
    // Two legs without pitch joints: the message names the leg's joints.
    let rolling = robot_of(
        "rolling_legs",
        &[chain("l_", 0.1, "1 0 0"), chain("r_", -0.1, "1 0 0")],
    );
    let message = draft_profile(&rolling)
        .expect_err("no pitch joints")
        .to_string();
    for needle in [
        "0 pitch joints",
        "l_shoulder about",
        "l_elbow about",
        "hip, knee and ankle",
    ] {
        assert!(
            message.contains(needle),
            "{needle:?} missing from: {message}"
        );
    }
}

/// example-robot-data's humanoids: (file under `robots/`, COLLADA up axis, left leg's hip, knee
/// and ankle).
const EXAMPLE_ROBOTS: [(&str, UpAxisHandling, [&str; 3]); 4] = [
    (
        "talos_data/robots/talos_reduced.urdf",
        UpAxisHandling::Ignore,
        ["leg_left_3_joint", "leg_left_4_joint", "leg_left_5_joint"],
    ),
    (
        "romeo_description/urdf/romeo.urdf",
        UpAxisHandling::Ignore,
        ["LHipPitch", "LKneePitch", "LAnklePitch"],
    ),
    (
        "icub_description/robots/icub.urdf",
        UpAxisHandling::ConvertToZUp,
        ["l_hip_pitch", "l_knee", "l_ankle_pitch"],
    ),
    (
        "g1_description/urdf/g1_29dof_rev_1_0.urdf",
        UpAxisHandling::Ignore,
        [
            "left_hip_pitch_joint",
            "left_knee_joint",
            "left_ankle_pitch_joint",
        ],
    ),
];

#[test]
fn example_robot_data_humanoids_get_their_legs_found() {
    let Ok(share) = std::env::var("CRAWLGAIT_EXAMPLE_ROBOT_DATA") else {
        eprintln!(
            "note: CRAWLGAIT_EXAMPLE_ROBOT_DATA is not set (example-robot-data's share folder); \
             skipping the drafts of Talos, Romeo, iCub and G1"
        );
        return;
    };
    for (file, up_axis, [hip, knee, ankle]) in EXAMPLE_ROBOTS {
        let path = Path::new(&share).join("robots").join(file);
        let options = UrdfOptions {
            collada_up_axis: up_axis,
            ..UrdfOptions::default()
        };
        let robot = Arc::new(from_urdf_file_with(&path, options).unwrap_or_else(|e| panic!("{e}")));
        let d = draft(&robot);
        let p = &d.profile.planar;
        assert_eq!(
            [&p.hip.left, &p.knee.left, &p.ankle.left],
            [hip, knee, ankle],
            "{file}"
        );
        let right = |s: &str| {
            s.replacen("left", "right", 1)
                .replacen("LHip", "RHip", 1)
                .replacen("LKnee", "RKnee", 1)
                .replacen("LAnkle", "RAnkle", 1)
                .replacen("l_", "r_", 1)
        };
        assert_eq!(
            [
                p.hip.right.clone(),
                p.knee.right.clone(),
                p.ankle.right.clone()
            ],
            [right(hip), right(knee), right(ankle)],
            "{file}"
        );
        let text = d.to_toml(robot.source()).expect("TOML");
        assert_eq!(
            RobotProfile::from_toml_str(&text, file).expect("the TOML parses"),
            d.profile
        );
        match CrawlModel::new(robot, d.profile, ElbowDistance::Given(0.6)) {
            Ok(_) => println!("{file}: the crawl model accepts the draft"),
            Err(e) => println!("{file}: the crawl model refuses the draft: {e}"),
        }
    }
}

/// The Unitree G1 of example-robot-data (with `CRAWLGAIT_EXAMPLE_ROBOT_DATA`): its shoulder roll
/// axis is 1.4 cm off the pitch axis and its elbow point 1.6 cm off the elbow yaw axis, so the
/// projected humerus length derived from the zero pose (0.190 m) is not what its arm reaches with
/// the forearm flat (0.189-0.208 m over alpha); the drafted profile now poses it with both
/// forearms flat on the floor at the elbow points (every pose whose chain closed had "no arm
/// solution" before).
#[test]
fn the_g1_lays_its_forearms_flat_with_its_drafted_profile() {
    let Ok(share) = std::env::var("CRAWLGAIT_EXAMPLE_ROBOT_DATA") else {
        eprintln!("note: CRAWLGAIT_EXAMPLE_ROBOT_DATA is not set; skipping the G1's arms");
        return;
    };
    let path = Path::new(&share).join("robots/g1_description/urdf/g1_29dof_rev_1_0.urdf");
    let robot = Arc::new(from_urdf_file(&path).unwrap_or_else(|e| panic!("{e}")));
    let profile = draft(&robot).profile;
    let d_e = 0.8;
    let (model, _) =
        CrawlModel::new(robot, profile, ElbowDistance::Given(d_e)).expect("crawl model");
    let mut ws = model.workspace();
    let angles = [30.0_f64, -80.0, -130.0].map(f64::to_radians);
    let pose = closed_chain_pose(&model, &mut ws, angles, 0.0).expect("the arms solve");
    assert!(
        pose.limit_violations.is_empty(),
        "{:?}",
        pose.limit_violations
    );
    let tolerance = [1e-8, 1e-8 + 2.0 * model.geometry.arm_mirror_gap];
    for side in 0..2 {
        let frames = &model.frames.forearms[side];
        let at = |f: usize| frame_placement(&model.robot, &ws, f).translation.vector;
        let elbow = at(frames[0]);
        let y = [0.5, -0.5][side] * model.profile.arm.forearm_spacing_m;
        let gap = (elbow - Vector3::new(d_e, y, model.geometry.elbow_height)).norm();
        assert!(
            gap < tolerance[side],
            "side {side}: elbow {elbow:?} off by {gap:e}"
        );
        let forearm = (at(frames[1]) - elbow).normalize();
        assert!(forearm.x > 1.0 - 1e-9, "side {side}: forearm {forearm:?}");
    }
    let p = pose.planar.points;
    let l5 = (p[5][0] - p[4][0]).hypot(p[5][1] - p[4][1]);
    println!(
        "G1 at (30, -80, -130) deg: projected humerus {l5:.5} m, derived {:.5} m",
        model.geometry.lengths[4]
    );
    assert!((l5 - model.geometry.lengths[4]).abs() > 1e-3, "{l5}");
}

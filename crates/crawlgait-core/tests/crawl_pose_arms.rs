//! Full-body closed-chain crawl poses on other arms and with bad input: a made-up humanoid with a
//! differently built arm (numerical arm), the Nao with the numerical arm against the closed form,
//! and typed errors for bad input.
//!
//! Numbers are printed; see them with
//! `cargo test -p crawlgait-core --test crawl_pose_arms -- --nocapture`.

use std::path::PathBuf;
use std::sync::Arc;

use crawlgait_core::Error;
use crawlgait_core::kinematics::crawl_model::{CrawlModel, ElbowDistance};
use crawlgait_core::kinematics::crawl_pose::closed_chain_pose;
use crawlgait_core::kinematics::forward::frame_placement;
use crawlgait_core::kinematics::profile::{NAO_PROFILE, RobotProfile};
use crawlgait_core::model::{RobotModel, nao, urdf::from_urdf_file};
use crawlgait_core::units::deg_to_rad;

mod crawl_pose_support;
use crawl_pose_support::*;

fn data_file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A grid over which the test humanoid's chain closes for one elbow distance (degrees).
#[allow(clippy::type_complexity)]
const HUMANOID_GRID: ((f64, f64, f64), (f64, f64, f64), (f64, f64, f64)) =
    ((-5.0, 45.0, 5.0), (-30.0, 15.0, 5.0), (-90.0, -30.0, 5.0));

fn humanoid() -> (Arc<RobotModel>, String) {
    let robot = from_urdf_file(&data_file("test_humanoid.urdf")).expect("test humanoid URDF");
    let text = std::fs::read_to_string(data_file("test_humanoid.toml")).expect("profile");
    (Arc::new(robot), text)
}

fn humanoid_grid_spec() -> ElbowDistance {
    let d = |(a, b, c): (f64, f64, f64)| (deg_to_rad(a), deg_to_rad(b), deg_to_rad(c));
    ElbowDistance::MiddleOfCommonInterval {
        theta3: d(HUMANOID_GRID.0),
        theta4: d(HUMANOID_GRID.1),
        alpha: d(HUMANOID_GRID.2),
    }
}

/// Every pose of [`HUMANOID_GRID`] solves with its contacts on the floor.
fn check_humanoid_grid(model: &CrawlModel) {
    let mut ws = model.workspace();
    let axis = |(a, b, c): (f64, f64, f64)| {
        let n = ((b - a) / c).round() as usize;
        (0..=n).map(move |i| a + c * i as f64)
    };
    let mut count = 0;
    for theta3 in axis(HUMANOID_GRID.0) {
        for theta4 in axis(HUMANOID_GRID.1) {
            for alpha in axis(HUMANOID_GRID.2) {
                let degrees = [theta3, theta4, alpha];
                let label = format!("test humanoid {degrees:?} deg");
                let pose = closed_chain_pose(model, &mut ws, radians(degrees), TOE_X)
                    .unwrap_or_else(|e| panic!("{label}: {e}"));
                assert_contacts(model, &ws, &pose, &label);
                count += 1;
            }
        }
    }
    println!("test humanoid: {count} poses checked");
}

#[test]
fn another_humanoid_with_a_numerical_arm() {
    let (robot, text) = humanoid();
    let profile = RobotProfile::from_toml_str(&text, "test_humanoid.toml").expect("profile");
    let (model, interval) =
        CrawlModel::new(robot.clone(), profile, humanoid_grid_spec()).expect("model");
    println!(
        "test humanoid: lengths {:.4?} m, elbow distance interval {interval:?} m",
        model.geometry.lengths
    );
    check_humanoid_grid(&model);

    // The closed form is refused for this arm, with the advice to use the numerical method.
    let nao_text = text.replace("method = \"numerical\"", "method = \"nao\"");
    assert_ne!(nao_text, text);
    let profile = RobotProfile::from_toml_str(&nao_text, "test_humanoid.toml").expect("profile");
    let error = CrawlModel::new(robot, profile, ElbowDistance::Given(0.3))
        .expect_err("closed form refused")
        .to_string();
    assert!(error.contains("use method = \"numerical\""), "{error}");
    println!("method = \"nao\" on the test humanoid: {error}");
}

/// The Nao with its profile switched to the numerical arm, at the closed form's elbow distance.
fn nao_numerical(closed: &CrawlModel) -> CrawlModel {
    let text = NAO_PROFILE.replace("method = \"nao\"", "method = \"numerical\"");
    assert_ne!(text, NAO_PROFILE);
    let profile = RobotProfile::from_toml_str(&text, "nao numerical").expect("profile");
    CrawlModel::new(
        nao(),
        profile,
        ElbowDistance::Given(closed.chain.elbow_distance),
    )
    .expect("model")
    .0
}

const NUMERICAL_POSES_DEG: [[f64; 3]; 5] = [
    [20.0, -7.5, -60.0],
    [-5.0, 15.0, -30.0],
    [45.0, -30.0, -90.0],
    [10.0, 0.0, -45.0],
    [35.0, -20.0, -75.0],
];

#[test]
fn numerical_arm_solves_the_nao_like_the_closed_form() {
    let closed = nao_model();
    let numerical = nao_numerical(&closed);
    let mut ws = closed.workspace();
    let profile = &closed.profile;
    let mut same = vec![];
    for joint in profile.planar.in_order() {
        same.push(joint.left.as_str());
        same.push(joint.right.as_str());
    }
    for arm in [&profile.arm.left, &profile.arm.right] {
        same.push(arm.shoulder_roll.as_str());
    }
    let mut worst = 0.0f64;
    for degrees in NUMERICAL_POSES_DEG {
        let label = format!("numerical Nao {degrees:?} deg");
        let a = closed_chain_pose(&closed, &mut ws, radians(degrees), TOE_X).expect("closed form");
        let b = closed_chain_pose(&numerical, &mut ws, radians(degrees), TOE_X).expect("numerical");
        assert_contacts(&numerical, &ws, &b, &label);
        for name in &same {
            let error = (joint_value(&closed, &a, name) - joint_value(&closed, &b, name)).abs();
            worst = worst.max(error);
            assert!(error < 1e-6, "{label}: {name} differs by {error:e} rad");
        }
    }
    println!(
        "numerical vs closed-form arm on the Nao: planar joints and shoulder roll within {worst:.2e} rad"
    );
}

#[test]
fn numerical_arm_matches_the_closed_form_on_the_nao() {
    let closed = nao_model();
    let numerical = nao_numerical(&closed);
    let mut ws = closed.workspace();
    for degrees in NUMERICAL_POSES_DEG {
        let a = closed_chain_pose(&closed, &mut ws, radians(degrees), TOE_X).expect("closed form");
        let b = closed_chain_pose(&numerical, &mut ws, radians(degrees), TOE_X).expect("numerical");
        for (j, joint) in closed.robot.joints().iter().enumerate() {
            assert!(
                (a.q[j] - b.q[j]).abs() < 1e-6,
                "{degrees:?} deg: {} closed form {} rad, numerical {} rad",
                joint.name,
                a.q[j],
                b.q[j]
            );
        }
    }
}

#[test]
fn numerical_arm_with_symmetric_elbow_limits() {
    let text = std::fs::read_to_string(data_file("test_humanoid.urdf")).expect("URDF");
    let symmetric = text.replace(r#"lower="-2.5" upper="0.0""#, r#"lower="-2.6" upper="2.6""#);
    assert_ne!(symmetric, text);
    let robot = Arc::new(
        crawlgait_core::model::urdf::from_urdf_str(&symmetric, "symmetric elbows").expect("URDF"),
    );
    let (_, profile_text) = humanoid();
    let profile =
        RobotProfile::from_toml_str(&profile_text, "test_humanoid.toml").expect("profile");
    let (model, _) = CrawlModel::new(robot, profile, humanoid_grid_spec()).expect("model");
    check_humanoid_grid(&model);
}

#[test]
fn bad_input_is_a_typed_error_naming_the_value() {
    let model = nao_model();
    let mut ws = model.workspace();

    let error = closed_chain_pose(&model, &mut ws, [f64::NAN, 0.0, -1.0], 0.0).unwrap_err();
    assert!(matches!(error, Error::NonFinite { .. }), "{error:?}");
    let message = error.to_string();
    assert!(
        message.contains("theta3") && message.contains("NaN"),
        "{message}"
    );

    // The humerus pointing up: the shoulder would be below the floor.
    let alpha = deg_to_rad(60.0);
    let error =
        closed_chain_pose(&model, &mut ws, [deg_to_rad(20.0), 0.0, alpha], 0.0).unwrap_err();
    assert!(
        matches!(error, Error::Unreachable { .. } | Error::BelowFloor { .. }),
        "{error:?}"
    );
    let message = error.to_string();
    assert!(message.contains(&format!("alpha {alpha} rad")), "{message}");

    // An elbow distance the chain cannot span.
    let far = model
        .with_elbow_distance(1.0)
        .expect("a positive distance is accepted");
    let error = closed_chain_pose(&far, &mut ws, radians([20.0, -7.5, -60.0]), 0.0).unwrap_err();
    assert!(matches!(error, Error::Unreachable { .. }), "{error:?}");
    let message = error.to_string();
    assert!(message.contains("d_e 1 m"), "{message}");

    // Elbow distances that are no distance at all.
    for bad in [0.0, -0.1, f64::NAN] {
        let error = model.with_elbow_distance(bad).unwrap_err();
        assert!(
            matches!(
                error,
                Error::InvalidParameter { .. } | Error::NonFinite { .. }
            ),
            "{error:?}"
        );
        let message = error.to_string();
        assert!(message.contains(&format!("{bad}")), "{message}");
    }

    // Forearms wider apart than the upper arms can reach.
    let text = NAO_PROFILE.replace("forearm_spacing_m = 0.26", "forearm_spacing_m = 0.6");
    assert_ne!(text, NAO_PROFILE);
    let profile = RobotProfile::from_toml_str(&text, "wide").expect("profile parses");
    let error = CrawlModel::new(nao(), profile, ElbowDistance::Given(0.3)).unwrap_err();
    assert!(matches!(error, Error::InvalidModel { .. }), "{error:?}");
    let message = error.to_string();
    assert!(
        message.contains("forearm_spacing_m") && message.contains("0.6"),
        "{message}"
    );
}

/// The test humanoid with its shoulder pitch axes tilted `degrees` about z out of the sagittal
/// plane's normal (mirrored on the right), as the shoulders of Romeo (26.5 deg), iCub and the
/// Unitree G1 are.
fn tilted_shoulder_humanoid(degrees: f64) -> Arc<RobotModel> {
    let text = std::fs::read_to_string(data_file("test_humanoid.urdf")).expect("URDF");
    let (s, c) = deg_to_rad(degrees).sin_cos();
    let mut tilted = String::new();
    for (i, part) in text
        .split("_shoulder_pitch\" type=\"revolute\">")
        .enumerate()
    {
        if i > 0 {
            tilted.push_str("_shoulder_pitch\" type=\"revolute\">");
            // Left first in the file (y > 0): tilt (sin, cos, 0); the right mirrors it.
            let x = if i == 1 { s } else { -s };
            let (head, rest) = part.split_once("<axis xyz=\"0 1 0\"/>").expect("axis");
            tilted.push_str(head);
            tilted.push_str(&format!("<axis xyz=\"{x} {c} 0\"/>"));
            tilted.push_str(rest);
        } else {
            tilted.push_str(part);
        }
    }
    Arc::new(crawlgait_core::model::urdf::from_urdf_str(&tilted, "tilted.urdf").expect("URDF"))
}

/// Issue #14 item 4: a shoulder pitch axis tilted out of the sagittal plane is solved with the
/// other arm joints on the 3-D model, so every pose of the grid closes exactly on the real axes:
/// toes and forearms on the floor, forearms along +x at the profile's spacing, and the elbow
/// d_e ahead of the toes.
#[test]
fn a_tilted_shoulder_pitch_is_solved_on_the_real_axes() {
    let (_, profile_text) = humanoid();
    let profile =
        RobotProfile::from_toml_str(&profile_text, "test_humanoid.toml").expect("profile");
    let robot = tilted_shoulder_humanoid(20.0);
    let (model, _) =
        CrawlModel::new(robot.clone(), profile.clone(), humanoid_grid_spec()).expect("model");
    check_humanoid_grid(&model);
    let mut ws = model.workspace();
    let pose = closed_chain_pose(&model, &mut ws, radians([20.0, -10.0, -60.0]), TOE_X).unwrap();
    let c = &model.profile.contacts;
    for (toe, elbow) in [
        (&c.toe_center.left, &c.forearms.left[0]),
        (&c.toe_center.right, &c.forearms.right[0]),
    ] {
        let gap =
            frame_position(&model.robot, &ws, elbow).x - frame_position(&model.robot, &ws, toe).x;
        assert!(
            (gap - model.chain.elbow_distance).abs() < 1e-9,
            "{elbow}: {gap} m"
        );
    }
    // The shoulder pitch the solver found is not the planar angle's mapping: the tilt is real.
    let j = model.joints.planar[3][0];
    let planar = model.planar_to_joint(3, pose.planar.theta[4]);
    assert!(
        (pose.q[j] - planar).abs() > 1e-3,
        "{} vs {planar}",
        pose.q[j]
    );

    // The closed-form Nao arm cannot: the error says what to use instead.
    let nao_arm = profile_text.replace("method = \"numerical\"", "method = \"nao\"");
    let nao_profile = RobotProfile::from_toml_str(&nao_arm, "nao-arm.toml").expect("profile");
    let e = CrawlModel::new(robot, nao_profile, humanoid_grid_spec())
        .unwrap_err()
        .to_string();
    assert!(e.contains("20.0 deg") && e.contains("numerical"), "{e}");
    // Beyond 45 deg even the numerical arm refuses it, naming the joint.
    let e = CrawlModel::new(
        tilted_shoulder_humanoid(50.0),
        profile,
        humanoid_grid_spec(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("left_shoulder_pitch") && e.contains("50.0 deg"),
        "{e}"
    );
}

/// Issue #14 item 5: the feasibility map of the Nao puts the most feasible toe-to-elbow
/// distance where the Table 1 grid's is (0.40-0.415 m), and the grid it suggests is feasible
/// where it says: every pose of the box re-solved here, independently of the scan's mask.
#[test]
fn the_feasibility_map_suggests_a_grid_that_is_feasible() {
    use crawlgait_core::kinematics::crawl_pose::LIMIT_TOLERANCE;
    use crawlgait_core::kinematics::feasibility::{
        FLOOR_TOLERANCE_M, FeasibilitySettings, feasibility,
    };
    let model = nao_model();
    let settings = FeasibilitySettings::default();
    let map = feasibility(&model, &settings).expect("map");
    let best = &map.scans[map.best.expect("a feasible distance")];
    assert!((0.38..0.43).contains(&best.elbow_distance_m), "{best:?}");
    let ranges = map.suggested_ranges().expect("a grid");
    let at = model.with_elbow_distance(best.elbow_distance_m).unwrap();
    let mut ws = at.workspace();
    let values = |(lo, hi, step): (f64, f64, f64)| {
        let n = ((hi - lo) / step).round() as usize;
        (0..=n).map(move |i| lo + step * i as f64)
    };
    let (mut total, mut feasible) = (0usize, 0usize);
    for theta3 in values(ranges[0]) {
        for theta4 in values(ranges[1]) {
            for alpha in values(ranges[2]) {
                total += 1;
                if let Ok(pose) = closed_chain_pose(&at, &mut ws, [theta3, theta4, alpha], 0.0) {
                    feasible += usize::from(
                        at.robot
                            .limit_violations(&pose.q, LIMIT_TOLERANCE)
                            .is_empty()
                            && pose.lowest_point >= -FLOOR_TOLERANCE_M,
                    );
                }
            }
        }
    }
    let (grid, share) = map.suggestion.unwrap();
    assert_eq!(total, grid.len());
    assert_eq!((share * total as f64).round() as usize, feasible);
    assert!(share >= settings.min_share, "{share}");
    // The knee range starts where the Nao's knee limit allows (-5.29 deg -> -5 on the grid).
    assert!((ranges[0].0.to_degrees() - -5.0).abs() < 1e-6, "{ranges:?}");
    let flags = map.suggested_flags().unwrap();
    assert!(
        flags.contains("--theta3 -5:") && flags.contains("--elbow-distance 0."),
        "{flags}"
    );
}

/// The embedded Nao's URDF with `from` replaced by `to` (each must occur).
fn edited_nao(edits: &[(&str, &str)], name: &str) -> Arc<RobotModel> {
    let mut text = crawlgait_core::model::nao::NAO_URDF.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    Arc::new(crawlgait_core::model::urdf::from_urdf_str(&text, name).expect("URDF"))
}

/// The Nao with its shoulder roll axes moved 2 cm ahead of the shoulder pitch axes and 2 cm out
/// along them (the Unitree G1's roll axis is 1.4 cm off its pitch axis and 3.8 cm out along it):
/// the projected humerus length `l5` derived from the zero pose (the 3-D shoulder-to-elbow
/// distance with the lateral offset taken off, a sphere about the pitch origin) is then not the
/// sagittal shoulder-to-elbow distance the arm reaches with its forearm flat along +x at the
/// forearm spacing (the elbow turns on a circle about the offset roll axis). With the numerical
/// arm every pose of a grid still closes exactly on the 3-D arm (toes on the floor, elbows d_e
/// ahead of them on the floor at the forearm spacing, forearms along +x), with the arm's own
/// humerus length in the planar chain; before, every one of them had no arm solution. (On the
/// G1 the length also changes with the pose: its pitch axis is tilted and its elbow point is off
/// the elbow yaw axis.)
#[test]
fn an_offset_shoulder_roll_axis_closes_the_chain_with_the_arms_own_humerus_length() {
    let roll = |side: &str, y: &str| {
        (
            format!(
                "<joint name=\"{side}ShoulderRoll\" type=\"revolute\">\n    <parent link=\"{side}Shoulder\"/>\n    <child link=\"{side}Bicep\"/>\n    <origin rpy=\"0 0 0\" xyz=\"0 0 0\"/>"
            ),
            format!(
                "<joint name=\"{side}ShoulderRoll\" type=\"revolute\">\n    <parent link=\"{side}Shoulder\"/>\n    <child link=\"{side}Bicep\"/>\n    <origin rpy=\"0 0 0\" xyz=\"0.02 {y} 0\"/>"
            ),
        )
    };
    let (left, right) = (roll("L", "0.02"), roll("R", "-0.02"));
    let robot = edited_nao(
        &[(&left.0, &left.1), (&right.0, &right.1)],
        "nao with offset shoulder roll axes",
    );
    let text = NAO_PROFILE.replace("method = \"nao\"", "method = \"numerical\"");
    let profile = RobotProfile::from_toml_str(&text, "nao numerical").expect("profile");
    let d_e = 0.42;
    let (model, _) = CrawlModel::new(robot, profile, ElbowDistance::Given(d_e)).expect("model");
    let robot = &model.robot;
    let mut ws = model.workspace();
    let (mut shortest, mut longest) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut poses = 0;
    for theta3 in [10.0, 20.0, 30.0] {
        for theta4 in [-15.0, -7.5, 0.0] {
            for alpha in [-75.0, -60.0, -45.0] {
                let pose =
                    closed_chain_pose(&model, &mut ws, radians([theta3, theta4, alpha]), 0.0)
                        .unwrap_or_else(|e| panic!("({theta3}, {theta4}, {alpha}): {e}"));
                let p = pose.planar.points;
                let l5 = (p[5][0] - p[4][0]).hypot(p[5][1] - p[4][1]);
                shortest = shortest.min(l5);
                longest = longest.max(l5);
                poses += 1;
                for side in 0..2 {
                    let frames = &model.frames.forearms[side];
                    let at = |f: usize| frame_placement(robot, &ws, f).translation.vector;
                    let elbow = at(frames[0]);
                    let wanted = [
                        d_e,
                        if side == 0 { 0.5 } else { -0.5 } * model.profile.arm.forearm_spacing_m,
                        model.geometry.elbow_height,
                    ];
                    for k in 0..3 {
                        assert!(
                            (elbow[k] - wanted[k]).abs() < 1e-8,
                            "({theta3}, {theta4}, {alpha}) side {side}: elbow {elbow:?}, wanted \
                             {wanted:?}"
                        );
                    }
                    let forearm = (at(frames[1]) - elbow).normalize();
                    assert!(forearm.x > 1.0 - 1e-12, "forearm {forearm:?}");
                    let toe = frame_placement(robot, &ws, model.frames.toe_center[side])
                        .translation
                        .vector;
                    assert!(toe.z.abs() < 1e-9 && toe.x.abs() < 1e-9, "toe {toe:?}");
                }
            }
        }
    }
    println!(
        "{poses} poses: projected humerus {shortest:.5}..{longest:.5} m, derived l5 {:.5} m",
        model.geometry.lengths[4]
    );
    // The offset makes the arm's humerus length another one than the derived one.
    let derived = model.geometry.lengths[4];
    assert!(
        (shortest - derived).abs() > 2e-4 && (longest - derived).abs() > 2e-4,
        "{shortest}..{longest} against {derived}"
    );
}

/// A root frame turned half a turn about z (x backward, y right: iCub's) is refused by the crawl
/// model with the reason and the fix, not left to fail in the arm solver at every pose.
#[test]
fn a_root_frame_turned_half_a_turn_is_refused_with_the_reason() {
    let robot = edited_nao(
        &[(
            "<link name=\"base_link\"",
            "<link name=\"turned_root\"/>\n  <joint name=\"turn\" type=\"fixed\"><parent \
             link=\"turned_root\"/><child link=\"base_link\"/><origin rpy=\"0 0 3.141592653589793\" \
             xyz=\"0 0 0\"/></joint>\n  <link name=\"base_link\"",
        )],
        "nao turned",
    );
    let error = CrawlModel::new(robot, RobotProfile::nao(), ElbowDistance::Given(0.4))
        .expect_err("a turned root is refused");
    let message = error.to_string();
    println!("{message}");
    assert!(
        message.contains("LHipPitch at y = -0.0500 m")
            && message.contains("negative y in the root frame (turned_root)")
            && message.contains("turn the root frame in the URDF"),
        "{message}"
    );
}

/// The wrists level the hands either way up: with the profile's `arm.palm = "up"` each wrist
/// turns its hand half a turn from the default's, so the hand's z axis points straight down
/// where it pointed straight up (the forearms lie flat), and every other joint is the same. A
/// wrist whose limits keep it from levelling the hand is held at the limit and named by the
/// pose, with the angle it would need beyond them.
#[test]
fn the_wrists_level_the_hands_palm_down_or_palm_up() {
    use crawlgait_core::kinematics::profile::Palm;
    let (down, _) = CrawlModel::nao().unwrap();
    let down = down.with_elbow_distance(0.41).unwrap();
    let mut profile = RobotProfile::nao();
    profile.arm.palm = Palm::Up;
    let (up, _) = CrawlModel::new(nao(), profile, ElbowDistance::Given(0.41)).unwrap();
    let wrists = up
        .arm_layout
        .wrists
        .expect("the Nao's profile names its wrists");
    let robot = &up.robot;
    let mut ws = up.workspace();
    let (mut level, mut held) = (0, 0);
    for theta3 in [-5.0, 10.0, 25.0, 40.0] {
        for theta4 in [-30.0, -15.0, 0.0, 15.0] {
            for alpha in [-88.0, -75.0, -60.0, -45.0] {
                let label = format!("{theta3}, {theta4}, {alpha} deg");
                let parameters = radians([theta3, theta4, alpha]);
                let Ok(a) = closed_chain_pose(&down, &mut ws, parameters, TOE_X) else {
                    continue;
                };
                let b = closed_chain_pose(&up, &mut ws, parameters, TOE_X).unwrap();
                for (j, (qa, qb)) in a.q.iter().zip(&b.q).enumerate() {
                    if !wrists.contains(&j) {
                        assert_eq!(
                            qa.to_bits(),
                            qb.to_bits(),
                            "{label}: {}",
                            robot.joints()[j].name
                        );
                    }
                }
                for (pose, sign) in [(&a, 1.0), (&b, -1.0)] {
                    let mut check = crawlgait_core::model::Workspace::new(robot);
                    crawlgait_core::kinematics::forward::forward_kinematics(
                        robot, &mut check, &pose.base, &pose.q,
                    );
                    for &w in &wrists {
                        let joint = &robot.joints()[w];
                        let hand_z = check.body_placements[joint.child_body].rotation
                            * nalgebra::Vector3::z();
                        let limits = joint.limits;
                        match pose.unlevel_wrists.iter().find(|(j, _)| *j == w) {
                            None => {
                                level += 1;
                                assert!(
                                    (sign * hand_z.z - 1.0).abs() < 1e-6,
                                    "{label}: {} leaves the hand's z at {}",
                                    joint.name,
                                    hand_z.z
                                );
                            }
                            Some(&(_, needed)) => {
                                held += 1;
                                let at = pose.q[w];
                                assert!(
                                    [limits.lower, limits.upper]
                                        .iter()
                                        .any(|l| l.to_bits() == at.to_bits()),
                                    "{label}"
                                );
                                assert!(needed < limits.lower || needed > limits.upper);
                            }
                        }
                    }
                }
            }
        }
    }
    println!("wrists: {level} hands level, {held} wrists held at a limit");
    assert!(level > 100, "{level}");
}

/// The messages' joint text: the value and the limits in degrees, one decimal, and the note.
/// LShoulderPitch's URDF limits are +-2.0857 rad (+-119.5 deg).
#[test]
fn a_joint_against_its_limits_reads_in_degrees() {
    use crawlgait_core::kinematics::crawl_pose::joint_against_limits;
    let (crawl, _) = CrawlModel::nao().unwrap();
    let robot = &crawl.robot;
    let j = robot.joint_id("LShoulderPitch").unwrap();
    assert_eq!(
        joint_against_limits(robot, j, deg_to_rad(28.64), ""),
        "LShoulderPitch 28.6 deg (limits -119.5..119.5)"
    );
    assert_eq!(
        joint_against_limits(robot, j, deg_to_rad(-130.0), ", beyond"),
        "LShoulderPitch -130.0 deg (limits -119.5..119.5, beyond)"
    );
}

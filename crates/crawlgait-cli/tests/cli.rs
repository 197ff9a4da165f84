//! The `crawlgait` binary end to end: exit codes, messages, text and JSON output, files (the
//! robot, pose and gait commands; `optimize` is in `optimize.rs`).

mod common;

use std::path::Path;
use std::process::Command;

use approx::assert_abs_diff_eq;
use serde_json::Value;

use common::*;

#[test]
fn robot_text_describes_the_nao() {
    let text = succeed(&["robot"]);
    assert!(text.contains("total mass: 5.3054 kg"), "{text}");
    assert!(text.contains("degrees of freedom: 25"), "{text}");
    assert!(text.contains("LElbowRoll"), "{text}");
}

#[test]
fn robot_json_has_mass_dof_and_limits() {
    let value = json(&succeed(&["robot", "--json"]));
    assert_abs_diff_eq!(number(&value["total_mass_kg"]), 5.3054, epsilon = 1e-4);
    assert_eq!(value["degrees_of_freedom"].as_u64(), Some(25));
    let joints = value["joints"].as_array().unwrap();
    let knee = joints
        .iter()
        .find(|j| j["name"] == "LKneePitch")
        .unwrap_or_else(|| panic!("no LKneePitch in {value}"));
    for field in ["lower_rad", "upper_rad", "effort_nm", "velocity_rad_s"] {
        assert!(knee[field].is_number(), "{field}: {knee}");
    }
    assert!(number(&knee["lower_rad"]) < number(&knee["upper_rad"]));
}

/// The collision shapes, as the model holds them: each sphere's zero-pose bounding box is its
/// radius either side of its centre, each box's and cylinder's sizes are positive, and the
/// shapes' lowest and highest points are the robot's (the Nao stands in its zero pose with its
/// soles 0.3335 m below the torso frame).
#[test]
fn robot_lists_the_collision_shapes_with_their_sizes_and_extents() {
    let value = json(&succeed(&["robot", "--json"]));
    let shapes = value["collisions"].as_array().unwrap();
    assert!(shapes.len() > 20, "{}", shapes.len());
    let mut low = f64::INFINITY;
    for shape in shapes {
        let sizes: Vec<f64> = shape["sizes_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(number)
            .collect();
        assert!(sizes.iter().all(|&x| x > 0.0), "{shape}");
        let min: Vec<f64> = shape["zero_pose_min_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(number)
            .collect();
        let max: Vec<f64> = shape["zero_pose_max_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(number)
            .collect();
        for k in 0..3 {
            assert!(min[k] < max[k], "{shape}");
            if shape["shape"] == "sphere" {
                assert_abs_diff_eq!(max[k] - min[k], 2.0 * sizes[0], epsilon = 1e-12);
            }
        }
        low = low.min(min[2]);
    }
    assert!(shapes.iter().any(|s| s["shape"] == "sphere"));
    assert!((-0.36..-0.30).contains(&low), "{low}");
    let text = succeed(&["robot"]);
    assert!(
        text.contains(&format!("{} collision shapes", shapes.len())),
        "{text}"
    );
}

#[test]
fn robot_out_writes_what_it_prints() {
    let scratch = Scratch::new("robot-out");
    let out = scratch.path("robot.json");
    let printed = succeed(&["robot", "--json", "--out", s(&out)]);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), printed);
}

#[test]
fn robot_bad_inputs_exit_2_naming_the_file_or_value() {
    let scratch = Scratch::new("robot-bad");
    fail(
        &["robot", "--robot", "/nonexistent-crawlgait/missing.urdf"],
        &["missing.urdf"],
    );
    let malformed = scratch.path("malformed.urdf");
    std::fs::write(&malformed, "<robot name=\"x\"><link name=\"a\">").unwrap();
    fail(&["robot", "--robot", s(&malformed)], &["malformed.urdf"]);
    fail(&["robot", "--robot", "pepper"], &["pepper", "nao"]);
}

#[test]
fn a_usage_error_exits_2() {
    let message = fail(&["robot", "--no-such-flag"], &["--no-such-flag"]);
    assert!(message.contains("Usage"), "{message}");
    fail(&["pose", "--theta3", "20"], &["--theta4"]);
}

#[test]
fn pose_at_the_grid_centre_closes_the_chain_on_the_floor() {
    let value = pose_json(&[]);
    let contacts = value["contacts"].as_array().unwrap();
    let toes: Vec<&Value> = contacts.iter().filter(|c| c["kind"] == "toe").collect();
    assert_eq!(toes.len(), 4, "{value}");
    for toe in &toes {
        assert_abs_diff_eq!(number(&toe["world_m"][2]), 0.0, epsilon = 1e-6);
        assert!(toe["link"].is_string() && toe["local_m"].as_array().unwrap().len() == 3);
    }
    // The forearms lie on the floor too.
    for forearm in contacts.iter().filter(|c| c["kind"] == "forearm") {
        assert_abs_diff_eq!(number(&forearm["world_m"][2]), 0.0, epsilon = 1e-6);
    }
    let joints = value["joints"].as_object().unwrap();
    for name in LEG_AND_ARM_JOINTS {
        assert!(joints.get(name).is_some_and(Value::is_number), "{name}");
    }
    assert_abs_diff_eq!(
        number(&joints["LElbowRoll"]),
        -number(&joints["RElbowRoll"]),
        epsilon = 1e-9
    );
    // The planar angles prescribed are the ones used, and the elbow sits at d_e.
    let planar = &value["planar"];
    assert_abs_diff_eq!(
        number(&planar["theta3_rad"]),
        20f64.to_radians(),
        epsilon = 1e-12
    );
    assert_abs_diff_eq!(
        number(&planar["theta4_rad"]),
        (-7.5f64).to_radians(),
        epsilon = 1e-12
    );
    assert_abs_diff_eq!(
        number(&planar["alpha_rad"]),
        (-60f64).to_radians(),
        epsilon = 1e-12
    );
    let d_e = number(&value["elbow_distance_m"]);
    assert_abs_diff_eq!(number(&planar["elbow_m"][0]), d_e, epsilon = 1e-9);
    let reach = value["reachable_elbow_distance_m"].as_array().unwrap();
    let (lo, hi) = (number(&reach[0]), number(&reach[1]));
    assert!(lo < d_e && d_e < hi, "{lo} < {d_e} < {hi}");
    assert_abs_diff_eq!(d_e, 0.5 * (lo + hi), epsilon = 1e-12);
    // The body's clearance at that d_e: no d_e keeps every shape out of the floor on the Nao.
    let choice = &value["elbow_distance_choice"];
    assert!(choice["body_interval_m"].is_null(), "{choice}");
    assert_abs_diff_eq!(number(&choice["elbow_distance_m"]), d_e, epsilon = 1e-15);
    assert!(number(&choice["lowest_body_point_m"]) < 0.0);
    assert!(
        number(&choice["max_clearance_lowest_body_point_m"])
            >= number(&choice["lowest_body_point_m"])
    );
    assert!(choice["poses_in_floor"].as_u64().unwrap() > 0);
    let hip = number(&value["hip_height_m"]);
    let top = number(&value["highest_point_m"]);
    assert!(0.0 < hip && hip < top, "hip {hip}, top {top}");
    assert!(value["center_of_mass_m"].as_array().unwrap().len() == 3);
    assert!(value["lowest_point_m"].is_number());
    assert!(value["limit_violations"].is_array());
    assert_eq!(value["robot"]["spec"], "nao");
    assert_eq!(value["profile"]["name"], "nao");
}

#[test]
fn a_given_elbow_distance_is_used_and_has_no_interval() {
    let value = pose_json(&["--elbow-distance", "0.38"]);
    assert_abs_diff_eq!(number(&value["elbow_distance_m"]), 0.38, epsilon = 1e-15);
    assert!(value["reachable_elbow_distance_m"].is_null());
    assert!(value["elbow_distance_choice"].is_null());
}

/// `--elbow-distance middle` is the default said explicitly: the same distance and pose.
#[test]
fn middle_is_the_default_elbow_distance_said_explicitly() {
    let default = pose_json(&[]);
    let middle = pose_json(&["--elbow-distance", "middle"]);
    assert_eq!(
        default["elbow_distance_m"].as_f64().unwrap().to_bits(),
        middle["elbow_distance_m"].as_f64().unwrap().to_bits()
    );
    assert_eq!(default["joints"], middle["joints"]);
}

#[test]
fn the_nao_from_files_matches_the_embedded_nao() {
    let embedded = pose_json(&["--elbow-distance", "0.38"]);
    let from_files = pose_json(&[
        "--robot",
        NAO_URDF,
        "--profile",
        NAO_PROFILE,
        "--elbow-distance",
        "0.38",
    ]);
    let (a, b) = (
        embedded["joints"].as_object().unwrap(),
        from_files["joints"].as_object().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    for (name, q) in a {
        assert_abs_diff_eq!(number(q), number(&b[name]), epsilon = 1e-12);
    }
}

#[test]
fn a_urdf_path_needs_a_profile() {
    fail(
        &[
            "pose", "--robot", NAO_URDF, "--theta3", "20", "--theta4", "-7.5", "--alpha", "-60",
        ],
        &["--profile"],
    );
}

#[test]
fn pose_with_the_humerus_steep_violates_the_elbow_roll_limit() {
    let value = json(&succeed(&[
        "pose", "--json", "--theta3", "20", "--theta4", "-7.5", "--alpha", "-90",
    ]));
    let violations: Vec<&str> = value["limit_violations"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(violations.contains(&"LElbowRoll"), "{violations:?}");
    let text = succeed(&[
        "pose", "--theta3", "20", "--theta4", "-7.5", "--alpha", "-90",
    ]);
    assert!(
        text.contains("limit violations:") && text.contains("LElbowRoll"),
        "{text}"
    );
}

#[test]
fn pose_text_has_every_section() {
    let mut args = vec!["pose"];
    args.extend(CENTRE);
    let text = succeed(&args);
    for needle in [
        "theta1",
        "theta5",
        "alpha -60.000 deg",
        "elbow distance d_e",
        "joints above the floor",
        "LKneePitch",
        "l_toe_left",
        "centre of mass",
        "hip height",
        "highest point",
        "lowest point",
        "limit violations",
    ] {
        assert!(text.contains(needle), "{needle}:\n{text}");
    }
}

#[test]
fn bad_pose_inputs_exit_2_with_a_message() {
    let pose = |theta3: &str, theta4: &str, alpha: &str, extra: &[&str]| {
        let mut args = vec![
            "pose".to_string(),
            format!("--theta3={theta3}"),
            format!("--theta4={theta4}"),
            format!("--alpha={alpha}"),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        args
    };
    fn refs(args: &[String]) -> Vec<&str> {
        args.iter().map(String::as_str).collect()
    }
    let check = |args: Vec<String>, needles: &[&str]| {
        fail(&refs(&args), needles);
    };
    check(
        pose("NaN", "-7.5", "-60", &[]),
        &["--theta3", "NaN", "finite"],
    );
    check(
        pose("20", "-7.5", "30", &[]),
        &["--alpha", "30", "below the floor"],
    );
    check(pose("20", "-7.5", "0", &[]), &["--alpha", "[-180, 0)"]);
    check(
        pose("1000", "-7.5", "-60", &[]),
        &["--theta3", "1000", "[-180, 180]"],
    );
    check(pose("20", "inf", "-60", &[]), &["--theta4", "finite"]);
    check(
        pose("20", "-7.5", "-60", &["--elbow-distance", "1.0"]),
        &["unreachable", "--elbow-distance in [", "closes this pose"],
    );
    // The hint's interval does close the pose, and the alpha range it gives does at this d_e.
    let message = fail(
        &refs(&pose("20", "-7.5", "-60", &["--elbow-distance", "1.0"])),
        &["--elbow-distance in ["],
    );
    let interval = message.split("--elbow-distance in [").nth(1).unwrap();
    let (lo, rest) = interval.split_once(", ").unwrap();
    let hi = rest.split(']').next().unwrap();
    let mid = 0.5 * (lo.parse::<f64>().unwrap() + hi.parse::<f64>().unwrap());
    succeed(&refs(&pose(
        "20",
        "-7.5",
        "-60",
        &["--elbow-distance", &mid.to_string()],
    )));
    let message = fail(&refs(&pose("20", "-7.5", "-170", &[])), &["--alpha in"]);
    let range = message.split("--alpha in ").nth(1).unwrap();
    let low_end = range.split("..").next().unwrap();
    succeed(&refs(&pose("20", "-7.5", low_end, &[])));
    check(
        pose("20", "-7.5", "-60", &["--elbow-distance", "-1"]),
        &["--elbow-distance", "-1", "positive"],
    );
    check(
        pose(
            "20",
            "-7.5",
            "-60",
            &["--profile", "/nonexistent-crawlgait/p.toml"],
        ),
        &["p.toml"],
    );
}

#[test]
fn pose_svg_is_well_formed() {
    let scratch = Scratch::new("pose-svg");
    let svg_path = scratch.path("pose.svg");
    let out = scratch.path("pose.json");
    let mut args = vec!["pose", "--json", "--svg", s(&svg_path), "--out", s(&out)];
    args.extend(CENTRE);
    let printed = succeed(&args);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), printed);
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert!(svg.starts_with("<svg"), "{svg}");
    assert!(svg.trim_end().ends_with("</svg>"), "{svg}");
    for label in [
        "l1 foot",
        "l2 tibia",
        "l3 thigh",
        "l4 trunk",
        "l5 humerus",
        "CoM",
    ] {
        assert!(svg.contains(label), "{label}");
    }
    assert!(svg.contains("theta3 = 20.00 deg") && svg.contains("alpha = -60.00 deg"));
    // A real XML parser, when there is one.
    let parsed = Command::new("python3")
        .args([
            "-c",
            "import sys, xml.etree.ElementTree as E; \
             r = E.parse(sys.argv[1]).getroot(); \
             assert r.tag.endswith('svg'), r.tag; print(len(list(r.iter())))",
            s(&svg_path),
        ])
        .output();
    if let Ok(output) = parsed {
        assert!(
            output.status.success(),
            "python3 xml.etree refused the SVG: {}",
            stderr(&output)
        );
    }
}

#[test]
fn bad_gait_files_exit_2_naming_the_file_and_field() {
    let scratch = Scratch::new("gait-bad");
    let good = scratch.path("gait.json");
    let mut args = QUICK_OPTIMIZE.to_vec();
    args.extend(["--out", s(&good)]);
    succeed(&args);
    let gait: Value = json(&std::fs::read_to_string(&good).unwrap());
    let out = scratch.path("cycle.json");
    let play = |file: &Path, needles: &[&str]| {
        fail(
            &[
                "gait",
                "--gait",
                s(file),
                "--format",
                "json",
                "--out",
                s(&out),
            ],
            needles,
        );
        assert!(!out.exists(), "{} written", out.display());
    };
    play(&scratch.path("missing.json"), &["missing.json"]);
    let write = |name: &str, text: String| {
        let path = scratch.path(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    play(
        &write("text.json", "not json".into()),
        &["text.json", "not JSON"],
    );
    let mut short = gait.clone();
    short["parameters"] = serde_json::json!([0.1, 0.2, 0.3, 0.4, 0.5]);
    play(
        &write("short.json", short.to_string()),
        &["short.json", "'parameters' has 5 values", "takes 12"],
    );
    let mut words = gait.clone();
    words["parameters"] = serde_json::json!(["a", "b"]);
    play(
        &write("words.json", words.to_string()),
        &["words.json", "'parameters'"],
    );
    let mut huge = gait.clone();
    huge["parameterization"] = serde_json::json!({
        "kind": "natural_spline",
        "knots": u64::MAX,
        "alpha_start_rad": -0.8,
        "alpha_end_rad": -1.5,
        "duration_s": 1.0,
        "theta3_range_rad": [0.0, 0.7],
        "theta4_range_rad": [-0.5, 0.2],
    });
    play(
        &write("huge.json", huge.to_string()),
        &["huge.json", "'parameterization' is not valid"],
    );
    let mut unknown = gait.clone();
    unknown["parameterization"] = serde_json::json!({ "kind": "quintic" });
    play(
        &write("unknown.json", unknown.to_string()),
        &["unknown.json", "'parameterization'"],
    );
    // The gait as written plays.
    succeed(&[
        "gait",
        "--gait",
        s(&good),
        "--format",
        "json",
        "--out",
        s(&out),
    ]);
    assert!(out.exists());
}

#[test]
fn a_drafted_nao_profile_poses_the_nao() {
    let scratch = Scratch::new("profile-draft");
    let out = scratch.path("draft.toml");
    let output = run(&["profile", "--robot", "nao", "--out", s(&out)]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(
        stdout(&output).is_empty(),
        "--out writes instead of printing"
    );
    assert!(
        stderr(&output).contains("finding: left leg: base_link -> l_ankle"),
        "{}",
        stderr(&output)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("# A DRAFT robot profile"), "{text}");
    assert!(text.contains("\n# - left arm:"), "{text}");
    let value = pose_json(&[
        "--robot",
        "nao",
        "--profile",
        s(&out),
        "--elbow-distance",
        "0.41",
    ]);
    let contacts = value["contacts"].as_array().unwrap();
    for kind in ["toe", "forearm"] {
        let of_kind: Vec<&Value> = contacts.iter().filter(|c| c["kind"] == kind).collect();
        assert_eq!(of_kind.len(), 4, "{kind}: {value}");
        for contact in of_kind {
            assert!(
                contact["name"]
                    .as_str()
                    .is_some_and(|n| n.ends_with("_draft")),
                "{contact}"
            );
            assert_abs_diff_eq!(number(&contact["world_m"][2]), 0.0, epsilon = 1e-6);
        }
    }
    // --json: the same profile, with the findings.
    let value = json(&succeed(&["profile", "--json"]));
    assert_eq!(value["profile"]["planar"]["knee"]["left"], "LKneePitch");
    assert!(value["findings"].as_array().is_some_and(|f| !f.is_empty()));
}

#[test]
fn profile_of_a_bad_robot_exits_2() {
    fail(
        &["profile", "--robot", "/nonexistent-crawlgait/missing.urdf"],
        &["missing.urdf"],
    );
    let scratch = Scratch::new("profile-bad");
    let arm = scratch.path("arm.urdf");
    std::fs::write(
        &arm,
        r#"<robot name="arm"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
    )
    .unwrap();
    fail(
        &["profile", "--robot", s(&arm)],
        &["drafting a profile", "no two feet"],
    );
}

//! `crawlgait feasibility` end to end, and the hint an unreachable default grid gives.

mod common;

use common::*;

#[test]
fn the_feasibility_map_of_the_nao_suggests_a_grid_and_distance() {
    let map = json(&succeed(&["feasibility", "--json"]));
    let suggestion = &map["suggestion"];
    let d = number(&suggestion["elbow_distance_m"]);
    assert!((0.38..0.43).contains(&d), "{d}");
    assert!(number(&suggestion["feasible_share"]) >= 0.95);
    // The scan's best distance is the one with the most feasible poses.
    let most = map["scans"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| number(&s["feasible"]))
        .fold(0.0, f64::max);
    let at_best = map["scans"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| (number(&s["elbow_distance_m"]) - d).abs() < 1e-12)
        .unwrap();
    assert!((number(&at_best["feasible"]) - most).abs() < 0.5);
    // The flags it suggests are ones `pose` takes.
    let flags = suggestion["flags"].as_str().unwrap().to_string();
    let words: Vec<&str> = flags.split_whitespace().collect();
    let get = |flag: &str| {
        let i = words.iter().position(|w| *w == flag).unwrap();
        words[i + 1].to_string()
    };
    let theta3_min = get("--theta3").split(':').next().unwrap().to_string();
    let theta4_min = get("--theta4").split(':').next().unwrap().to_string();
    let alpha_min = get("--alpha").split(':').next().unwrap().to_string();
    let elbow = get("--elbow-distance");
    succeed(&[
        "pose",
        "--theta3",
        &theta3_min,
        "--theta4",
        &theta4_min,
        "--alpha",
        &alpha_min,
        "--elbow-distance",
        &elbow,
    ]);
}

#[test]
fn bad_feasibility_settings_exit_2() {
    fail(&["feasibility", "--step", "0.1"], &["--step", "0.1"]);
    fail(&["feasibility", "--min-share", "2"], &["--min-share"]);
    fail(
        &["feasibility", "--robot", "/no/such.urdf"],
        &["/no/such.urdf"],
    );
}

/// A robot that cannot reach the seed's Table 1 grid with one d_e (the Nao with 0.3 m shins):
/// the error names the flags and gives their values from the robot's own map.
#[test]
fn an_unreachable_default_grid_says_which_flags_to_give() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("feasibility-long-shin");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(NAO_URDF).unwrap();
    let long = text.replace(
        r#"<origin rpy="0 0 0" xyz="0 0 -0.1029"/>"#,
        r#"<origin rpy="0 0 0" xyz="0 0 -0.3029"/>"#,
    );
    assert_ne!(long, text);
    let path = dir.join("long-shin.urdf");
    std::fs::write(&path, long).unwrap();
    let message = fail(
        &[
            "pose",
            "--robot",
            s(&path),
            "--profile",
            "nao",
            "--theta3",
            "10",
            "--theta4",
            "-20",
            "--alpha",
            "-60",
        ],
        &["--elbow-distance", "suggests: --theta3", "--alpha"],
    );
    assert!(!message.contains("NaN"), "{message}");
}

/// Issue #14 item 8: Romeo (PyPI example-robot-data 6.0.0, unmodified, meshes as shipped) with
/// the profile `crawlgait profile` drafted for it (`examples/robots/romeo.toml`): its shoulder
/// pitch is tilted 26.5 deg, its own map suggests d_e 1.016 m, and there it poses within its
/// limits with its contacts on the floor and builds a table. Skipped with a note unless
/// `CRAWLGAIT_EXAMPLE_ROBOT_DATA` names the unpacked package (`.ci/run` fetches it).
#[test]
fn romeo_poses_and_builds_a_table_with_its_drafted_profile() {
    let Some(root) = std::env::var_os("CRAWLGAIT_EXAMPLE_ROBOT_DATA") else {
        eprintln!("note: CRAWLGAIT_EXAMPLE_ROBOT_DATA is not set; skipping Romeo");
        return;
    };
    let urdf = std::path::PathBuf::from(root).join("robots/romeo_description/urdf/romeo.urdf");
    let profile = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/robots/romeo.toml"
    );
    let robot = ["--robot", s(&urdf), "--profile", profile];
    let mut args = vec!["pose"];
    args.extend(robot);
    args.extend([
        "--theta3",
        "10",
        "--theta4",
        "-20",
        "--alpha",
        "-90",
        "--elbow-distance",
        "1.016",
        "--json",
    ]);
    let pose = json(&succeed(&args));
    assert!(
        pose["limit_violations"].as_array().unwrap().is_empty(),
        "{pose}"
    );
    // Its profile's `palm = "up"` levels both hands within the wrists' limits.
    assert_eq!(pose["unlevel_wrists"], serde_json::json!([]), "{pose}");
    assert!(number(&pose["lowest_point_m"]) > -1e-3, "{pose}");
    for contact in pose["contacts"].as_array().unwrap() {
        assert!(number(&contact["world_m"][2]).abs() < 1e-6, "{contact}");
    }
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("romeo-table");
    std::fs::create_dir_all(&dir).unwrap();
    let table = dir.join("romeo.csv");
    let mut args = vec!["table"];
    args.extend(robot);
    args.extend([
        "--theta3",
        "0:20:10",
        "--theta4",
        "-40:0:10",
        "--alpha",
        "-90:-80:10",
        "--elbow-distance",
        "1.016",
        "--out",
        s(&table),
    ]);
    let out = succeed(&args);
    assert!(out.contains("ok 30, infeasible 0, unreachable 0"), "{out}");
    // Without flags, its own map's grid and d_e (issue #14 item 5): every pose solves.
    let mut args = vec!["table"];
    args.extend(robot);
    args.extend(["--out", s(&table)]);
    let output = run(&args);
    let (out, err) = (stdout(&output), stderr(&output));
    assert!(output.status.success(), "{err}");
    assert!(err.contains("has no [grid]"), "{err}");
    assert!(out.contains("infeasible 0, unreachable 0"), "{out}");
}

/// Issue #14 item 8: the official Nao H25 V5 URDF (`../shared`, no meshes) with the profile in
/// `examples/robots/nao.toml` poses like the embedded Nao (the same contacts on the floor, the
/// same lowest and highest points) and builds a small table whose torques are the embedded
/// Nao's.
#[test]
fn the_official_nao_urdf_poses_and_builds_a_table_with_the_example_profile() {
    let Some(shared) = std::env::var_os("CRAWLGAIT_SHARED") else {
        eprintln!("note: CRAWLGAIT_SHARED is not set; skipping the official Nao URDF");
        return;
    };
    let urdf = std::path::PathBuf::from(shared).join("robots/nao/nao-h25-v50.urdf");
    let profile = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/robots/nao.toml"
    );
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("official-nao");
    std::fs::create_dir_all(&dir).unwrap();
    let pose_args = [
        "--theta3",
        "20",
        "--theta4",
        "-7.5",
        "--alpha",
        "-60",
        "--elbow-distance",
        "0.41",
    ];
    let grid = [
        "--theta3",
        "0:20:10",
        "--theta4",
        "-20:0:10",
        "--alpha",
        "-80:-40:20",
        "--elbow-distance",
        "0.41",
    ];
    let mut poses = Vec::new();
    let mut tables = Vec::new();
    for (name, robot) in [("official", s(&urdf)), ("embedded", "nao")] {
        let mut args = vec!["pose", "--robot", robot, "--profile", profile, "--json"];
        args.extend(pose_args);
        poses.push(json(&succeed(&args)));
        let table = dir.join(format!("{name}.csv"));
        let mut args = vec![
            "table",
            "--robot",
            robot,
            "--profile",
            profile,
            "--out",
            s(&table),
        ];
        args.extend(grid);
        let out = succeed(&args);
        assert!(
            out.contains("ok 27, infeasible 0, unreachable 0"),
            "{name}: {out}"
        );
        tables.push(std::fs::read_to_string(&table).unwrap());
    }
    for field in ["lowest_point_m", "highest_point_m"] {
        let (a, b) = (number(&poses[0][field]), number(&poses[1][field]));
        assert!((a - b).abs() < 1e-9, "{field}: official {a}, embedded {b}");
    }
    for contact in poses[0]["contacts"].as_array().unwrap() {
        assert!(number(&contact["world_m"][2]).abs() < 1e-9, "{contact}");
    }
    // The same torques, row by row, to 1e-9 N m, joint by joint (the official file has more
    // joints: the fingers, whose own bodies turn the hands' torques by 1e-7 N m; the embedded
    // Nao welds them to the hands).
    let columns = |t: &str| -> std::collections::BTreeMap<String, Vec<f64>> {
        let mut lines = t.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let mut map: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
        for line in lines {
            for (name, x) in header.iter().zip(line.split(',')) {
                if name.ends_with("_nm") {
                    map.entry(name.clone())
                        .or_default()
                        .push(x.parse().unwrap());
                }
            }
        }
        map
    };
    let (official, embedded) = (columns(&tables[0]), columns(&tables[1]));
    assert_eq!(embedded.len(), 25);
    for (joint, values) in embedded.iter().filter(|(j, _)| !j.ends_with("Hand_nm")) {
        let other = &official[joint];
        assert_eq!(values.len(), 27);
        for (x, y) in values.iter().zip(other) {
            assert!((x - y).abs() < 1e-9, "{joint}: embedded {x}, official {y}");
        }
    }
}

/// Issue #14 item 5: a profile without a `[grid]` gets its grid, stroke and d_e from the robot's
/// own feasibility map. The Nao's profile with its `[grid]` removed, at a given d_e: `table`
/// builds the grid that `feasibility --elbow-distance` suggests, says so in a note, and reads it
/// from the cache the second time; flags still override each axis.
#[test]
fn a_profile_without_a_grid_gets_the_one_its_feasibility_map_suggests() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("profile-without-grid");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../crawlgait-core/profiles/nao.toml"
    ))
    .unwrap();
    let start = text.find("[grid]").unwrap();
    let end = start + text[start..].find("stroke_alpha_deg").unwrap();
    let end = end + text[end..].find('\n').unwrap() + 1;
    let without = format!("{}{}", &text[..start], &text[end..]);
    assert!(!without.contains("[grid]"));
    let profile = dir.join("nao-without-grid.toml");
    std::fs::write(&profile, without).unwrap();
    // A cache of this test's own, so that the first run maps.
    let cache = dir.join("cache");
    let _ = std::fs::remove_dir_all(&cache);
    let map = json(&succeed(&[
        "feasibility",
        "--profile",
        s(&profile),
        "--elbow-distance",
        "0.4",
        "--json",
    ]));
    let suggestion = &map["suggestion"];
    let count = |axis: &str| {
        let a = &suggestion[axis];
        ((number(&a["max"]) - number(&a["min"])) / number(&a["step"])).round() as usize + 1
    };
    let poses = count("theta3_deg") * count("theta4_deg") * count("alpha_deg");
    assert_eq!(Some(poses as u64), suggestion["poses"].as_u64());
    let table = |extra: &[&str]| {
        let out = dir.join("t.bin");
        let mut args = vec![
            "table",
            "--profile",
            s(&profile),
            "--elbow-distance",
            "0.4",
            "--out",
            s(&out),
        ];
        args.extend(extra);
        let output = std::process::Command::new(BIN)
            .env("CRAWLGAIT_CACHE_DIR", &cache)
            .args(&args)
            .output()
            .unwrap();
        assert!(output.status.success(), "{}", stderr(&output));
        (stdout(&output), stderr(&output))
    };
    let (out, err) = table(&[]);
    assert!(
        out.contains(&format!("torque table: {poses} poses")),
        "{out}"
    );
    let flags = suggestion["flags"].as_str().unwrap();
    let theta3 = flags.split_whitespace().nth(1).unwrap();
    assert!(
        err.contains("has no [grid]") && err.contains("mapped now"),
        "{err}"
    );
    assert!(
        err.contains(&format!("--theta3 {theta3}")),
        "{err}\n{flags}"
    );
    let (again, err) = table(&[]);
    assert!(err.contains("from the cache"), "{err}");
    assert_eq!(
        again.lines().next().map(|l| l.split(" in ").next()),
        out.lines().next().map(|l| l.split(" in ").next())
    );
    // A flag overrides its axis only.
    let (one, _) = table(&["--alpha", "-60:-60:5"]);
    let expected = poses / count("alpha_deg");
    assert!(
        one.contains(&format!("torque table: {expected} poses")),
        "{one}"
    );
}

/// A map that suggests no grid says which joints and bodies fail, with pose counts.
#[test]
fn a_map_with_no_feasible_pose_names_the_joints_and_bodies_that_fail() {
    let out = succeed(&["feasibility", "--elbow-distance", "0.2", "--step", "10"]);
    assert!(out.contains("no pose is feasible"), "{out}");
    assert!(out.contains("joints beyond their limits (poses):"), "{out}");
}

/// Issue #14 item 8: the humanoids of example-robot-data that cannot crawl this way, with the
/// profiles `crawlgait profile` drafted for them (`examples/robots/`), say why: Talos's shoulder
/// has no joint about y, iCub's root frame is turned half a turn, and no pose of the G1 fits its
/// limits and clears the floor (its ankle pitch and elbow joints named). Skipped with a note
/// unless `CRAWLGAIT_EXAMPLE_ROBOT_DATA` names the unpacked package (`.ci/run` fetches it).
#[test]
fn the_humanoids_that_cannot_crawl_say_why() {
    let Some(root) = std::env::var_os("CRAWLGAIT_EXAMPLE_ROBOT_DATA") else {
        eprintln!("note: CRAWLGAIT_EXAMPLE_ROBOT_DATA is not set; skipping Talos, iCub and G1");
        return;
    };
    let root = std::path::PathBuf::from(root);
    let profile = |name: &str| {
        format!(
            "{}/../../examples/robots/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        )
    };
    let pose = |urdf: &str, profile: &str, extra: &[&str], needles: &[&str]| {
        let urdf = root.join(urdf);
        let mut args = vec!["pose", "--robot", s(&urdf), "--profile", profile];
        args.extend(extra);
        args.extend([
            "--theta3",
            "20",
            "--theta4",
            "-10",
            "--alpha",
            "-60",
            "--elbow-distance",
            "0.6",
        ]);
        fail(&args, needles);
    };
    pose(
        "robots/talos_data/robots/talos_reduced.urdf",
        &profile("talos"),
        &[],
        &["arm_left_1_joint", "perpendicular to the sagittal plane"],
    );
    pose(
        "robots/icub_description/robots/icub.urdf",
        &profile("icub"),
        &["--collada-up-axis", "z-up"],
        &["negative y", "turn the root frame"],
    );
    let g1 = root.join("robots/g1_description/urdf/g1_29dof_rev_1_0.urdf");
    let g1_profile = profile("g1");
    let out = succeed(&[
        "feasibility",
        "--robot",
        s(&g1),
        "--profile",
        &g1_profile,
        "--step",
        "10",
        "--elbow-distance",
        "0.8",
    ]);
    assert!(out.contains("no pose is feasible"), "{out}");
    assert!(
        out.contains("joints beyond their limits (poses):") && out.contains("ankle_pitch_joint"),
        "{out}"
    );
}

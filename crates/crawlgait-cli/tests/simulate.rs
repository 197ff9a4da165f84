//! `crawlgait simulate` end to end: a motion played and measured, and every bad motion file
//! refused with exit code 2 and a message naming the file, the field and the value.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{Value, json};

const BIN: &str = env!("CARGO_BIN_EXE_crawlgait");

fn run(args: &[&str]) -> Output {
    match Command::new(BIN).args(args).output() {
        Ok(output) => output,
        Err(e) => panic!("could not run {BIN}: {e}"),
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("crawlgait-sim-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
}

/// The embedded Nao's joints, all at zero but the elbow rolls (whose range excludes zero) and
/// the shoulder pitches (arms stretched above the head: lying face down, along the floor).
fn names_and_pose() -> (Vec<&'static str>, Vec<f64>) {
    let names = vec![
        "HeadYaw",
        "HeadPitch",
        "LHipYawPitch",
        "LHipRoll",
        "LHipPitch",
        "LKneePitch",
        "LAnklePitch",
        "LAnkleRoll",
        "RHipYawPitch",
        "RHipRoll",
        "RHipPitch",
        "RKneePitch",
        "RAnklePitch",
        "RAnkleRoll",
        "LShoulderPitch",
        "LShoulderRoll",
        "LElbowYaw",
        "LElbowRoll",
        "LWristYaw",
        "LHand",
        "RShoulderPitch",
        "RShoulderRoll",
        "RElbowYaw",
        "RElbowRoll",
        "RWristYaw",
        "RHand",
    ];
    let pose = names
        .iter()
        .map(|n| match *n {
            "LElbowRoll" => -0.5,
            "RElbowRoll" => 0.5,
            "LShoulderPitch" | "RShoulderPitch" => -1.5,
            _ => 0.0,
        })
        .collect();
    (names, pose)
}

fn motion(names: &[&str], rows: &[Vec<Value>], times: &[f64]) -> Value {
    json!({
        "format": "crawlgait-trajectory", "version": 1,
        "units": {"times": "s", "angles": "rad"},
        "names": names,
        "times": times,
        "angles": rows,
        "phases": [{"name": "hold", "start_s": times[0], "end_s": times[times.len() - 1]}],
    })
}

fn write(dir: &Path, name: &str, value: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string(value).expect("JSON")).expect("written");
    path
}

fn rows(pose: &[f64], n: usize) -> Vec<Vec<Value>> {
    (0..n)
        .map(|_| pose.iter().map(|&x| json!(x)).collect())
        .collect()
}

fn fails_naming(args: &[&str], needles: &[&str]) {
    let output = run(args);
    let err = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {err}");
    for needle in needles {
        assert!(
            err.contains(needle),
            "{args:?}: the message lacks {needle:?}:\n{err}"
        );
    }
}

#[test]
fn simulate_plays_a_motion_and_writes_what_it_measured() {
    let dir = temp_dir("play");
    let (names, pose) = names_and_pose();
    let file = write(
        &dir,
        "hold.json",
        &motion(&names, &rows(&pose, 3), &[0.0, 0.1, 0.2]),
    );
    let out = dir.join("sim.json");
    let output = run(&[
        "simulate",
        "--motion",
        file.to_str().unwrap(),
        "--cycles",
        "1",
        "--friction",
        "0.7",
        "--engine-servo-gain",
        "30",
        "--solver-iterations",
        "2",
        "--armature",
        "0.0005",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(text.contains("friction 0.70"), "{text}");
    let sim: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(sim["format"], "crawlgait-simulation");
    let r = &sim["runs"][0];
    assert_eq!(r["cycles"], 1);
    assert_eq!(r["settings"]["servo"]["position_gain_per_effort"], 30.0);
    assert_eq!(r["settings"]["friction_in_position_correction"], true);
    // Every physics flag reaches the engine's settings, and the armature the servos' inertia.
    assert_eq!(r["settings"]["solver_iterations"], 2);
    assert_eq!(r["settings"]["servo"]["armature_kg_m2"], 0.0005);
    for servo in r["servos"].as_array().unwrap() {
        assert!(
            servo["inertia_kg_m2"].as_f64().unwrap() >= 0.0005,
            "{servo}"
        );
    }
    // Held still lying face down: no fall, no progress, the body low.
    assert_eq!(r["summary"]["fell"], false);
    let forward = r["summary"]["forward_per_cycle_m"].as_f64().unwrap();
    assert!(forward.abs() < 0.01, "a held pose moved {forward} m");
    assert!(r["summary"]["highest_point_m"].as_f64().unwrap() < 0.25);
    assert!(r["criteria"].as_array().is_some_and(|c| !c.is_empty()));
    assert_eq!(r["joints"].as_array().map(Vec::len), Some(names.len()));
}

#[test]
fn a_bad_motion_file_is_refused_naming_file_field_and_value() {
    let dir = temp_dir("bad");
    let (names, pose) = names_and_pose();
    let times = [0.0, 0.1, 0.2];
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();

    let missing = write(
        &dir,
        "missing.json",
        &motion(&names[1..], &rows(&pose[1..], 3), &times),
    );
    fails_naming(
        &["simulate", "--motion", &s(&missing)],
        &["missing.json", "names", "HeadYaw", "missing"],
    );

    let mut unknown_names = names.clone();
    unknown_names[3] = "LHipTwist";
    let unknown = write(
        &dir,
        "unknown.json",
        &motion(&unknown_names, &rows(&pose, 3), &times),
    );
    fails_naming(
        &["simulate", "--motion", &s(&unknown)],
        &["unknown.json", "names[3]", "LHipTwist"],
    );

    let mut with_null = rows(&pose, 3);
    with_null[1][4] = Value::Null;
    let null = write(&dir, "null.json", &motion(&names, &with_null, &times));
    fails_naming(
        &["simulate", "--motion", &s(&null)],
        &["null.json", "angles"],
    );

    let backwards = write(
        &dir,
        "backwards.json",
        &motion(&names, &rows(&pose, 3), &[0.0, 0.2, 0.1]),
    );
    fails_naming(
        &["simulate", "--motion", &s(&backwards)],
        &["backwards.json", "times_s[2]", "0.1"],
    );

    let mut beyond = rows(&pose, 3);
    beyond[2][17] = json!(0.0); // LElbowRoll's range is [-1.54462, -0.0349066] rad.
    let limit = write(&dir, "limit.json", &motion(&names, &beyond, &times));
    fails_naming(
        &["simulate", "--motion", &s(&limit)],
        &[
            "limit.json",
            "angles[2][17]",
            "LElbowRoll",
            "0 rad",
            "limits",
        ],
    );

    let nan_text = dir.join("nan.json");
    std::fs::write(
        &nan_text,
        "{\"names\": [\"HeadYaw\"], \"times\": [0], \"angles\": [[NaN]]}",
    )
    .unwrap();
    fails_naming(
        &["simulate", "--motion", &s(&nan_text)],
        &["nan.json", "not valid JSON"],
    );

    let good = write(&dir, "good.json", &motion(&names, &rows(&pose, 3), &times));
    fails_naming(
        &["simulate", "--motion", &s(&good), "--friction=-1"],
        &["friction", "-1"],
    );
    fails_naming(
        &["simulate", "--motion", &s(&good), "--friction", "x"],
        &["--friction", "\"x\""],
    );
    fails_naming(
        &["simulate", "--motion", &s(&good), "--cycles", "0"],
        &["--cycles"],
    );
    fails_naming(
        &["simulate", "--motion", &s(&good), "--engine-servo-gain=-5"],
        &["--engine-servo-gain", "position_gain_per_effort", "-5"],
    );
    fails_naming(
        &["simulate", "--motion", &s(&good), "--armature=-0.1"],
        &["--armature", "servo.armature_kg_m2", "-0.1"],
    );
    fails_naming(
        &["simulate", "--motion", &s(&dir.join("none.json"))],
        &["none.json"],
    );
}

/// `run` refuses a bad physics flag before designing anything (it makes no output folder, which
/// comes before the design), with the check skipped too; `--armature`, which the engine needs
/// for robots like Romeo, is one of them.
#[test]
fn run_refuses_a_bad_physics_flag_before_the_design() {
    let dir = temp_dir("run-bad-physics");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    for (flags, needles) in [
        (
            &["--armature=-0.1"][..],
            &["servo.armature_kg_m2", "-0.1"][..],
        ),
        (
            &["--armature=2", "--no-simulate"][..],
            &["servo.armature_kg_m2", "2"][..],
        ),
        (&["--effort-scale=0"][..], &["effort_scale", "0"][..]),
        (&["--time-step=1"][..], &["time_step_s", "1"][..]),
        (
            &["--solver-iterations=0"][..],
            &["solver_iterations", "0"][..],
        ),
        (&["--sim-friction=x"][..], &["--sim-friction", "\"x\""][..]),
        (&["--sim-cycles=0"][..], &["--sim-cycles 0"][..]),
    ] {
        let mut args = vec!["run", "--out", out];
        args.extend_from_slice(flags);
        fails_naming(&args, needles);
        assert!(
            !std::path::Path::new(out).exists(),
            "{flags:?}: an output folder was made"
        );
    }
}

#[test]
fn run_plays_its_cycle_in_the_engine_and_writes_sim_json() {
    let dir = temp_dir("run");
    let out = dir.join("out");
    let output = run(&[
        "run",
        "--out",
        out.to_str().unwrap(),
        "--sim-cycles",
        "1",
        "--sim-friction",
        "0.7",
        "--max-evaluations",
        "2000",
    ]);
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        text.contains("physics check (rapier, 1 cycles at 1 frictions"),
        "{text}"
    );
    let sim: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sim.json")).unwrap()).unwrap();
    let r = &sim["runs"][0];
    // The plan travelled with cycle.json: a predicted distance and the plan's root path.
    assert!(
        r["summary"]["predicted_forward_per_cycle_m"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(
        r["planned_root_path"]["x_m"]
            .as_array()
            .is_some_and(|x| !x.is_empty())
    );
    let stroke = r["segments"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "stroke")
        .unwrap();
    assert!(
        !stroke["slip"].as_array().unwrap().is_empty(),
        "the stroke's supports are measured"
    );

    // The optimization validated in physics: both strokes predicted and measured.
    assert!(text.contains("the optimization in physics"), "{text}");
    let validation: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stroke-torque.json")).unwrap())
            .unwrap();
    assert_eq!(validation["passed"], true, "{validation}");
    assert_eq!(validation["friction"], 0.7);
    for gait in ["optimized", "best_nominal"] {
        let g = &validation[gait];
        let joints = g["joints"].as_array().unwrap();
        assert_eq!(joints.len(), 8, "{g}");
        for (field, total) in [
            (
                "predicted_quasi_static_n2m2s",
                "predicted_quasi_static_n2m2s",
            ),
            ("measured_physics_n2m2s", "measured_physics_n2m2s"),
        ] {
            // The total is the weighted sum of its joints.
            let sum: f64 = joints
                .iter()
                .map(|j| j["weight_in_sum"].as_f64().unwrap() * j[field].as_f64().unwrap())
                .sum();
            let total = g[total].as_f64().unwrap();
            assert!(total > 0.0 && (sum - total).abs() <= 1e-12 * total, "{g}");
        }
        // The engine and the model measure the same quantity: the same order of magnitude.
        let ratio = g["measured_over_predicted"].as_f64().unwrap();
        assert!((0.25..8.0).contains(&ratio), "{gait}: {ratio}");
    }
    // The optimized stroke's measurement is the one in sim.json (same run, same friction).
    let weight = |name: &str| {
        validation["optimized"]["joints"]
            .as_array()
            .unwrap()
            .iter()
            .find(|j| j["joint"] == name)
            .map_or(0.0, |j| j["weight_in_sum"].as_f64().unwrap())
    };
    let from_sim: f64 = stroke["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| {
            weight(j["joint"].as_str().unwrap())
                * j["torque_squared_integral_per_cycle_n2m2s"]
                    .as_f64()
                    .unwrap()
        })
        .sum();
    let measured = validation["optimized"]["measured_physics_n2m2s"]
        .as_f64()
        .unwrap();
    assert!(
        (from_sim - measured).abs() <= 1e-12 * measured,
        "{from_sim} vs {measured}"
    );

    // The searched elbow distance in physics: the chosen cycle's run is the physics check's at
    // the validation friction, and the default distance's cycle was played beside it.
    let gait: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("gait.json")).unwrap()).unwrap();
    let record: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("elbow-distance.json")).unwrap())
            .unwrap();
    assert_eq!(record["chosen_elbow_distance_m"], gait["elbow_distance_m"]);
    assert_eq!(
        record["candidates"],
        gait["elbow_distance_search"]["candidates"]
    );
    let physics = &record["physics"];
    assert_eq!(physics["chosen"]["friction_coefficient"], 0.7);
    assert_eq!(physics["chosen"]["cycles"], 1);
    assert_eq!(
        physics["chosen"]["forward_per_cycle_m"],
        r["summary"]["forward_per_cycle_m"]
    );
    assert_eq!(physics["default"]["friction_coefficient"], 0.7);
    assert!(
        physics["default"]["predicted_forward_per_cycle_m"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(
        text.contains("elbow distance in physics (friction 0.7)"),
        "{text}"
    );
}

#[test]
fn table_by_the_settle_method_holds_each_pose_in_the_engine() {
    let dir = temp_dir("settle");
    let out = dir.join("settled.csv");
    let output = run(&[
        "table",
        "--method",
        "settle",
        "--theta3",
        "20:20:5",
        "--theta4",
        "-7.5:-7.5:5",
        "--alpha=-60:-60:5",
        "--friction",
        "0.7",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        text.contains("settled torque table: 1 poses (1 reachable)"),
        "{text}"
    );
    // At rest the engine's torques are one of the statically consistent sets.
    let line = text
        .lines()
        .find(|l| l.contains("consistency of the settled torques"))
        .unwrap();
    let median: f64 = line
        .split("median ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    assert!(median < 0.01, "{line}");
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("crawlgait settle")
    );
    let bad = run(&["table", "--method", "shake", "--out", out.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
}

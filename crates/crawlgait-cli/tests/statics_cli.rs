//! `crawlgait statics` end to end (issue 15): our own torques claimed back are consistent, a
//! moved one is not, bad claims exit with code 2 and name the flag and joint.

use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_crawlgait");
const CENTRE: [&str; 6] = ["--theta3", "20", "--theta4", "-7.5", "--alpha", "-60"];

fn run(extra: &[&str]) -> Output {
    let mut args = vec!["statics"];
    args.extend(CENTRE);
    args.extend(extra);
    Command::new(BIN)
        .args(&args)
        .output()
        .unwrap_or_else(|e| panic!("could not run {BIN}: {e}"))
}

fn json(extra: &[&str]) -> Value {
    let mut args = vec!["--json"];
    args.extend(extra);
    let output = run(&args);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("JSON")
}

#[test]
fn our_own_torques_claimed_back_are_consistent_and_a_moved_one_is_not() {
    let ours = json(&[]);
    let torques = &ours["min_effort"]["torques_nm"];
    let joints = ["RAnklePitch", "RKneePitch", "RHipPitch", "RShoulderPitch"];
    let claim = |shift: f64| {
        joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let t = torques[j].as_f64().unwrap() + if i == 1 { shift } else { 0.0 };
                format!("{j}={t:.17}")
            })
            .collect::<Vec<_>>()
            .join(",")
    };
    let same = json(&["--torques", &claim(0.0)]);
    let distance = same["consistency"]["distance_nm"].as_f64().unwrap();
    assert!(distance < 1e-5, "{distance}");
    assert_eq!(same["consistency"]["claims"].as_array().unwrap().len(), 4);
    assert_eq!(
        same["consistency"]["contact_forces"]
            .as_array()
            .unwrap()
            .len(),
        8
    );
    // The knee moved by 1 N m: the right toe force cannot follow both knee and hip and ankle.
    let moved = json(&["--torques", &claim(1.0)]);
    let distance = moved["consistency"]["distance_nm"].as_f64().unwrap();
    assert!(distance > 0.05 && distance <= 1.0 + 1e-9, "{distance}");
}

#[test]
fn bad_claims_exit_with_code_2() {
    for (torques, needle) in [
        ("RKneePitch", "expected JOINT=NM"),
        ("Nose=1", "unknown joint 'Nose'"),
        ("RKneePitch=abc", "not a number"),
        ("RHipYawPitch=1", "LHipYawPitch"),
        ("RKneePitch=1,RKneePitch=2", "twice"),
        ("RKneePitch=inf", "RKneePitch"),
    ] {
        let output = run(&["--torques", torques]);
        assert_eq!(output.status.code(), Some(2), "{torques}");
        let message = String::from_utf8_lossy(&output.stderr);
        assert!(
            message.contains(needle) && message.contains("--torques"),
            "{torques}: {message}"
        );
    }
}

//! Helpers shared by the CLI's end-to-end test files (`cli.rs`, `optimize.rs`).

// Each test file uses its own part of the helpers.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

pub const BIN: &str = env!("CARGO_BIN_EXE_crawlgait");
/// The elbow-distance cache of the tests' runs (kept out of the user's).
pub const CACHE: &str = concat!(env!("CARGO_TARGET_TMPDIR"), "/crawlgait-cache");
pub const NAO_URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../crawlgait-core/robots/nao.urdf"
);
pub const NAO_PROFILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../crawlgait-core/profiles/nao.toml"
);

/// The grid centre of the seed's Table 1 (degrees).
pub const CENTRE: [&str; 6] = ["--theta3", "20", "--theta4", "-7.5", "--alpha", "-60"];

/// The NAOqi leg and arm joints.
pub const LEG_AND_ARM_JOINTS: [&str; 24] = [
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

pub fn run(args: &[&str]) -> Output {
    match Command::new(BIN)
        .env("CRAWLGAIT_CACHE_DIR", CACHE)
        .args(args)
        .output()
    {
        Ok(output) => output,
        Err(e) => panic!("could not run {BIN}: {e}"),
    }
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Runs and expects success; returns stdout.
pub fn succeed(args: &[&str]) -> String {
    let output = run(args);
    assert!(
        output.status.success(),
        "{args:?} failed: {}",
        stderr(&output)
    );
    stdout(&output)
}

/// Runs and expects exit code 2 with every `needles` in the message; returns stderr.
pub fn fail(args: &[&str], needles: &[&str]) -> String {
    let output = run(args);
    assert_eq!(
        output.status.code(),
        Some(2),
        "{args:?}: {}",
        stderr(&output)
    );
    let message = stderr(&output);
    for needle in needles {
        assert!(
            message.contains(needle),
            "{args:?}: message lacks {needle:?}:\n{message}"
        );
    }
    message
}

pub fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}):\n{text}"))
}

pub fn number(value: &Value) -> f64 {
    value
        .as_f64()
        .unwrap_or_else(|| panic!("not a number: {value}"))
}

/// A scratch folder for one test, removed when dropped.
pub struct Scratch(PathBuf);

impl Scratch {
    pub fn new(test: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("crawlgait-cli-{}-{test}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

pub fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

pub fn pose_json(extra: &[&str]) -> Value {
    let mut args = vec!["pose", "--json"];
    args.extend(CENTRE);
    args.extend(extra);
    json(&succeed(&args))
}

/// A coarse torque table (theta3 every 10, theta4 every 15, alpha every 10 deg) and a small
/// budget: `optimize` in a second or two.
pub const QUICK_OPTIMIZE: [&str; 9] = [
    "optimize",
    "--theta3",
    "-5:45:10",
    "--theta4",
    "-30:15:15",
    "--alpha",
    "-90:-30:10",
    "--max-evaluations",
    "400",
];

//! Issue #16: `crawlgait pose --batch` (many poses, one JSON object per line) and the on-disk
//! cache of the default elbow distance and its body clearance.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_crawlgait");
const NAO_URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../crawlgait-core/robots/nao.urdf"
);
const NAO_PROFILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../crawlgait-core/profiles/nao.toml"
);

/// A fresh directory under the tests' scratch space.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("pose-batch-{name}"));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_in(cache: &Path, args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(BIN)
        .env("CRAWLGAIT_CACHE_DIR", cache)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("could not run {BIN}: {e}"));
    if let (Some(text), Some(mut input)) = (stdin, child.stdin.take()) {
        input.write_all(text.as_bytes()).unwrap();
    }
    drop(child.stdin.take());
    child.wait_with_output().unwrap()
}

fn ok_stdout(output: &Output) -> String {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn json_lines(text: &str) -> Vec<Value> {
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

/// Each batch line is the single pose's JSON (less the model-wide fields), in input order, with
/// its own d_e when the line gives one; an unreachable pose is a result line, not a failure.
#[test]
fn batch_lines_match_single_poses() {
    let cache = scratch("match");
    let input = "theta3_deg,theta4_deg,alpha_deg,elbow_distance_m\n\
                 20,-7.5,-60\n\
                 # d_e given on the line\n\
                 45,15,-90,0.38\n\
                 {\"theta3_deg\": -5, \"theta4_deg\": -30, \"alpha_deg\": -30}\n\
                 20,-7.5,-60,5.0\n";
    let lines = json_lines(&ok_stdout(&run_in(
        &cache,
        &["pose", "--batch", "-"],
        Some(input),
    )));
    assert_eq!(lines.len(), 4);
    let single = |args: &[&str]| -> Value {
        let mut all = vec!["pose", "--json"];
        all.extend_from_slice(args);
        serde_json::from_str(&ok_stdout(&run_in(&cache, &all, None))).unwrap()
    };
    let cases: [(&[&str], usize); 3] = [
        (&["--theta3", "20", "--theta4", "-7.5", "--alpha", "-60"], 2),
        (
            &[
                "--theta3",
                "45",
                "--theta4",
                "15",
                "--alpha",
                "-90",
                "--elbow-distance",
                "0.38",
            ],
            4,
        ),
        (&["--theta3", "-5", "--theta4", "-30", "--alpha", "-30"], 5),
    ];
    for ((args, line), batch) in cases.iter().zip(&lines) {
        let mut expected = single(args);
        for model_wide in [
            "robot",
            "profile",
            "reachable_elbow_distance_m",
            "elbow_distance_choice",
        ] {
            expected.as_object_mut().unwrap().remove(model_wide);
        }
        expected["line"] = (*line).into();
        assert_eq!(*batch, expected, "{args:?}");
    }
    // d_e 5 m: out of reach, reported on its line.
    assert_eq!(lines[3]["line"], 6);
    assert!(
        lines[3]["error"].as_str().unwrap().contains("reach"),
        "{}",
        lines[3]
    );
}

#[test]
fn a_malformed_batch_line_is_exit_code_2_naming_file_and_line() {
    let cache = scratch("malformed");
    let file = cache.join("poses.csv");
    std::fs::write(&file, "20,-7.5,-60\n20,-7.5\n").unwrap();
    let output = run_in(&cache, &["pose", "--batch", file.to_str().unwrap()], None);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("poses.csv") && stderr.contains("line 2"),
        "{stderr}"
    );
    assert!(output.stdout.is_empty());
    let output = run_in(&cache, &["pose", "--batch", "-", "--theta3", "1"], Some(""));
    assert_eq!(output.status.code(), Some(2));
}

fn choice_of(cache: &Path, extra: &[&str]) -> Value {
    let mut args = vec![
        "pose", "--json", "--theta3", "20", "--theta4", "-7.5", "--alpha", "-60",
    ];
    args.extend_from_slice(extra);
    let value: Value = serde_json::from_str(&ok_stdout(&run_in(cache, &args, None))).unwrap();
    value["elbow_distance_choice"].clone()
}

fn entries(cache: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(cache)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".json"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// The cache gives the computed answer bit for bit, survives corrupt entries, keys on the model
/// (a changed profile is another entry) and can be turned off.
#[test]
fn the_elbow_distance_cache_is_exact_and_keyed_on_the_model() {
    let cache = scratch("cache");
    let computed = choice_of(&cache, &[]);
    let names = entries(&cache);
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(names.iter().any(|n| n.starts_with("elbow-distance-")));
    assert!(names.iter().any(|n| n.starts_with("body-clearance-")));
    assert_eq!(choice_of(&cache, &[]), computed);
    // Corrupt entries are recomputed, the same numbers.
    for name in &names {
        std::fs::write(cache.join(name), "{not json").unwrap();
    }
    assert_eq!(choice_of(&cache, &[]), computed);
    // The Nao from its files is the same model: the same entries.
    assert_eq!(
        choice_of(&cache, &["--robot", NAO_URDF, "--profile", NAO_PROFILE]),
        computed
    );
    assert_eq!(entries(&cache).len(), 2);
    // Another profile (forearm radius changed): new entries, another d_e.
    let profile = std::fs::read_to_string(NAO_PROFILE).unwrap();
    let radius_line = profile
        .lines()
        .find(|l| l.trim_start().starts_with("forearm_radius_m"))
        .unwrap();
    let radius: f64 = radius_line
        .split('=')
        .nth(1)
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let other = cache.join("other.toml");
    std::fs::write(
        &other,
        profile.replace(
            radius_line,
            &format!("forearm_radius_m = {}", radius + 0.002),
        ),
    )
    .unwrap();
    let other_choice = choice_of(&cache, &["--profile", other.to_str().unwrap()]);
    assert_eq!(entries(&cache).len(), 4);
    assert_ne!(
        other_choice["elbow_distance_m"],
        computed["elbow_distance_m"]
    );
    // Off: nothing written, the same answer.
    let off = run_in(
        Path::new(""),
        &[
            "pose", "--json", "--theta3", "20", "--theta4", "-7.5", "--alpha", "-60",
        ],
        None,
    );
    let value: Value = serde_json::from_str(&ok_stdout(&off)).unwrap();
    assert_eq!(value["elbow_distance_choice"], computed);
}

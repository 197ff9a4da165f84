//! `crawlgait run --config`: precedence (defaults < file < flags), the settings written beside
//! the outputs repeat the run bit for bit, and bad config files exit 2 naming file, key, value.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_crawlgait");
/// The elbow-distance cache of the tests' runs (kept out of the user's).
const CACHE: &str = concat!(env!("CARGO_TARGET_TMPDIR"), "/crawlgait-cache");
const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/crawlgait.toml");

/// A coarse grid and a small budget keep each run to a few seconds.
const QUICK: [&str; 8] = [
    "--theta3",
    "-5:45:10",
    "--theta4",
    "-30:15:15",
    "--alpha",
    "-90:-30:10",
    "--max-evaluations",
    "300",
];

fn run(args: &[&str]) -> Output {
    match Command::new(BIN)
        .env("CRAWLGAIT_CACHE_DIR", CACHE)
        .args(args)
        .output()
    {
        Ok(output) => output,
        Err(e) => panic!("could not run {BIN}: {e}"),
    }
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn succeed(args: &[&str]) {
    let output = run(args);
    assert!(
        output.status.success(),
        "{args:?} failed: {}",
        stderr(&output)
    );
}

/// Runs and expects exit code 2, no panic, and every `needles` in the message.
fn fail(args: &[&str], needles: &[&str]) -> String {
    let output = run(args);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {message}");
    assert!(!message.contains("panicked"), "{args:?}: {message}");
    for needle in needles {
        assert!(
            message.contains(needle),
            "{args:?}: message lacks {needle:?}:\n{message}"
        );
    }
    message
}

/// A scratch folder for one test, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("crawlgait-config-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    /// Writes `text` to `name` and returns its path.
    fn file(&self, name: &str, text: &str) -> PathBuf {
        let path = self.path(name);
        std::fs::write(&path, text).unwrap();
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Every file of a folder by name.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|entry| {
            let entry = entry.unwrap();
            (
                entry.file_name().to_string_lossy().into_owned(),
                std::fs::read(entry.path()).unwrap(),
            )
        })
        .collect()
}

fn gait_json(bytes: &[u8]) -> Value {
    let mut value: Value = serde_json::from_slice(bytes).unwrap();
    // The numbers that are not a function of the settings: the wall-clock times.
    value["optimizer"]
        .as_object_mut()
        .unwrap()
        .remove("elapsed_s");
    if let Some(search) = value
        .get_mut("elbow_distance_search")
        .and_then(Value::as_object_mut)
    {
        search.remove("timing");
    }
    value
}

fn settings(dir: &Path) -> toml::Table {
    let text = std::fs::read_to_string(dir.join("settings.toml")).unwrap();
    toml::from_str(&text).unwrap_or_else(|e| panic!("settings.toml: {e}\n{text}"))
}

fn key<'a>(table: &'a toml::Table, section: &str, field: &str) -> &'a toml::Value {
    table[section]
        .as_table()
        .and_then(|t| t.get(field))
        .unwrap_or_else(|| panic!("{section}.{field} missing"))
}

#[test]
fn a_run_repeated_from_its_settings_file_gives_the_same_bits() {
    let scratch = Scratch::new("repeat");
    let (first, second) = (scratch.path("first"), scratch.path("second"));
    let mut args = vec![
        "run",
        "--no-simulate",
        "--out",
        s(&first),
        "--seed",
        "3",
        "--rate",
        "40",
    ];
    args.extend_from_slice(&QUICK);
    succeed(&args);
    let settings_path = first.join("settings.toml");
    succeed(&[
        "run",
        "--no-simulate",
        "--config",
        s(&settings_path),
        "--out",
        s(&second),
    ]);
    let (a, b) = (files(&first), files(&second));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the two runs wrote different files"
    );
    for name in [
        "settings.toml",
        "torque-table.bin",
        "torque-table.csv",
        "checks.json",
        "gait.json",
    ] {
        assert!(a.contains_key(name), "{name} not written: {:?}", a.keys());
    }
    for (name, bytes) in &a {
        if name == "gait.json" {
            assert_eq!(gait_json(bytes), gait_json(&b[name]), "gait.json differs");
        } else if name == "report.html" {
            // The same page but for the folder's name in its title.
            let page = |bytes: &[u8], dir: &str| {
                String::from_utf8_lossy(bytes).replace(&format!("crawlgait report: {dir}"), "")
            };
            assert!(
                page(bytes, "first") == page(&b[name], "second"),
                "report.html differs between the two runs"
            );
        } else {
            assert!(bytes == &b[name], "{name} differs between the two runs");
        }
    }
    // Every key is resolved, including the defaults, the seed and the computed elbow distance.
    let used = settings(&first);
    assert_eq!(key(&used, "optimizer", "seed").as_integer(), Some(3));
    assert_eq!(key(&used, "optimizer", "kind").as_str(), Some("cmaes"));
    assert_eq!(key(&used, "robot", "profile").as_str(), Some("nao"));
    // The distance is searched by default, and recorded as such: the search repeats exactly.
    assert_eq!(
        key(&used, "robot", "elbow_distance_m").as_str(),
        Some("auto")
    );
    assert_eq!(key(&used, "cycle", "rate_hz").as_float(), Some(40.0));
    assert_eq!(
        key(&used, "statics", "joint_weights")["LShoulderPitch"].as_float(),
        Some(5.0)
    );
    let gait = gait_json(&a["gait.json"]);
    assert_eq!(gait["settings"]["optimizer"]["seed"], 3);
    assert_eq!(gait["optimizer"]["seed"], 3);
}

#[test]
fn flags_override_the_file_and_the_file_overrides_the_defaults() {
    let scratch = Scratch::new("precedence");
    let config = scratch.file(
        "mine.toml",
        "[optimizer]\nseed = 7\nmax_evaluations = 250\npopulation_size = 6\n\
         [grid]\ntheta3_deg = { min = -5, max = 45, step = 25 }\n\
         [statics]\nfriction_coefficient = 0.8\n\
         [export]\nformats = [\"json\"]\ncycles = 2\n",
    );
    let out = scratch.path("out");
    succeed(&[
        "run",
        "--no-simulate",
        "--config",
        s(&config),
        "--out",
        s(&out),
        "--seed",
        "9",
        "--sigma0",
        "0.1",
        "--theta4",
        "-30:15:15",
        "--alpha",
        "-90:-30:20",
        // A distance whose cycle this coarse grid's gait plays within the joint limits (the
        // search over the 48 poses picks 0.3975 m, whose raise takes an ankle 1 mrad beyond
        // its limit, and the run would exit 1 with its export refused).
        "--elbow-distance",
        "0.4",
    ]);
    let used = settings(&out);
    // Flags win.
    assert_eq!(key(&used, "optimizer", "seed").as_integer(), Some(9));
    assert_eq!(
        key(&used, "grid", "alpha_deg")["step"].as_float(),
        Some(20.0)
    );
    // The file wins over the defaults.
    assert_eq!(
        key(&used, "optimizer", "max_evaluations").as_integer(),
        Some(250)
    );
    assert_eq!(
        key(&used, "grid", "theta3_deg")["step"].as_float(),
        Some(25.0)
    );
    assert_eq!(
        key(&used, "statics", "friction_coefficient").as_float(),
        Some(0.8)
    );
    assert_eq!(key(&used, "export", "cycles").as_integer(), Some(2));
    assert_eq!(
        key(&used, "optimizer", "population_size").as_integer(),
        Some(6)
    );
    assert_eq!(
        key(&used, "optimizer", "initial_step_size").as_float(),
        Some(0.1)
    );
    // The defaults fill the rest.
    assert_eq!(key(&used, "cost", "samples").as_integer(), Some(101));
    assert_eq!(key(&used, "cycle", "rate_hz").as_float(), Some(50.0));
    let gait: Value =
        serde_json::from_slice(&std::fs::read(out.join("gait.json")).unwrap()).unwrap();
    assert_eq!(gait["optimizer"]["seed"], 9);
    assert!(gait["optimizer"]["evaluations"].as_u64().unwrap() <= 250 + 100);
    // CMA-ES's first lambda is the file's population.
    assert_eq!(gait["history"][0]["evaluations"], 6);
    assert_eq!(gait["optimizer"]["population_size"], 6);
    // Only the one format asked for is attempted.
    for other in ["cycle.csv", "cycle.py", "cycle.yaml", "cycle.motion"] {
        assert!(!out.join(other).exists(), "{other} written");
    }
}

#[test]
fn robot_files_are_recorded_by_absolute_path_and_repeat_from_elsewhere() {
    let scratch = Scratch::new("files");
    let config = scratch.file(
        "files.toml",
        "[robot]\nrobot = \"crawlgait-core/robots/nao.urdf\"\n\
         profile = \"crawlgait-core/profiles/nao.toml\"\n",
    );
    let (first, second) = (scratch.path("first"), scratch.path("second"));
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut args = vec![
        "run",
        "--no-simulate",
        "--config",
        s(&config),
        "--out",
        s(&first),
    ];
    args.extend_from_slice(&QUICK);
    let output = Command::new(BIN)
        .env("CRAWLGAIT_CACHE_DIR", CACHE)
        .args(&args)
        .current_dir(&crates)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", stderr(&output));
    let used = settings(&first);
    for (field, ending) in [("robot", "nao.urdf"), ("profile", "nao.toml")] {
        let path = key(&used, "robot", field).as_str().unwrap();
        assert!(
            Path::new(path).is_absolute() && path.ends_with(ending),
            "{field} = {path}"
        );
    }
    // Repeated from another working directory (the test's own), the files are found.
    succeed(&[
        "run",
        "--no-simulate",
        "--config",
        s(&first.join("settings.toml")),
        "--out",
        s(&second),
    ]);
    assert!(
        std::fs::read(first.join("torque-table.bin")).unwrap()
            == std::fs::read(second.join("torque-table.bin")).unwrap()
    );
}

#[test]
fn the_example_file_runs() {
    let scratch = Scratch::new("example");
    let out = scratch.path("out");
    let mut args = vec![
        "run",
        "--no-simulate",
        "--config",
        EXAMPLE,
        "--out",
        s(&out),
    ];
    args.extend_from_slice(&QUICK);
    succeed(&args);
    let used = settings(&out);
    assert_eq!(
        key(&used, "cost", "alpha_start_deg").as_float(),
        Some(-45.0)
    );
}

#[test]
fn bad_config_files_exit_2_naming_the_file_the_key_and_the_value() {
    let scratch = Scratch::new("bad");
    let out = scratch.path("never");
    let missing = scratch.path("missing.toml");
    fail(
        &[
            "run",
            "--no-simulate",
            "--config",
            s(&missing),
            "--out",
            s(&out),
        ],
        &["missing.toml"],
    );
    for (name, text, needles) in [
        (
            "syntax.toml",
            "[cost\nsamples = 3\n",
            &["syntax.toml", "line 1"][..],
        ),
        (
            "typo.toml",
            "[statics]\nfriction = 0.5\n",
            &["typo.toml", "friction", "friction_coefficient"],
        ),
        (
            "section.toml",
            "[optimiser]\nseed = 2\n",
            &["section.toml", "optimiser"],
        ),
        (
            "type.toml",
            "[optimizer]\nseed = \"one\"\n",
            &["type.toml", "seed", "one"],
        ),
        (
            "step.toml",
            "[grid]\ntheta3_deg = { min = 0, max = 40, step = -2.5 }\n",
            &["step.toml: grid.theta3_deg", "-2.5"],
        ),
        (
            "friction.toml",
            "[statics]\nfriction_coefficient = 0.0\n",
            &["friction.toml: statics.friction_coefficient = 0"],
        ),
        (
            "rate.toml",
            "[cycle]\nrate_hz = -10.0\n",
            &["rate.toml", "rate_hz", "-10"],
        ),
        (
            "alpha.toml",
            "[cost]\nalpha_start_deg = -80.0\nalpha_end_deg = -40.0\n",
            &["alpha.toml: cost.alpha_end_deg = -40", "decrease"],
        ),
        (
            "cv.toml",
            "[cost]\nviolation_constant = 1e13\n",
            &["cv.toml: cost.violation_constant", "at most 1e12"],
        ),
        (
            "knots.toml",
            "[cost]\nknots = 99\n",
            &["knots.toml: cost.knots = 99", "between 2 and 64"],
        ),
        (
            "population.toml",
            "[optimizer]\npopulation_size = 1\n",
            &[
                "population.toml: optimizer.population_size = 1",
                "between 2 and",
            ],
        ),
        (
            "sigma.toml",
            "[optimizer]\nkind = \"ga\"\ninitial_step_size = 0.2\n",
            &[
                "sigma.toml: optimizer.initial_step_size = 0.2",
                "cmaes only",
            ],
        ),
        (
            "joint.toml",
            "[statics]\njoint_weights = { LKneeTwist = 2.0 }\n",
            &["statics.joint_weights", "LKneeTwist"],
        ),
    ] {
        let path = scratch.file(name, text);
        fail(
            &[
                "run",
                "--no-simulate",
                "--config",
                s(&path),
                "--out",
                s(&out),
            ],
            needles,
        );
    }
    // A bad flag is named by its flag, over a good file.
    let good = scratch.file("good.toml", "[cycle]\nrate_hz = 50.0\n");
    fail(
        &[
            "run",
            "--no-simulate",
            "--config",
            s(&good),
            "--out",
            s(&out),
            "--rate",
            "0",
        ],
        &["--rate", "rate_hz"],
    );
    fail(
        &[
            "run",
            "--no-simulate",
            "--out",
            s(&out),
            "--formats",
            "json,pdf",
        ],
        &["--formats", "pdf"],
    );
    // Nothing is started, so nothing is written, when the settings are refused before the work.
    assert!(!out.join("torque-table.csv").exists());
}

/// A run that finds no feasible gait (a table corner where every gait leaves the hip's limit)
/// writes everything, prints its summary, and exits 1, saying why; not 0, and not 2 (the input
/// was valid).
#[test]
fn a_run_without_a_feasible_gait_exits_1_after_writing_everything() {
    let scratch = Scratch::new("infeasible");
    let out = scratch.path("out");
    let output = run(&[
        "run",
        "--no-simulate",
        "--no-report",
        "--out",
        out.to_str().unwrap(),
        "--theta3",
        "-30:-25:5",
        "--theta4",
        "35:40:5",
        "--max-evaluations",
        "50",
    ]);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{message}");
    assert!(message.contains("no feasible gait was found"), "{message}");
    assert!(!message.contains("panicked"), "{message}");
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(
        text.contains("INFEASIBLE") && text.contains("done in"),
        "{text}"
    );
    let gait: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("gait.json")).unwrap()).unwrap();
    assert_eq!(gait["optimized"]["feasible"], false);
    assert!(out.join("checks.json").exists() && out.join("settings.toml").exists());
}

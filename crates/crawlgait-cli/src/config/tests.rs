//! Tests of the config file: every flag has a key and every key a flag, each flag sets its own
//! key, the example file is the defaults, the written settings read back equal.

use std::collections::BTreeSet;
use std::path::PathBuf;

use approx::assert_relative_eq;
use clap::{CommandFactory, Parser};

use super::resolve::Origins;
use super::*;
use crate::args::{Cli, Command, RunCommand};

const EXAMPLE: &str = include_str!("../../../../examples/crawlgait.toml");

/// The long flags of `crawlgait run`.
fn run_flags() -> BTreeSet<String> {
    let cli = Cli::command();
    let run = cli
        .get_subcommands()
        .find(|c| c.get_name() == "run")
        .expect("a run subcommand");
    run.get_arguments()
        .filter_map(|a| a.get_long().map(str::to_string))
        .filter(|l| l != "help")
        .collect()
}

/// The field names serde expects in the table at `header` (empty: the top level), read off the
/// "unknown field" error of `deny_unknown_fields`.
fn expected_fields(header: &str) -> Vec<String> {
    let text = if header.is_empty() {
        "__probe__ = 0\n".to_string()
    } else {
        format!("[{header}]\n__probe__ = 0\n")
    };
    let message = match toml::from_str::<RunConfig>(&text) {
        Ok(_) => panic!("[{header}] accepted an unknown field"),
        Err(e) => e.to_string(),
    };
    let expected = message
        .split_once("expected")
        .unwrap_or_else(|| panic!("no expected fields in: {message}"))
        .1;
    expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// Every `section.field` key of the config file.
fn config_keys() -> BTreeSet<String> {
    let mut keys = BTreeSet::new();
    for section in expected_fields("") {
        for field in expected_fields(&section) {
            keys.insert(format!("{section}.{field}"));
        }
    }
    keys
}

#[test]
fn every_run_flag_has_a_key_and_every_key_a_flag() {
    let mut with_keys: BTreeSet<String> = FLAG_KEYS.iter().map(|(f, _)| f.to_string()).collect();
    assert_eq!(with_keys.len(), FLAG_KEYS.len(), "a flag listed twice");
    with_keys.extend(FLAGS_WITHOUT_KEY.iter().map(|f| f.to_string()));
    assert_eq!(
        run_flags(),
        with_keys,
        "the flags of `crawlgait run` and config::FLAG_KEYS differ"
    );
    let listed: BTreeSet<String> = FLAG_KEYS.iter().map(|(_, k)| k.to_string()).collect();
    assert_eq!(listed.len(), FLAG_KEYS.len(), "a key listed twice");
    let keys = config_keys();
    assert!(keys.len() >= 28, "{keys:?}");
    assert_eq!(keys, listed, "the config keys and config::FLAG_KEYS differ");
}

/// A value for each flag that differs from its default.
fn sample_value(flag: &str) -> &'static str {
    match flag {
        "robot" => "Nao",
        "repair-inertia" => "true",
        "shapes-from-inertia" => "true",
        "collada-up-axis" => "z-up",
        "profile" => "nao",
        "elbow-distance" => "0.41",
        "theta3" => "0:40:5",
        "theta4" => "-20:10:5",
        "alpha" => "-80:-40:5",
        "friction" => "0.7",
        "weights" => "LKneePitch=2",
        "parameterization" => "code9",
        "alpha-start" => "-50",
        "alpha-end" => "-85",
        "duration" => "1.5",
        "samples" => "51",
        "knots" => "7",
        "torque-weights" => "1,2,3,4",
        "violation-constant" => "1000",
        "joint-limits" => "false",
        "optimizer" => "ga",
        "seed" => "42",
        "max-evaluations" => "500",
        "population" => "40",
        "sigma0" => "0.15",
        "stroke-duration" => "1.2",
        "cycle-duration" => "3",
        "target-speed" => "0.05",
        "rate" => "100",
        "lift-clearance" => "0.03",
        "min-segment" => "0.4",
        "step-length" => "0.09",
        "respect-velocity-limits" => "false",
        "respect-torque-limits" => "false",
        "max-height" => "0.25",
        "servo-gain" => "10",
        "formats" => "json,csv",
        "cycles" => "2",
        other => panic!("no sample value for --{other}: add one"),
    }
}

fn parse_run(args: &[&str]) -> RunCommand {
    let mut argv = vec!["crawlgait", "run"];
    argv.extend_from_slice(args);
    match Cli::try_parse_from(argv) {
        Ok(Cli {
            command: Command::Run(run),
            ..
        }) => *run,
        Ok(other) => panic!("not run: {other:?}"),
        Err(e) => panic!("{args:?}: {e}"),
    }
}

/// The leaf values of a config as `section.field` -> TOML value.
fn flat(config: &RunConfig) -> BTreeMap<String, toml::Value> {
    let table: toml::Table = toml::from_str(&toml::to_string(config).unwrap()).unwrap();
    let mut out = BTreeMap::new();
    for (section, fields) in table {
        for (field, value) in fields.as_table().unwrap() {
            out.insert(format!("{section}.{field}"), value.clone());
        }
    }
    out
}

#[test]
fn each_flag_sets_its_own_key_and_nothing_else() {
    let defaults = flat(&RunConfig::default());
    for (flag, key) in FLAG_KEYS {
        let args = parse_run(&[&format!("--{flag}"), sample_value(flag)]);
        let mut config = RunConfig::default();
        let set = config.apply_flags(&args).unwrap();
        assert_eq!(
            set,
            BTreeSet::from([key.to_string()]),
            "--{flag} marked the wrong keys"
        );
        let changed: Vec<String> = flat(&config)
            .into_iter()
            .filter(|(k, v)| defaults.get(k) != Some(v))
            .map(|(k, _)| k)
            .collect();
        assert_eq!(
            changed,
            vec![key.to_string()],
            "--{flag} changed other keys"
        );
    }
}

#[test]
fn no_flags_leave_the_defaults_and_the_file_values() {
    let args = parse_run(&[]);
    let mut config = RunConfig::default();
    assert!(config.apply_flags(&args).unwrap().is_empty());
    assert_eq!(config, RunConfig::default());
    let (mut from_file, keys) = RunConfig::parse("[optimizer]\nseed = 7\n").unwrap();
    assert_eq!(keys, BTreeSet::from(["optimizer.seed".to_string()]));
    from_file.apply_flags(&args).unwrap();
    assert_eq!(from_file.optimizer.seed, 7);
    from_file.apply_flags(&parse_run(&["--seed", "9"])).unwrap();
    assert_eq!(from_file.optimizer.seed, 9);
}

#[test]
fn the_example_file_is_the_defaults_and_shows_every_key() {
    let (example, _) = RunConfig::parse(EXAMPLE).unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(example, RunConfig::default());
    for (flag, key) in FLAG_KEYS {
        let field = key.split_once('.').unwrap().1;
        let shown = EXAMPLE.lines().any(|line| {
            let line = line.trim_start_matches(['#', ' ']);
            line.starts_with(&format!("{field} ="))
        });
        assert!(
            shown,
            "examples/crawlgait.toml does not show {key} (--{flag})"
        );
    }
}

#[test]
fn the_default_grid_is_table_1() {
    let grid = RunConfig::default().grid().unwrap();
    let table1 = Grid3::table1();
    for (ours, theirs) in grid.axes().into_iter().zip(table1.axes()) {
        assert_eq!(ours.count, theirs.count);
        assert_relative_eq!(ours.min, theirs.min, max_relative = 1e-15);
        assert_relative_eq!(ours.step, theirs.step, max_relative = 1e-15);
    }
}

#[test]
fn written_settings_read_back_equal_with_every_option_set() {
    let mut config = RunConfig::default();
    config.robot.profile = Some("nao".into());
    config.robot.elbow_distance_m = Some(ElbowDistanceSetting::Metres(
        0.1 + 0.2 + 0.099_815_959_034_919_9,
    ));
    config.cycle.stroke_duration_s = Some(1.0 / 3.0);
    config.cycle.cycle_duration_s = Some(2.345_678_901_234_567);
    config
        .statics
        .joint_weights
        .insert("LKneePitch".into(), 0.1 + 0.2);
    config.optimizer.seed = i64::MAX as u64;
    config.optimizer.population_size = Some(37);
    config.optimizer.initial_step_size = Some(0.1 + 0.2);
    let text = config.to_settings_toml().unwrap();
    assert!(!text.contains("Unset"), "{text}");
    let (back, _) = RunConfig::parse(&text).unwrap();
    // Bit for bit: the floats must round-trip exactly for the run to repeat exactly.
    assert!(back == config, "{back:?}\n!=\n{config:?}");
    let defaults = RunConfig::default().to_settings_toml().unwrap();
    assert!(defaults.contains("Unset"), "{defaults}");
    assert!(defaults.contains("cycle.stroke_duration_s"), "{defaults}");
    // A searched distance is written as such.
    config.robot.elbow_distance_m = Some(ElbowDistanceSetting::Auto);
    let text = config.to_settings_toml().unwrap();
    assert!(text.contains("elbow_distance_m = \"auto\""), "{text}");
    assert!(RunConfig::parse(&text).unwrap().0 == config);
}

/// The file and the flag take the same three forms: metres, `auto` and `middle` (the flag's
/// parser refused `middle`, which its help and the file offered).
#[test]
fn the_elbow_distance_is_metres_auto_or_middle() {
    let (c, _) = RunConfig::parse("[robot]\nelbow_distance_m = \"AUTO\"\n").unwrap();
    assert_eq!(c.robot.elbow_distance_m, Some(ElbowDistanceSetting::Auto));
    let (c, _) = RunConfig::parse("[robot]\nelbow_distance_m = 0.41\n").unwrap();
    assert_eq!(
        c.robot.elbow_distance_m,
        Some(ElbowDistanceSetting::Metres(0.41))
    );
    let m = error_of("[robot]\nelbow_distance_m = \"far\"\n");
    assert!(m.contains("far") && m.contains("auto"), "{m}");
    assert_eq!("auto".parse(), Ok(ElbowDistanceSetting::Auto));
    assert_eq!(" 0.4 ".parse(), Ok(ElbowDistanceSetting::Metres(0.4)));
    assert!("0.4m".parse::<ElbowDistanceSetting>().is_err());
    let (c, _) = RunConfig::parse("[robot]\nelbow_distance_m = \"middle\"\n").unwrap();
    assert_eq!(c.robot.elbow_distance_m, Some(ElbowDistanceSetting::Middle));
    assert_eq!(" Middle".parse(), Ok(ElbowDistanceSetting::Middle));
    for setting in [
        ElbowDistanceSetting::Auto,
        ElbowDistanceSetting::Middle,
        ElbowDistanceSetting::Metres(0.4125),
    ] {
        assert_eq!(setting.to_string().parse(), Ok(setting), "{setting}");
    }
    let m = "far".parse::<ElbowDistanceSetting>().unwrap_err();
    assert!(
        m.contains("far") && m.contains("auto") && m.contains("middle"),
        "{m}"
    );
}

fn error_of(text: &str) -> String {
    match RunConfig::parse(text) {
        Ok(c) => panic!("accepted {text:?}: {c:?}"),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn unknown_keys_and_wrong_types_are_refused_by_name() {
    let m = error_of("[statics]\nfriction = 0.5\n");
    assert!(
        m.contains("friction") && m.contains("friction_coefficient"),
        "{m}"
    );
    let m = error_of("[grid]\ntheta3_deg = { min = 0, max = 10, stpe = 1 }\n");
    assert!(m.contains("stpe"), "{m}");
    let m = error_of("[optimiser]\nseed = 1\n");
    assert!(m.contains("optimiser"), "{m}");
    let m = error_of("[optimizer]\nseed = \"one\"\n");
    assert!(m.contains("seed") || m.contains("line 2"), "{m}");
    let m = error_of("[cycle]\nrate_hz = \"fast\"\n");
    assert!(m.contains("rate_hz") || m.contains("line 2"), "{m}");
    let m = error_of("[cost\n");
    assert!(m.contains("line 1"), "{m}");
}

fn validation_error(file: &str, flags: &[&str]) -> String {
    let (mut config, file_keys) = RunConfig::parse(file).unwrap();
    let flag_keys = config.apply_flags(&parse_run(flags)).unwrap();
    let resolved = Resolved {
        config,
        origins: Origins {
            file: Some(PathBuf::from("my.toml")),
            file_keys,
            flag_keys,
        },
    };
    match resolved.validate() {
        Ok(()) => panic!("accepted {file:?} {flags:?}"),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn out_of_range_values_name_the_key_the_file_and_the_value() {
    for (file, needles) in [
        (
            "[grid]\ntheta3_deg = { min = 0, max = 10, step = -2.5 }\n",
            &["my.toml: grid.theta3_deg", "step = -2.5"][..],
        ),
        (
            "[grid]\nalpha_deg = { min = -30, max = -90, step = 2.5 }\n",
            &["grid.alpha_deg", "min <= max"],
        ),
        (
            "[grid]\ntheta4_deg = { min = 0, max = 10, step = 3 }\n",
            &["grid.theta4_deg", "not an integer"],
        ),
        (
            "[statics]\nfriction_coefficient = 0\n",
            &["my.toml: statics.friction_coefficient = 0"],
        ),
        (
            "[statics]\njoint_weights = { LKneePitch = -1 }\n",
            &["statics.joint_weights", "LKneePitch", "-1"],
        ),
        (
            "[cost]\nalpha_start_deg = -90\nalpha_end_deg = -45\n",
            &["cost.alpha_end_deg", "-45", "decrease"],
        ),
        ("[cost]\nduration_s = -1\n", &["cost.duration_s", "-1"]),
        ("[cost]\nsamples = 1\n", &["cost.samples = 1"]),
        (
            "[cost]\nparameterization = \"cubic\"\n",
            &["cost.parameterization", "cubic"],
        ),
        ("[optimizer]\nkind = \"pso\"\n", &["optimizer.kind", "pso"]),
        (
            "[optimizer]\nmax_evaluations = 0\n",
            &["optimizer.max_evaluations = 0"],
        ),
        ("[cycle]\nrate_hz = 0\n", &["my.toml", "rate_hz", "0"]),
        ("[cycle]\nrate_hz = -50\n", &["my.toml", "rate_hz", "-50"]),
        (
            "[export]\nformats = [\"json\", \"pdf\"]\n",
            &["export.formats", "pdf"],
        ),
        ("[export]\nformats = []\n", &["export.formats"]),
        ("[export]\ncycles = 0\n", &["export.cycles = 0"]),
        (
            "[robot]\nelbow_distance_m = -0.4\n",
            &["robot.elbow_distance_m", "-0.4"],
        ),
    ] {
        let m = validation_error(file, &[]);
        for needle in needles {
            assert!(m.contains(needle), "{file:?}: {m:?} lacks {needle:?}");
        }
    }
}

#[test]
fn a_bad_flag_value_is_named_by_its_flag() {
    let m = validation_error("[cycle]\nrate_hz = 50\n", &["--rate", "-1"]);
    assert!(m.contains("--rate") && m.contains("-1"), "{m}");
    let m = validation_error("", &["--friction", "-0.5"]);
    assert!(m.contains("--friction = -0.5"), "{m}");
    let m = validation_error("[cost]\nalpha_start_deg = -60\n", &["--alpha-end", "-50"]);
    assert!(
        m.contains("--alpha-end = -50") && m.contains("my.toml: cost.alpha_start_deg"),
        "{m}"
    );
    let m = validation_error("", &["--seed", &u64::MAX.to_string()]);
    assert!(m.contains("--seed"), "{m}");
}

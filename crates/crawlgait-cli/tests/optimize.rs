//! `crawlgait optimize` end to end: the baselines and the optimized gait, its trajectory, the
//! optimizer's flags, the elbow distance searched with the gait, and bad inputs.

mod common;

use approx::assert_abs_diff_eq;
use serde_json::Value;

use common::*;

fn optimize_json(extra: &[&str]) -> Value {
    let mut args = QUICK_OPTIMIZE.to_vec();
    args.push("--json");
    args.extend(extra);
    json(&succeed(&args))
}

/// The evaluations at the end of each generation, from the history.
fn evaluations_per_generation(outcome: &Value) -> Vec<u64> {
    outcome["history"]
        .as_array()
        .unwrap_or_else(|| panic!("no history: {outcome}"))
        .iter()
        .map(|g| g["evaluations"].as_u64().unwrap())
        .collect()
}

#[test]
fn optimize_json_reports_torque_cost_and_violations_apart_and_writes_the_gait() {
    let scratch = Scratch::new("optimize");
    let out = scratch.path("gait.json");
    let printed = optimize_json(&["--out", s(&out)]);
    for part in ["nominal", "optimized"] {
        let b = &printed[part];
        assert!(number(&b["torque_cost"]) > 0.0, "{part}: {b}");
        assert!(number(&b["violations"]["total_s"]) >= 0.0, "{part}: {b}");
    }
    // The optimum is never worse than the feasible nominal it starts from (feasibility first,
    // then torque cost).
    assert_eq!(printed["nominal"]["feasible"], true);
    assert_eq!(printed["optimized"]["feasible"], true);
    assert!(
        number(&printed["optimized"]["torque_cost"]) <= number(&printed["nominal"]["torque_cost"])
    );
    let written: Value = json(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(written["parameters"], printed["parameters"]);
    assert_eq!(written["trajectory"], printed["trajectory"]);
    // Unset tuning is recorded as the optimizer's defaults (null).
    assert_eq!(printed["optimizer"]["population_size"], Value::Null);
    check_sampled_trajectory(&printed);
}

/// The sampled closed-chain phase of an `optimize` outcome: 101 samples over [0, 1 s], alpha
/// from -45 to -88 deg by construction and falling throughout, every pose closed with every
/// joint by name, its indicators consistent with the exact re-check, and its first pose the
/// one `crawlgait pose` gives for the same angles.
fn check_sampled_trajectory(outcome: &Value) {
    check_sampled_trajectory_at(outcome, None);
}

/// [`check_sampled_trajectory`] at a given elbow distance (m) instead of the default.
fn check_sampled_trajectory_at(outcome: &Value, elbow_distance: Option<f64>) {
    let t = &outcome["trajectory"];
    let column = |name: &str| -> Vec<f64> {
        t[name]
            .as_array()
            .unwrap_or_else(|| panic!("no trajectory.{name}"))
            .iter()
            .map(number)
            .collect()
    };
    let (times, theta3, theta4, alpha) = (
        column("times_s"),
        column("theta3_rad"),
        column("theta4_rad"),
        column("alpha_rad"),
    );
    assert_eq!(times.len(), 101);
    assert_abs_diff_eq!(times[0], 0.0);
    assert_abs_diff_eq!(times[100], 1.0, epsilon = 1e-12);
    assert_abs_diff_eq!(alpha[0], (-45.0_f64).to_radians(), epsilon = 1e-12);
    assert_abs_diff_eq!(alpha[100], (-88.0_f64).to_radians(), epsilon = 1e-12);
    assert!(column("alpha_rate_rad_s").iter().all(|&r| r < 0.0));
    let names: Vec<&str> = t["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    for joint in LEG_AND_ARM_JOINTS {
        assert!(names.contains(&joint), "{joint} missing from {names:?}");
    }
    let poses = t["poses"].as_array().unwrap();
    assert_eq!(poses.len(), 101);
    let mut beyond_limits = 0;
    for pose in poses {
        assert_eq!(pose["joints_rad"].as_array().unwrap().len(), names.len());
        beyond_limits += usize::from(number(&pose["joint_limit_margin_rad"]) < -1e-9);
    }
    let exact = &outcome["optimized_exact_violations"];
    assert_eq!(beyond_limits == 0, number(&exact["joint_limits_s"]) == 0.0);
    // The first pose, posed on its own.
    let deg = |rad: f64| format!("{}", rad.to_degrees());
    let (t3, t4, a) = (deg(theta3[0]), deg(theta4[0]), deg(alpha[0]));
    let mut args = vec![
        "pose", "--json", "--theta3", &t3, "--theta4", &t4, "--alpha", &a,
    ];
    let d = elbow_distance.map(|d| format!("{d}"));
    if let Some(d) = &d {
        args.extend(["--elbow-distance", d.as_str()]);
    }
    let alone = json(&succeed(&args));
    for (k, name) in names.iter().enumerate() {
        assert_abs_diff_eq!(
            number(&poses[0]["joints_rad"][k]),
            number(&alone["joints"][*name]),
            epsilon = 1e-9
        );
    }
    assert_abs_diff_eq!(
        number(&poses[0]["hip_height_m"]),
        number(&alone["hip_height_m"]),
        epsilon = 1e-9
    );
}

#[test]
fn optimize_searches_the_elbow_distance_with_the_gait() {
    let scratch = Scratch::new("optimize-auto");
    let out = scratch.path("gait.json");
    let outcome = optimize_json(&["--elbow-distance", "auto", "--out", s(&out)]);
    let search = &outcome["elbow_distance_search"];
    let chosen = number(&search["chosen_elbow_distance_m"]);
    assert_eq!(
        outcome["elbow_distance_m"],
        search["chosen_elbow_distance_m"]
    );
    // The reference is the default distance, as `pose` chooses it.
    let pose = pose_json(&[]);
    assert_eq!(search["default_elbow_distance_m"], pose["elbow_distance_m"]);
    let [lo, hi] = [0, 1].map(|i| number(&search["interval_m"][i]));
    let step = number(&search["step_m"]);
    let candidates = search["candidates"].as_array().unwrap();
    assert!(candidates.len() >= 2, "{search}");
    assert!(candidates.len() <= search["lattice_candidates"].as_u64().unwrap() as usize);
    let distances: Vec<f64> = candidates
        .iter()
        .map(|c| number(&c["elbow_distance_m"]))
        .collect();
    for d in &distances {
        assert!(
            *d >= lo - 1e-12 && *d <= hi + 1e-12,
            "{d} outside [{lo}, {hi}]"
        );
        let k = d / step;
        assert!(
            (k - k.round()).abs() < 1e-6,
            "{d} is not a multiple of {step}"
        );
    }
    assert!(distances.windows(2).all(|w| w[0] < w[1]), "{distances:?}");
    // The chosen distance is the best candidate: feasible first, then the fewest unplayable
    // failed checks of its cycle, then torque cost.
    let key = |c: &Value| {
        (
            number(&c["violation_measure"]),
            number(&c["torque_cost_n2m2s"]),
        )
    };
    let rank = |c: &Value| {
        (
            number(&c["violation_measure"]),
            number(&c["cycle_failures"]),
            number(&c["torque_cost_n2m2s"]),
        )
    };
    let best = candidates
        .iter()
        .min_by(|a, b| rank(a).partial_cmp(&rank(b)).unwrap())
        .unwrap();
    assert_eq!(
        best["elbow_distance_m"], search["chosen_elbow_distance_m"],
        "{search}"
    );
    for c in candidates {
        let kinds = &c["cycle_failures_by_kind"];
        // A cycle that could not be built ranks last, with the reason.
        let by_kind: u64 = if kinds["cycle_error"].is_string() {
            u64::MAX
        } else {
            kinds
                .as_object()
                .unwrap()
                .values()
                .map(|v| v.as_u64().unwrap())
                .sum()
        };
        assert_eq!(c["cycle_failures"].as_u64().unwrap(), by_kind, "{c}");
    }
    // The chosen gait is optimized again with the whole budget from the same seed: never worse
    // than its screening.
    let full = &search["chosen"];
    assert!(key(full) <= key(best), "{full} against {best}");
    assert_eq!(
        full["torque_cost_n2m2s"],
        outcome["optimized"]["torque_cost"]
    );
    for side in ["chosen", "default"] {
        assert!(
            number(&search[side]["forward_per_cycle_m"]) > 0.0,
            "{search}"
        );
        assert!(number(&search[side]["speed_m_s"]) > 0.0, "{search}");
    }
    // The gait's poses are those of the chosen distance.
    check_sampled_trajectory_at(&outcome, Some(chosen));
    let written: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(written["elbow_distance_m"], outcome["elbow_distance_m"]);
    assert_eq!(
        written["elbow_distance_search"]["candidates"],
        outcome["elbow_distance_search"]["candidates"]
    );
    // The same search again: the same candidates, to the bit (the timings aside).
    let again = optimize_json(&["--elbow-distance", "auto"]);
    let strip = |v: &Value| -> Vec<(f64, f64, f64)> {
        v["elbow_distance_search"]["candidates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                (
                    number(&c["elbow_distance_m"]),
                    number(&c["torque_cost_n2m2s"]),
                    number(&c["violation_measure"]),
                )
            })
            .collect()
    };
    assert_eq!(strip(&outcome), strip(&again));
    assert_eq!(outcome["parameters"], again["parameters"]);
}

#[test]
fn the_elbow_distance_search_is_refused_where_it_cannot_run() {
    let scratch = Scratch::new("optimize-auto-bad");
    fail(
        &[
            "pose",
            "--theta3",
            "20",
            "--theta4",
            "-7.5",
            "--alpha",
            "-60",
            "--elbow-distance",
            "auto",
        ],
        &["--elbow-distance auto", "optimize", "run", "metres"],
    );
    fail(
        &[
            "table",
            "--elbow-distance",
            "auto",
            "--out",
            s(&scratch.path("t.bin")),
        ],
        &["--elbow-distance auto"],
    );
    fail(
        &["optimize", "--elbow-distance", "car"],
        &["--elbow-distance", "car", "auto"],
    );
    let table = scratch.path("t.bin");
    succeed(&[
        "table",
        "--theta3",
        "-5:45:25",
        "--theta4",
        "-30:15:45",
        "--alpha",
        "-90:-30:30",
        "--out",
        s(&table),
    ]);
    fail(
        &[
            "optimize",
            "--elbow-distance",
            "auto",
            "--table-file",
            s(&table),
        ],
        &["--elbow-distance auto", "--table-file"],
    );
    // A grid no single distance reaches whole.
    fail(
        &[
            "optimize",
            "--elbow-distance",
            "auto",
            "--theta3",
            "-90:90:90",
            "--theta4",
            "-90:90:90",
            "--alpha",
            "-90:-10:40",
        ],
        &[
            "--elbow-distance auto",
            "no toe-to-elbow distance",
            "--theta3",
        ],
    );
}

#[test]
fn the_population_flag_sets_the_ga_population_and_the_cmaes_lambda() {
    // The GA evaluates its first population whole, then every child but the elite
    // (ceil(5% of 20) = 1).
    let ga = optimize_json(&["--optimizer", "ga", "--population", "20"]);
    let steps = evaluations_per_generation(&ga);
    assert_eq!(steps[0], 20);
    assert!(steps.windows(2).all(|w| w[1] - w[0] == 19), "{steps:?}");
    assert_eq!(ga["optimizer"]["population_size"], 20);
    // CMA-ES evaluates lambda points a generation (until a restart doubles it).
    let cmaes = optimize_json(&["--population", "8", "--sigma0", "0.05"]);
    let steps = evaluations_per_generation(&cmaes);
    assert_eq!(&steps[..3], &[8, 16, 24]);
    assert_eq!(cmaes["optimizer"]["initial_step_size"], 0.05);
    // The default population is MATLAB's 200 for more than 5 variables.
    let default = optimize_json(&["--optimizer", "ga"]);
    assert_eq!(evaluations_per_generation(&default)[0], 200);
}

#[test]
fn the_cost_flags_of_optimize_change_the_cost() {
    // C_v scales the penalty of the original code's nominal (outside its table) and nothing
    // else; zero weights on every torque make every torque cost zero.
    let base = optimize_json(&[]);
    let scaled = optimize_json(&["--violation-constant", "7"]);
    let original = |o: &Value| {
        let n = &o["nominal_original_code"];
        (number(&n["penalty"]), number(&n["violations"]["total_s"]))
    };
    let (penalty, seconds) = original(&scaled);
    assert!(seconds > 1.0);
    assert_abs_diff_eq!(penalty, 7.0 * seconds, epsilon = 1e-9);
    assert_eq!(original(&base).1.to_bits(), seconds.to_bits());
    let zero = optimize_json(&["--torque-weights", "0,0,0,0"]);
    assert_abs_diff_eq!(number(&zero["nominal"]["torque_cost"]), 0.0);
    assert_abs_diff_eq!(number(&zero["optimized"]["torque_cost"]), 0.0);
    // Without the joint-limit indicator no joint-limit time is counted.
    let free = optimize_json(&["--joint-limits", "false", "--alpha-start", "-30"]);
    assert_abs_diff_eq!(
        number(&free["nominal_grid_centre"]["violations"]["joint_limits_s"]),
        0.0
    );
    let limited = optimize_json(&["--alpha-start", "-30"]);
    assert!(number(&limited["nominal_grid_centre"]["violations"]["joint_limits_s"]) > 0.0);
}

#[test]
fn the_spline_parameterization_takes_its_knots_and_the_table_range() {
    let outcome = json(&succeed(&[
        "optimize",
        "--json",
        "--theta3",
        "0:40:10",
        "--theta4",
        "-30:15:15",
        "--alpha",
        "-90:-30:10",
        "--max-evaluations",
        "300",
        "--parameterization",
        "spline",
        "--knots",
        "4",
    ]));
    // K knots for theta3 and theta4, K - 2 inner ones for alpha (its ends are pinned).
    assert_eq!(outcome["parameters"].as_array().unwrap().len(), 3 * 4 - 2);
    let p = &outcome["parameterization"];
    assert_eq!(p["kind"], "natural_spline");
    assert_eq!(p["knots"], 4);
    // The bounds are the table's range, as for seed12, not Table 1's.
    assert_abs_diff_eq!(number(&p["theta3_range_rad"][0]), 0.0);
    assert_abs_diff_eq!(
        number(&p["theta3_range_rad"][1]),
        40.0_f64.to_radians(),
        epsilon = 1e-12
    );
}

/// The grid-centre baseline is the centre of the table's own (theta3, theta4) ranges, in the
/// JSON and in the summary, not the seed's Table 1 centre (20, -7.5 deg), which this grid does
/// not hold.
#[test]
fn the_grid_centre_nominal_is_the_centre_of_the_tables_grid() {
    let grid = [
        "--theta3",
        "0:10:5",
        "--theta4",
        "-30:-10:10",
        "--alpha",
        "-90:-30:10",
        "--max-evaluations",
        "200",
    ];
    let outcome = json(&succeed(&[&["optimize", "--json"][..], &grid[..]].concat()));
    let centre = &outcome["nominal_grid_centre"];
    assert_abs_diff_eq!(number(&centre["theta3_deg"]), 5.0, epsilon = 1e-9);
    assert_abs_diff_eq!(number(&centre["theta4_deg"]), -20.0, epsilon = 1e-9);
    let summary = succeed(&[&["optimize"][..], &grid[..]].concat());
    assert!(
        summary.contains("nominal at grid centre (5.0, -20.0)"),
        "{summary}"
    );
}

#[test]
fn bad_optimize_inputs_exit_2_naming_the_flag_or_file() {
    let scratch = Scratch::new("optimize-bad");
    let with = |extra: &[&str]| -> Vec<String> {
        QUICK_OPTIMIZE
            .iter()
            .chain(extra)
            .map(|a| a.to_string())
            .collect()
    };
    for (extra, needles) in [
        (
            &["--population", "1"][..],
            &["--population 1", "between 2 and 1000"][..],
        ),
        (&["--population", "0"], &["--population 0"]),
        (&["--sigma0", "0"], &["--sigma0 0", "between 1e-9 and 1"]),
        (&["--sigma0", "NaN"], &["--sigma0 NaN"]),
        (&["--sigma0", "1.5"], &["--sigma0 1.5"]),
        (&["--sigma0", "1e-300"], &["--sigma0 1e-300"]),
        (&["--population", "-5"], &["--population", "-5"]),
        // CMA-ES's restarts double its lambda 9 times: a smaller cap than the GA's.
        (
            &["--population", "5000"],
            &["--population 5000", "1000 for Cmaes"],
        ),
        (&["--knots", "0"], &["--knots 0"]),
        (&["--knots", "-1"], &["--knots", "-1"]),
        (
            &["--violation-constant", "1e300"],
            &["--violation-constant 1e300"],
        ),
        (
            &["--torque-weights", "NaN,1,1,5"],
            &["--torque-weights", "NaN"],
        ),
        (
            &["--optimizer", "ga", "--sigma0", "0.1"],
            &["--sigma0", "cmaes only"],
        ),
        (&["--optimizer", "simplex"], &["simplex", "ga, cmaes"]),
        (
            &["--violation-constant", "-1"],
            &["--violation-constant -1"],
        ),
        (
            &["--parameterization", "spline", "--knots", "1"],
            &["--knots 1", "2 to 64"],
        ),
        (
            &["--violation-constant", "NaN"],
            &["--violation-constant NaN"],
        ),
        (
            &["--torque-weights", "1,2"],
            &["--torque-weights", "expected 4"],
        ),
        (
            &["--torque-weights", "1,-1,1,5"],
            &["--torque-weights", "weight -1"],
        ),
    ] {
        let args = with(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fail(&args, needles);
    }
    let missing = scratch.path("missing.csv");
    fail(&["optimize", "--table-file", s(&missing)], &["missing.csv"]);
    let corrupt = scratch.path("corrupt.bin");
    std::fs::write(&corrupt, b"not a torque table").unwrap();
    fail(&["optimize", "--table-file", s(&corrupt)], &["corrupt.bin"]);
    // `--table FILE`, as issue #5 spells it, is the same flag.
    fail(&["optimize", "--table", s(&corrupt)], &["corrupt.bin"]);
}

//! `crawlgait run`: the main job. Resolves the settings (defaults < `--config` file < flags),
//! builds the torque table, designs the gait, writes everything into an output folder with the
//! settings it used (`settings.toml`), and prints a summary.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use crawlgait_core::model::nao::EMBEDDED_ROBOTS;

use super::{elbow_search, optimize, setup, stroke_validation};
use crate::args::{CrawlModelChoice, RobotChoice, RunCommand};
use crate::config::ElbowDistanceSetting;
use crate::config::{Resolved, RunConfig, resolve};
use crawlgait_core::gait::cost::CostModel;
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::table::TorqueTable;

use super::gait::CheckedCycle;
use super::optimize::Outcome;

fn new_output_folder() -> Result<PathBuf> {
    for n in 1..10_000 {
        let dir = PathBuf::from(format!("crawlgait-out-{n}"));
        if !dir.exists() {
            return Ok(dir);
        }
    }
    anyhow::bail!("no free crawlgait-out-N folder name in the working directory")
}

/// A robot or profile given as a file is recorded by its absolute path, so that the settings
/// file repeats the run from any working directory; embedded names (`nao`) stay as they are.
fn absolute_if_file(spec: &str) -> String {
    let path = Path::new(spec);
    let embedded = EMBEDDED_ROBOTS
        .iter()
        .any(|name| spec.eq_ignore_ascii_case(name));
    if !embedded && path.is_file() {
        if let Ok(absolute) = std::fs::canonicalize(path) {
            return absolute.to_string_lossy().into_owned();
        }
    }
    spec.to_string()
}

/// The grid axes and the stroke ends that neither the file nor a flag set become the profile's
/// (for a profile without a `[grid]`, the one its feasibility map gave it when it was loaded),
/// so that `settings.toml` records them.
fn profile_defaults(
    resolved: &mut Resolved,
    model: &crawlgait_core::kinematics::crawl_model::CrawlModel,
) -> Result<()> {
    let unset = |key: &str| {
        !resolved.origins.flag_keys.contains(key) && !resolved.origins.file_keys.contains(key)
    };
    let Some(grid) = model.profile.grid else {
        let keys = [
            "grid.theta3_deg",
            "grid.theta4_deg",
            "grid.alpha_deg",
            "cost.alpha_start_deg",
            "cost.alpha_end_deg",
        ];
        if keys.iter().any(|k| unset(k)) {
            setup::default_grid(model)?;
        }
        return Ok(());
    };
    let axis = |[min, max, step]: [f64; 3]| crate::config::AxisDeg { min, max, step };
    let (t3, t4, a, start, end) = (
        unset("grid.theta3_deg"),
        unset("grid.theta4_deg"),
        unset("grid.alpha_deg"),
        unset("cost.alpha_start_deg"),
        unset("cost.alpha_end_deg"),
    );
    let c = &mut resolved.config;
    if t3 {
        c.grid.theta3_deg = axis(grid.theta3_deg);
    }
    if t4 {
        c.grid.theta4_deg = axis(grid.theta4_deg);
    }
    if a {
        c.grid.alpha_deg = axis(grid.alpha_deg);
    }
    if start {
        c.cost.alpha_start_deg = grid.stroke_alpha_deg[0];
    }
    if end {
        c.cost.alpha_end_deg = grid.stroke_alpha_deg[1];
    }
    Ok(())
}

/// Runs the command.
pub fn run(args: &RunCommand) -> Result<()> {
    let started = Instant::now();
    let mut resolved: Resolved = resolve(args)?;
    // The physics check's settings, read and checked now, not after seconds of design (with
    // the check skipped too: a bad value is a mistake either way).
    let (runs, cycles) = super::simulate::physics_settings(
        &args.physics,
        args.sim_friction.as_deref(),
        args.sim_cycles,
        "sim-",
    )?;
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => new_output_folder()?,
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating the output folder {dir:?}"))?;
    // `run` searches the distance unless told otherwise.
    let settings = &resolved.config;
    let choice = CrawlModelChoice {
        robot: RobotChoice {
            robot: settings.robot.robot.clone(),
            repair_inertia: settings.robot.repair_inertia,
            shapes_from_inertia: settings.robot.shapes_from_inertia,
            collada_up_axis: settings.robot.collada_up_axis,
        },
        profile: settings.robot.profile.clone(),
        elbow_distance: Some(
            settings
                .robot
                .elbow_distance_m
                .unwrap_or(ElbowDistanceSetting::Auto),
        ),
    };
    let (loaded, search) = super::load_crawl_model_for_search(&choice).with_context(|| {
        format!(
            "the robot from {}, {} and {}",
            resolved.origins.of("robot.robot"),
            resolved.origins.of("robot.profile"),
            resolved.origins.of("robot.elbow_distance_m")
        )
    })?;
    profile_defaults(&mut resolved, &loaded.model)?;
    let settings = &resolved.config;
    let grid = settings.grid()?;
    let statics = setup::statics_settings_from(
        &loaded.model,
        settings.statics.friction_coefficient,
        &settings.statics.joint_weights,
    )
    .with_context(|| {
        format!(
            "the statics settings from {} and {}",
            resolved.origins.of("statics.friction_coefficient"),
            resolved.origins.of("statics.joint_weights")
        )
    })?;
    // Everything resolved: record it before the work, so that a failed run can be repeated too.
    let mut used: RunConfig = settings.clone();
    used.robot.robot = absolute_if_file(&loaded.robot_spec);
    used.robot.profile = Some(absolute_if_file(&loaded.profile_spec));
    // A searched distance stays `auto` (the search is deterministic: the same settings find the
    // same distance); the chosen one is in gait.json.
    used.robot.elbow_distance_m = Some(if search {
        ElbowDistanceSetting::Auto
    } else {
        ElbowDistanceSetting::Metres(loaded.elbow_distance())
    });
    used.statics.joint_weights = loaded
        .model
        .robot
        .joints()
        .iter()
        .zip(&statics.joint_weights)
        .map(|(joint, &w)| (joint.name.clone(), w))
        .collect();
    let settings_path = dir.join("settings.toml");
    super::write_file(&settings_path, used.to_settings_toml()?.as_bytes())?;

    let table_started = Instant::now();
    let design_with = |c: &crawlgait_core::gait::cost::CostModel, budget: u64| {
        optimize::design(
            c,
            &settings.optimizer.kind,
            settings.optimizer.tuning(),
            settings.optimizer.seed,
            Some(budget),
            search,
        )
    };
    // The chosen design (with the distance searched, the search's choice, and the default
    // distance's design: the reference the physics check plays beside it).
    let (chosen, mut reference_design, search_record) = if search {
        let cost_of =
            |m: &CrawlModel, t: &TorqueTable| setup::cost_model_from(m, t, &settings.cost);
        let inputs = elbow_search::Inputs {
            model: &loaded.model,
            interval: elbow_search::search_interval(&loaded.model, &grid)?,
            grid: &grid,
            statics: &statics,
            cycle: &settings.cycle,
            max_evaluations: settings.optimizer.max_evaluations,
            cost: &cost_of,
            design: &design_with,
            quiet: false,
        };
        let elbow_search::Searched {
            chosen,
            default,
            json,
            text,
        } = elbow_search::search(&inputs)?;
        (chosen, Some(default), Some((json, text)))
    } else {
        let table = setup::build_table_with(&loaded.model, &grid, &statics, false)?;
        let table_s = table_started.elapsed().as_secs_f64();
        let cost = setup::cost_model_from(&loaded.model, &table, &settings.cost)?;
        let outcome = design_with(&cost, settings.optimizer.max_evaluations)?;
        let chosen = elbow_search::Design {
            model: loaded.model.clone(),
            table,
            cost,
            outcome,
            table_s,
            checked: None,
        };
        (chosen, None, None)
    };
    let elbow_search::Design {
        model,
        table,
        cost,
        outcome,
        checked: searched_cycle,
        ..
    } = chosen;
    let model = &model;
    let table_time = table_started.elapsed();
    super::table::write(&table, &dir.join("torque-table.csv"))?;
    super::table::write(&table, &dir.join("torque-table.bin"))?;
    let mut value = optimize::outcome_json(&cost, &outcome);
    let mut text = optimize::outcome_text(&cost, &outcome);
    optimize::add_exact_check(model, &cost, &outcome, &mut value, &mut text)?;
    value["settings"] = serde_json::to_value(&used)?;
    value["elbow_distance_m"] = serde_json::json!(model.chain.elbow_distance);
    if let Some((json, _)) = &search_record {
        value["elbow_distance_search"] = json.clone();
    }
    let gait_path = dir.join("gait.json");
    super::write_file(&gait_path, serde_json::to_string_pretty(&value)?.as_bytes())?;
    println!(
        "crawlgait run on {} (designed in {:.1} s; the whole run's time is the last line)",
        model.robot.name(),
        started.elapsed().as_secs_f64()
    );
    match &search_record {
        Some((_, text)) => {
            print!("{text}");
            println!(
                "  torque table of the chosen d_e: {} poses -> {} (search, tables and \
                 optimizations: {:.2} s)",
                table.poses.len(),
                dir.join("torque-table.csv").display(),
                table_time.as_secs_f64(),
            );
        }
        None => println!(
            "  torque table: {} poses in {:.2} s -> {}",
            table.poses.len(),
            table_time.as_secs_f64(),
            dir.join("torque-table.csv").display()
        ),
    }
    print!("{text}");
    let note = loaded.elbow_distance_note();
    let interval = if search {
        " (searched with the gait)".to_string()
    } else if note.is_empty() {
        " (given)".to_string()
    } else {
        format!(" ({note})")
    };
    println!(
        "  elbow distance {:.4} m{interval}; gait written to {}",
        model.chain.elbow_distance,
        gait_path.display()
    );
    // The search built and checked one cycle of the chosen and the default gaits already.
    let cycle_of =
        |built: Option<CheckedCycle>, model, cost: &CostModel, outcome: &Outcome| match built
            .filter(|_| settings.export.cycles == 1)
        {
            Some(checked) => Ok(checked),
            None => super::gait::checked_cycle(
                model,
                &cost.parameterization,
                &outcome.optimized.result.x,
                &settings.cycle,
                settings.export.cycles,
            ),
        };
    let checked = cycle_of(searched_cycle, model, &cost, &outcome)?;
    print!("{}", super::gait::summary(&checked));
    // With the distance searched: the default distance's cycle, the reference the physics check
    // compares the chosen one with.
    let reference_checked = match reference_design.as_mut() {
        Some(d) if !args.no_simulate => Some(
            cycle_of(d.checked.take(), &d.model, &d.cost, &d.outcome)
                .context("the default elbow distance's cycle")?,
        ),
        _ => None,
    };
    let reference = reference_design.as_ref().zip(reference_checked);
    let written = super::gait::write_exports(&model.robot, &checked, &dir, &settings.formats()?)?;
    println!("  exports in {}: {}", dir.display(), written.join(", "));
    let refused = written.iter().filter(|w| w.contains(" REFUSED: ")).count();
    if !args.no_simulate {
        let inputs = stroke_validation::Inputs {
            model,
            cost: &cost,
            outcome: &outcome,
            cycle_settings: &settings.cycle,
            export_cycles: settings.export.cycles,
            optimized: &checked,
        };
        let played = reference.as_ref().map(|(d, c)| (&d.model, c));
        let compared = physics(&inputs, &checked.trajectory, played, (&runs, cycles), &dir)?;
        if let (Some((json, _)), Some((chosen_run, default_run))) = (&search_record, compared) {
            let (record, line) = elbow_search::physics_record(json, &chosen_run, &default_run);
            println!("{line}");
            let path = dir.join("elbow-distance.json");
            super::write_file(&path, serde_json::to_string_pretty(&record)?.as_bytes())?;
            println!("    -> {}", path.display());
        }
    }
    if !args.no_report {
        super::report::report_line(&dir)?;
    }
    println!(
        "  settings used: {} (repeat with --config)",
        settings_path.display()
    );
    println!("  done in {:.1} s", started.elapsed().as_secs_f64());
    let breakdown = &outcome.optimized.cost;
    if breakdown.violation_measure > 0.0 {
        return Err(crate::Unusable(format!(
            "no feasible gait was found: the best gait violates its constraints (violation \
             measure {:.3e}; see gait.json, \"optimized\".\"violations\"); every file is written, \
             but the gait is not one to play",
            breakdown.violation_measure
        ))
        .into());
    }
    if refused > 0 && refused == written.len() - 1 {
        return Err(crate::Unusable(format!(
            "every export was refused ({refused} of {refused}; the reasons are in the exports \
             line above and in checks.json)"
        ))
        .into());
    }
    Ok(())
}

/// The physics check: the cycle played in the engine at each friction, `sim.json` written, the
/// measured numbers printed beside the predicted ones; and the optimization validated in physics
/// (`stroke-torque.json`), its best nominal stroke's run beside the friction runs (two cores).
///
/// With a `reference` (the default elbow distance's model and cycle, when the distance was
/// searched), that cycle is played too at the validation friction, after the nominal one; the
/// chosen cycle's run at that friction and the reference's are returned. `runs` and `cycles`
/// are the flags' settings ([`super::simulate::physics_settings`]), read before the design.
fn physics(
    inputs: &stroke_validation::Inputs<'_>,
    trajectory: &crawlgait_core::export::Trajectory,
    reference: Option<(&CrawlModel, &super::gait::CheckedCycle)>,
    (runs, cycles): (&[crawlgait_sim::SimSettings], usize),
    dir: &std::path::Path,
) -> Result<Option<(crawlgait_sim::SimReport, crawlgait_sim::SimReport)>> {
    let model = inputs.model;
    let motion = crawlgait_sim::Motion::from_trajectory(trajectory, &model.robot, "cycle.json")
        .context("making the cycle playable in the engine")?;
    let nominal = stroke_validation::nominal_cycle(inputs);
    let chosen = stroke_validation::validation_settings(runs)
        .context("the physics check has no run")?
        .clone();
    let started = std::time::Instant::now();
    let extra = 1 + usize::from(reference.is_some());
    let bar = super::simulate::cycles_bar((runs.len() + extra) * cycles);
    let (reports, (nominal_run, reference_run)) = rayon::join(
        || super::simulate::simulate_all(&model.robot, &motion, runs, cycles, &bar),
        || {
            let nominal_run = match &nominal {
                Ok(c) => stroke_validation::simulate_nominal(model, c, &chosen, cycles, &bar),
                Err(e) => Err(anyhow::anyhow!("{e:#}")),
            };
            let reference_run = reference.map(|(m, c)| {
                stroke_validation::simulate_cycle(
                    m,
                    c,
                    &chosen,
                    cycles,
                    &bar,
                    "the default elbow distance's cycle",
                )
            });
            (nominal_run, reference_run)
        },
    );
    bar.finish_and_clear();
    let file = crawlgait_sim::SimFile::new(reports?);
    let path = dir.join("sim.json");
    super::write_file(&path, serde_json::to_string_pretty(&file)?.as_bytes())?;
    println!(
        "  physics check (rapier, {} cycles at {} frictions, and the best nominal stroke's {} \
         at {}, {:.1} s): {} -> {}",
        cycles,
        file.runs.len(),
        if reference_run.is_some() {
            "and the middle d_e's cycles"
        } else {
            "cycle"
        },
        chosen.friction,
        started.elapsed().as_secs_f64(),
        if file.passed {
            "every condition holds"
        } else {
            "FAILED"
        },
        path.display()
    );
    for r in &file.runs {
        for line in super::simulate::summary_lines(r) {
            println!("    {line}");
        }
    }
    let (value, text) =
        stroke_validation::validate(inputs, &nominal, nominal_run, &file.runs, cycles)?;
    let path = dir.join("stroke-torque.json");
    super::write_file(&path, serde_json::to_string_pretty(&value)?.as_bytes())?;
    print!("{text}");
    println!("    -> {}", path.display());
    let compared = match reference_run {
        None => None,
        Some(run) => {
            let chosen_run = file
                .runs
                .iter()
                .find(|r| r.settings.friction.to_bits() == chosen.friction.to_bits())
                .context("the physics check has no run at the validation friction")?
                .clone();
            Some((chosen_run, run?))
        }
    };
    Ok(compared)
}

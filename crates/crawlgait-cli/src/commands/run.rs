//! `crawlgait run`: the main job. Resolves the settings (defaults < `--config` file < flags),
//! builds the torque table, designs the gait, writes everything into an output folder with the
//! settings it used (`settings.toml`), and prints a summary.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use crawlgait_core::model::nao::EMBEDDED_ROBOTS;

use super::{optimize, setup, stroke_validation};
use crate::args::{CrawlModelChoice, RobotChoice, RunCommand};
use crate::config::{Resolved, RunConfig, resolve};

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

/// Runs the command.
pub fn run(args: &RunCommand) -> Result<()> {
    let started = Instant::now();
    let resolved: Resolved = resolve(args)?;
    let settings = &resolved.config;
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => new_output_folder()?,
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating the output folder {dir:?}"))?;
    let choice = CrawlModelChoice {
        robot: RobotChoice {
            robot: settings.robot.robot.clone(),
        },
        profile: settings.robot.profile.clone(),
        elbow_distance: settings.robot.elbow_distance_m,
    };
    let loaded = super::load_crawl_model(&choice).with_context(|| {
        format!(
            "the robot from {}, {} and {}",
            resolved.origins.of("robot.robot"),
            resolved.origins.of("robot.profile"),
            resolved.origins.of("robot.elbow_distance_m")
        )
    })?;
    let model = &loaded.model;
    let grid = settings.grid()?;
    let statics = setup::statics_settings_from(
        model,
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
    used.robot.elbow_distance_m = Some(loaded.elbow_distance());
    used.statics.joint_weights = model
        .robot
        .joints()
        .iter()
        .zip(&statics.joint_weights)
        .map(|(joint, &w)| (joint.name.clone(), w))
        .collect();
    let settings_path = dir.join("settings.toml");
    super::write_file(&settings_path, used.to_settings_toml()?.as_bytes())?;

    let table_started = Instant::now();
    let table = setup::build_table_with(model, &grid, &statics, false)?;
    let table_time = table_started.elapsed();
    super::table::write(&table, &dir.join("torque-table.csv"))?;
    super::table::write(&table, &dir.join("torque-table.bin"))?;
    let cost = setup::cost_model_from(model, &table, &settings.cost)?;
    let outcome = optimize::design(
        &cost,
        &settings.optimizer.kind,
        settings.optimizer.tuning(),
        settings.optimizer.seed,
        Some(settings.optimizer.max_evaluations),
        false,
    )?;
    let mut value = optimize::outcome_json(&cost, &outcome);
    let mut text = optimize::outcome_text(&cost, &outcome);
    optimize::add_exact_check(model, &cost, &outcome, &mut value, &mut text)?;
    value["settings"] = serde_json::to_value(&used)?;
    let gait_path = dir.join("gait.json");
    super::write_file(&gait_path, serde_json::to_string_pretty(&value)?.as_bytes())?;
    println!(
        "crawlgait run on {} (designed in {:.1} s; the whole run's time is the last line)",
        model.robot.name(),
        started.elapsed().as_secs_f64()
    );
    println!(
        "  torque table: {} poses in {:.2} s -> {}",
        table.poses.len(),
        table_time.as_secs_f64(),
        dir.join("torque-table.csv").display()
    );
    print!("{text}");
    let note = loaded.elbow_distance_note();
    let interval = if note.is_empty() {
        " (given)".to_string()
    } else {
        format!(" ({note})")
    };
    println!(
        "  elbow distance {:.4} m{interval}; gait written to {}",
        model.chain.elbow_distance,
        gait_path.display()
    );
    let checked = super::gait::checked_cycle(
        model,
        &cost.parameterization,
        &outcome.optimized.result.x,
        &settings.cycle,
        settings.export.cycles,
    )?;
    print!("{}", super::gait::summary(&checked));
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
        physics(&inputs, &checked.trajectory, args, &dir)?;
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
fn physics(
    inputs: &stroke_validation::Inputs<'_>,
    trajectory: &crawlgait_core::export::Trajectory,
    args: &RunCommand,
    dir: &std::path::Path,
) -> Result<()> {
    let model = inputs.model;
    let (runs, cycles) = super::simulate::physics_settings(
        &args.physics,
        args.sim_friction.as_deref(),
        args.sim_cycles,
    )?;
    let motion = crawlgait_sim::Motion::from_trajectory(trajectory, &model.robot, "cycle.json")
        .context("making the cycle playable in the engine")?;
    let nominal = stroke_validation::nominal_cycle(inputs);
    let chosen = stroke_validation::validation_settings(&runs)
        .context("the physics check has no run")?
        .clone();
    let started = std::time::Instant::now();
    let bar = super::simulate::cycles_bar((runs.len() + 1) * cycles);
    let (reports, nominal_run) = rayon::join(
        || super::simulate::simulate_all(&model.robot, &motion, &runs, cycles, &bar),
        || match &nominal {
            Ok(c) => stroke_validation::simulate_nominal(model, c, &chosen, cycles, &bar),
            Err(e) => Err(anyhow::anyhow!("{e:#}")),
        },
    );
    bar.finish_and_clear();
    let file = crawlgait_sim::SimFile::new(reports?);
    let path = dir.join("sim.json");
    super::write_file(&path, serde_json::to_string_pretty(&file)?.as_bytes())?;
    println!(
        "  physics check (rapier, {} cycles at {} frictions, and the best nominal stroke's cycle \
         at {}, {:.1} s): {} -> {}",
        cycles,
        file.runs.len(),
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
    Ok(())
}

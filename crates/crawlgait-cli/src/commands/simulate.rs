//! `crawlgait simulate`: a motion file played on the robot in the physics engine, measured.

use anyhow::{Context, Result, bail};
use crawlgait_core::model::RobotModel;
use crawlgait_sim::{Conditions, Motion, SimFile, SimReport, SimSettings, simulate_with_progress};
use rayon::prelude::*;

use super::{load_robot, write_file};
use crate::args::{PhysicsArgs, SimulateCommand};

/// The frictions simulated when none is given: the range the results must hold over.
pub const DEFAULT_FRICTIONS: [f64; 3] = [0.4, 0.7, 1.0];

/// Default number of simulated cycles.
pub const DEFAULT_CYCLES: usize = 20;

/// The settings of each run the flags ask for (one per friction), and the cycle count.
/// `prefix` is what the command's friction and cycle flags start with after `--` (`sim-` for
/// `run`'s `--sim-friction`), for the messages.
pub fn physics_settings(
    args: &PhysicsArgs,
    frictions: Option<&str>,
    cycles: Option<usize>,
    prefix: &str,
) -> Result<(Vec<SimSettings>, usize)> {
    let mut base = SimSettings::default();
    if let Some(s) = args.effort_scale {
        base.effort_scale = s;
    }
    if let Some(dt) = args.time_step {
        base.time_step_s = dt;
    }
    if let Some(g) = args.engine_servo_gain {
        base.servo.position_gain_per_effort = g;
    }
    if let Some(n) = args.solver_iterations {
        base.solver_iterations = n;
    }
    if let Some(a) = args.armature {
        base.servo.armature_kg_m2 = a;
    }
    let frictions = match frictions {
        None => DEFAULT_FRICTIONS.to_vec(),
        Some(text) => text
            .split(',')
            .map(|t| {
                t.trim()
                    .parse::<f64>()
                    .with_context(|| format!("--{prefix}friction: {t:?} is not a number"))
            })
            .collect::<Result<Vec<_>>>()?,
    };
    if frictions.is_empty() || frictions.len() > 16 {
        bail!(
            "--{prefix}friction: give 1 to 16 values, not {}",
            frictions.len()
        );
    }
    let cycles = cycles.unwrap_or(DEFAULT_CYCLES);
    if !(1..=10_000).contains(&cycles) {
        bail!("--{prefix}cycles {cycles}: must be 1 to 10,000");
    }
    let runs = frictions
        .into_iter()
        .map(|mu| {
            let mut s = base.clone();
            s.friction = mu;
            s.validate().with_context(|| {
                format!(
                    "--{prefix}friction {mu} / --effort-scale / --time-step / --engine-servo-gain \
                     / --solver-iterations / --armature"
                )
            })?;
            Ok(s)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((runs, cycles))
}

/// A progress bar over `total` simulated cycles (hidden off a terminal or with `--quiet`).
pub fn cycles_bar(total: usize) -> indicatif::ProgressBar {
    crate::progress::bar(
        total as u64,
        "simulating {bar:40} {pos}/{len} cycles {elapsed} (about {eta} left)",
        false,
    )
}

/// Simulates `motion` once per settings, in parallel, each played cycle a step of `bar`.
pub fn simulate_all(
    robot: &RobotModel,
    motion: &Motion,
    runs: &[SimSettings],
    cycles: usize,
    bar: &indicatif::ProgressBar,
) -> Result<Vec<SimReport>> {
    let conditions = Conditions::default();
    runs.par_iter()
        .map(|s| {
            simulate_with_progress(robot, motion, cycles, s, &conditions, &|| bar.inc(1))
                .with_context(|| format!("simulating {} at friction {}", motion.source, s.friction))
        })
        .collect()
}

/// The summary lines of one run.
pub fn summary_lines(r: &SimReport) -> Vec<String> {
    let s = &r.summary;
    let mut lines = vec![format!(
        "friction {:.2}: {:.1} mm per cycle (predicted {}), {:.1} mm/s (predicted {}), \
         sideways {:+.1} mm and heading {:+.2} deg per cycle",
        r.settings.friction,
        1e3 * s.forward_per_cycle_m,
        s.predicted_forward_per_cycle_m
            .map_or("-".to_string(), |d| format!("{:.1}", 1e3 * d)),
        1e3 * s.mean_speed_m_s,
        s.predicted_speed_m_s
            .map_or("-".to_string(), |v| format!("{:.1}", 1e3 * v)),
        1e3 * s.lateral_drift_per_cycle_m,
        s.yaw_drift_per_cycle_rad.to_degrees(),
    )];
    lines.push(format!(
        "  roll {:+.1}..{:+.1} deg, pitch {:+.1}..{:+.1} deg, {}; highest point {:.3} m; \
         most time at a torque limit {:.1} % ({}); {:.1}x real time",
        s.roll_min_rad.to_degrees(),
        s.roll_max_rad.to_degrees(),
        s.pitch_min_rad.to_degrees(),
        s.pitch_max_rad.to_degrees(),
        match s.fall_time_s {
            Some(t) => format!("FELL at t = {t:.2} s"),
            None => "no fall".to_string(),
        },
        s.highest_point_m,
        100.0 * s.max_at_limit_fraction,
        s.max_at_limit_joint,
        s.real_time_factor,
    ));
    let failed: Vec<String> = r
        .criteria
        .iter()
        .filter(|c| !c.passed)
        .map(|c| format!("{} = {:.4} (limit {:.4})", c.name, c.value, c.limit))
        .collect();
    lines.push(if failed.is_empty() {
        "  every condition holds".to_string()
    } else {
        format!("  FAILED: {}", failed.join("; "))
    });
    lines
}

/// Runs `crawlgait simulate`.
pub fn run(args: &SimulateCommand) -> Result<()> {
    let (runs, cycles) =
        physics_settings(&args.physics, args.friction.as_deref(), args.cycles, "")?;
    let mut robot = load_robot(&args.robot)?;
    if let Some(spec) = &args.profile {
        let profile = crawlgait_core::kinematics::profile::RobotProfile::load(spec)
            .with_context(|| format!("loading profile {spec:?}"))?;
        robot = profile.complete_model(&robot).with_context(|| {
            format!(
                "completing robot {:?} with profile {spec:?}",
                args.robot.robot
            )
        })?;
    }
    let motion = Motion::read(&args.motion, &robot)
        .with_context(|| format!("reading motion file {:?}", args.motion))?;
    let bar = cycles_bar(runs.len() * cycles);
    let reports = simulate_all(&robot, &motion, &runs, cycles, &bar);
    bar.finish_and_clear();
    let file = SimFile::new(reports?);
    let json = serde_json::to_string_pretty(&file).context("encoding the measurements")?;
    if let Some(out) = &args.out {
        write_file(out, json.as_bytes())?;
    }
    if args.json {
        println!("{json}");
    } else {
        println!(
            "crawlgait simulate {} on {} ({} cycles of {:.2} s)",
            args.motion.display(),
            robot.name(),
            cycles,
            motion.duration_s()
        );
        for r in &file.runs {
            for line in summary_lines(r) {
                println!("  {line}");
            }
        }
        if let Some(out) = &args.out {
            println!("  measurements written to {}", out.display());
        }
    }
    Ok(())
}

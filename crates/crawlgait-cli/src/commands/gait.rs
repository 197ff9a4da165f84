//! `crawlgait gait`: the whole crawl cycle from a designed gait, checked frame by frame, and
//! exported for the robot. Also used by `crawlgait run`.

use std::path::Path;

use anyhow::{Context, Result, bail};
use crawlgait_core::export::{ExportFormat, JointBounds, Trajectory, export};
use crawlgait_core::gait::checks::{CheckSettings, MotionReport, check_motion};
use crawlgait_core::gait::cycle::{Cycle, CycleSettings, build_cycle};
use crawlgait_core::gait::servo_targets::servo_targets;
use crawlgait_core::gait::spline::{GaitParameterization, Parameterization};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::model::RobotModel;
use serde_json::Value;

use crate::args::GaitCommand;

/// Joint bounds of the robot for the exporters.
pub fn joint_bounds(robot: &RobotModel) -> Vec<JointBounds> {
    robot
        .joints()
        .iter()
        .map(|j| JointBounds {
            name: j.name.clone(),
            lower_rad: j.limits.lower,
            upper_rad: j.limits.upper,
            velocity_rad_s: j.limits.velocity,
        })
        .collect()
}

/// The cycle, its checks and its trajectory.
pub struct CheckedCycle {
    /// The cycle.
    pub cycle: Cycle,
    /// Frame-by-frame checks.
    pub report: MotionReport,
    /// The joint trajectory of `cycles` cycles.
    pub trajectory: Trajectory,
}

/// Builds, repeats and checks the cycle.
pub fn checked_cycle(
    model: &CrawlModel,
    parameterization: &GaitParameterization,
    params: &[f64],
    settings: &CycleSettings,
    cycles: usize,
) -> Result<CheckedCycle> {
    if cycles == 0 || cycles > 1000 {
        bail!("--cycles {cycles}: give 1 to 1000");
    }
    let one = build_cycle(model, parameterization, params, settings)
        .context("building the crawl cycle")?;
    let mut cycle = one.repeat(cycles).context("repeating the cycle")?;
    let report = check_motion(&model.robot, &cycle.frames, &CheckSettings::default())
        .context("checking the motion")?;
    let gain = settings.servo_gain_per_effort;
    if gain > 0.0 {
        let targets = servo_targets(&model.robot, &cycle.frames, &report, gain)
            .context("making the servo targets")?;
        cycle.set_servo_targets(targets, gain)?;
    }
    let trajectory = cycle
        .trajectory(&model.robot)
        .context("sampling the joint trajectory")?;
    Ok(CheckedCycle {
        cycle,
        report,
        trajectory,
    })
}

/// A few lines that say whether the motion may be played.
pub fn summary(c: &CheckedCycle) -> String {
    let r = &c.report;
    let mut s = format!(
        "  cycle: {:.1} mm forward in {:.2} s = {:.1} mm/s; profile height {:.3} m; lowest body point {:.4} m\n",
        c.cycle.forward_distance_m * 1e3,
        c.cycle.duration_s / c.cycle.cycles.max(1) as f64,
        c.cycle.speed_m_s * 1e3,
        r.max_profile_height_m,
        r.lowest_point_m
    );
    if let (Some(m), Some(at)) = (r.min_stability_margin_m, &r.min_stability_margin_at) {
        s += &format!(
            "  minimum static stability margin {:.4} m at t = {:.2} s ({})\n",
            m, at.time_s, at.segment
        );
    }
    if let Some(p) = &r.max_torque_ratio {
        s += &format!(
            "  peak torque {:.0}% of the effort limit ({} at t = {:.2} s, {}; {}, carried by {})\n",
            p.ratio * 100.0,
            p.joint,
            p.time_s,
            p.segment,
            if p.inertia_included {
                "quasi-static + inertial"
            } else {
                "quasi-static"
            },
            p.model.describe()
        );
    }
    if let (true, Some(q)) = (r.inertia_included, &r.max_quasi_static_torque_ratio) {
        s += &format!(
            "  without inertia {:.0}% ({} at t = {:.2} s, {}, carried by {})\n",
            q.ratio * 100.0,
            q.joint,
            q.time_s,
            q.segment,
            q.model.describe()
        );
    }
    // The largest ratio of each segment, in cycle order.
    let mut by_segment: Vec<&crawlgait_core::gait::checks::SegmentTorquePeak> = Vec::new();
    for p in &r.segment_torque_peaks {
        match by_segment.iter_mut().find(|b| b.segment == p.segment) {
            Some(b) if p.ratio > b.ratio => *b = p,
            Some(_) => {}
            None => by_segment.push(p),
        }
    }
    if !by_segment.is_empty() {
        let parts: Vec<String> = by_segment
            .iter()
            .map(|p| format!("{} {:.0}% ({})", p.segment, p.ratio * 100.0, p.joint))
            .collect();
        s += &format!("  peak torque by segment: {}\n", parts.join(", "));
    }
    let m = &r.torque_models;
    if m.planned_contacts < r.frames_checked {
        s += &format!(
            "  torque figures: {} frames on their planned contacts, {} on every body point on \
             the floor, {} by unbounded least squares (cannot be carried), {} unbalanced \
             (checks.json: frame_torques, segment_torque_peaks)\n",
            m.planned_contacts, m.floor_points, m.unbounded_least_squares, m.unbalanced
        );
    }
    if let Some(p) = &r.max_velocity_ratio {
        s += &format!(
            "  peak joint speed {:.0}% of the limit ({} at t = {:.2} s, {})\n",
            p.ratio * 100.0,
            p.joint,
            p.time_s,
            p.segment
        );
    }
    if r.is_ok() {
        s += &format!("  all {} frames pass the checks\n", r.frames_checked);
    } else {
        s += &format!(
            "  WARNING: {} failed checks in {} frames:\n",
            r.violations.len(),
            r.frames_checked
        );
        // Counted by segment and kind, in the order they first occur.
        let mut groups: Vec<(&str, String, usize)> = Vec::new();
        for v in &r.violations {
            let kind = format!("{:?}", v.kind);
            match groups.iter_mut().find(|g| g.0 == v.segment && g.1 == kind) {
                Some(g) => g.2 += 1,
                None => groups.push((v.segment.as_str(), kind, 1)),
            }
        }
        for (segment, kind, count) in &groups {
            s += &format!("    {segment}: {kind} x {count}\n");
        }
        s += "  first ones:\n";
        for v in r.violations.iter().take(5) {
            s += &format!(
                "    t = {:.2} s ({}) {:?} {}: {:.4} (limit {:.4})\n",
                v.time_s, v.segment, v.kind, v.joint_or_point, v.value, v.limit
            );
        }
    }
    s
}

/// Writes `checks.json` and each of `formats` into `dir` (`cycle.<ext>`); a format whose
/// validation fails (e.g. a joint beyond its limit) is refused and reported.
pub fn write_exports(
    robot: &RobotModel,
    c: &CheckedCycle,
    dir: &Path,
    formats: &[ExportFormat],
) -> Result<Vec<String>> {
    let bounds = joint_bounds(robot);
    let mut written = Vec::new();
    let report = serde_json::to_string_pretty(&c.report)?;
    crawlgait_core::io::write_atomic(&dir.join("checks.json"), report.as_bytes())?;
    written.push("checks.json".to_string());
    for &format in formats {
        let path = dir.join(format!("cycle.{}", format.extension()));
        match export(&c.trajectory, &bounds, format, &path) {
            Ok(()) => written.push(
                path.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            ),
            Err(e) => written.push(format!("{} REFUSED: {e}", format.name())),
        }
    }
    Ok(written)
}

/// Runs the command.
pub fn run(args: &GaitCommand) -> Result<()> {
    let loaded = super::load_crawl_model(&args.model)?;
    let text = crawlgait_core::io::read_text(&args.gait)
        .with_context(|| format!("reading {:?}", args.gait))?;
    let value: Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not JSON", args.gait.display()))?;
    let parameterization: GaitParameterization = serde_json::from_value(value.get("parameterization").cloned().unwrap_or(Value::Null))
        .with_context(|| format!("{}: field 'parameterization' missing or malformed (write it with crawlgait optimize --out or crawlgait run)", args.gait.display()))?;
    let params: Vec<f64> =
        serde_json::from_value(value.get("parameters").cloned().unwrap_or(Value::Null))
            .with_context(|| {
                format!(
                    "{}: field 'parameters' missing or not a list of numbers",
                    args.gait.display()
                )
            })?;
    if let Some(bad) = params.iter().find(|x| !x.is_finite()) {
        bail!("{}: parameter {bad} is not finite", args.gait.display());
    }
    // Checked first: the dimension of a malformed parameterization (a knot count near
    // usize::MAX) would overflow.
    parameterization.validate().with_context(|| {
        format!(
            "{}: field 'parameterization' is not valid",
            args.gait.display()
        )
    })?;
    let expected = parameterization.dimension();
    if params.len() != expected {
        bail!(
            "{}: field 'parameters' has {} values; its parameterization takes {expected}",
            args.gait.display(),
            params.len(),
        );
    }
    let settings = CycleSettings {
        rate_hz: args.rate,
        ..CycleSettings::default()
    };
    settings
        .validate()
        .with_context(|| format!("--rate {}", args.rate))?;
    let checked = checked_cycle(
        &loaded.model,
        &parameterization,
        &params,
        &settings,
        args.cycles,
    )?;
    eprint!("{}", summary(&checked));
    let format: ExportFormat = args.format.parse()?;
    export(
        &checked.trajectory,
        &joint_bounds(&loaded.model.robot),
        format,
        &args.out,
    )
    .with_context(|| format!("exporting {} to {:?}", format.name(), args.out))?;
    println!(
        "wrote {} ({}, {} frames)",
        args.out.display(),
        format.name(),
        checked.trajectory.times_s.len()
    );
    Ok(())
}

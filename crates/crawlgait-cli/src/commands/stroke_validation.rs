//! The optimization validated in physics (issue #12 item 9), as the thesis did in V-REP: the
//! optimized stroke and the best nominal stroke, each played in the engine, with the measured
//! weighted torque integral of the stroke beside the quasi-static prediction for the same cycle
//! (see [`crawlgait_core::gait::stroke_torque`]). Part of `crawlgait run`; written to
//! `stroke-torque.json`.

use anyhow::{Context, Result};
use crawlgait_core::gait::cost::CostModel;
use crawlgait_core::gait::cycle::CycleSettings;
use crawlgait_core::gait::stroke_torque::{
    STROKE_SEGMENT, SeedTorqueWeights, predicted_joint_integrals, predicted_stroke_integral,
};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::units::rad_to_deg;
use crawlgait_sim::{Conditions, Motion, SimReport, SimSettings};
use serde_json::{Value, json};

use super::gait::{CheckedCycle, checked_cycle};
use super::optimize::Outcome;

/// The friction the comparison is made at when the physics check played it (else the check's
/// first): the reference friction.
pub const VALIDATION_FRICTION: f64 = 0.7;

/// The measured `J` of a run: each joint's torque-squared integral per cycle over the stroke
/// segments, combined with the seed's weights, per stroke.
pub fn measured_stroke_integral(report: &SimReport, weights: &SeedTorqueWeights) -> Result<f64> {
    anyhow::ensure!(
        report.segments.iter().any(|s| s.name == STROKE_SEGMENT),
        "the simulated motion {} has no {STROKE_SEGMENT:?} segment",
        report.motion
    );
    Ok(
        weights.combine("the measured stroke torque integral", |name| {
            measured_joint(report, name)
        })?,
    )
}

/// The measured torque-squared integral per cycle over the stroke of one joint (the mean over
/// the motion's stroke segments); `None` without a stroke or without the joint.
fn measured_joint(report: &SimReport, name: &str) -> Option<f64> {
    let mut sum = 0.0;
    let mut strokes = 0;
    for s in report.segments.iter().filter(|s| s.name == STROKE_SEGMENT) {
        sum += s
            .joints
            .iter()
            .find(|j| j.joint == name)?
            .torque_squared_integral_per_cycle_n2m2s;
        strokes += 1;
    }
    (strokes > 0).then(|| sum / f64::from(strokes))
}

/// Per joint of `J`: its weight, predicted and measured integral (null where unknown).
fn per_joint(
    weights: &SeedTorqueWeights,
    checked: &CheckedCycle,
    run: Option<&SimReport>,
) -> Value {
    let names = weights.names();
    let predicted = predicted_joint_integrals(
        &checked.report.torque_joints,
        &checked.report.frame_torques,
        &names,
    )
    .ok();
    let rows: Vec<Value> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            json!({
                "joint": name,
                "weight_in_sum": weights.joint_weight(name),
                "predicted_quasi_static_n2m2s": predicted.as_ref().map(|p| p[i]),
                "measured_physics_n2m2s": run.and_then(|r| measured_joint(r, name)),
            })
        })
        .collect();
    Value::Array(rows)
}

/// One stroke's predicted and measured `J`.
fn row(
    label: &str,
    predicted: Result<f64>,
    measured: Result<f64>,
    extra: Value,
) -> (Value, String, Option<(f64, f64)>) {
    let mut value = json!({
        "predicted_quasi_static_n2m2s": predicted.as_ref().ok(),
        "measured_physics_n2m2s": measured.as_ref().ok(),
    });
    let mut text = format!("    {label}: ");
    match (&predicted, &measured) {
        (Ok(p), Ok(m)) => {
            value["measured_over_predicted"] = json!(m / p);
            text += &format!(
                "predicted {p:.4} N^2 m^2 s (quasi-static), measured {m:.4} N^2 m^2 s (physics), \
                 ratio {:.2}\n",
                m / p
            );
        }
        _ => {
            text += "FAILED\n";
        }
    }
    if let Err(e) = &predicted {
        value["predicted_error"] = json!(format!("{e:#}"));
        text += &format!("      prediction failed: {e:#}\n");
    }
    if let Err(e) = &measured {
        value["measured_error"] = json!(format!("{e:#}"));
        text += &format!("      measurement failed: {e:#}\n");
    }
    if let (Value::Object(extra), Value::Object(map)) = (extra, &mut value) {
        map.extend(extra);
    }
    let pair = match (predicted, measured) {
        (Ok(p), Ok(m)) => Some((p, m)),
        _ => None,
    };
    (value, text, pair)
}

/// What the validation needs of the run.
pub struct Inputs<'a> {
    pub model: &'a CrawlModel,
    pub cost: &'a CostModel,
    pub outcome: &'a Outcome,
    pub cycle_settings: &'a CycleSettings,
    pub export_cycles: usize,
    /// The optimized cycle, checked.
    pub optimized: &'a CheckedCycle,
}

/// The optimized cycle's stroke duration (s).
fn stroke_duration(optimized: &CheckedCycle) -> Result<f64> {
    optimized
        .cycle
        .segments
        .iter()
        .find(|s| s.name == STROKE_SEGMENT)
        .map(|s| s.end_s - s.start_s)
        .context("the optimized cycle has no stroke")
}

/// The best nominal stroke's cycle, checked. J is an integral over time: the nominal stroke is
/// played on the optimized one's timing (its stroke and cycle durations), not slowed for its own
/// torques, so that the two differ by their paths only.
pub fn nominal_cycle(inputs: &Inputs<'_>) -> Result<CheckedCycle> {
    let optimized = &inputs.optimized.cycle;
    let nominal_settings = CycleSettings {
        stroke_duration_s: Some(stroke_duration(inputs.optimized)?),
        cycle_duration_s: Some(optimized.duration_s / optimized.cycles as f64),
        respect_torque_limits: false,
        ..inputs.cycle_settings.clone()
    };
    checked_cycle(
        inputs.model,
        &inputs.cost.parameterization,
        &inputs.outcome.best_nominal.parameters,
        &nominal_settings,
        inputs.export_cycles,
    )
    .context("the best nominal stroke's cycle")
}

/// Of the physics check's runs, the one the comparison is made at: friction
/// [`VALIDATION_FRICTION`] when it is played, else the first.
pub fn validation_settings(runs: &[SimSettings]) -> Option<&SimSettings> {
    runs.iter()
        .find(|r| is_validation_friction(r))
        .or_else(|| runs.first())
}

fn is_validation_friction(settings: &SimSettings) -> bool {
    (settings.friction - VALIDATION_FRICTION).abs() < 1e-12
}

/// The best nominal cycle played in the engine with `settings` for `cycles` cycles, each a step
/// of `bar`.
pub fn simulate_nominal(
    model: &CrawlModel,
    nominal: &CheckedCycle,
    settings: &SimSettings,
    cycles: usize,
    bar: &indicatif::ProgressBar,
) -> Result<SimReport> {
    simulate_cycle(
        model,
        nominal,
        settings,
        cycles,
        bar,
        "the best nominal cycle",
    )
}

/// Plays a checked cycle (`what` names it in messages) on `model`'s robot.
pub fn simulate_cycle(
    model: &CrawlModel,
    nominal: &CheckedCycle,
    settings: &SimSettings,
    cycles: usize,
    bar: &indicatif::ProgressBar,
    what: &str,
) -> Result<SimReport> {
    let motion = Motion::from_trajectory(&nominal.trajectory, &model.robot, what)
        .with_context(|| format!("making {what} playable in the engine"))?;
    crawlgait_sim::simulate_with_progress(
        &model.robot,
        &motion,
        cycles,
        settings,
        &Conditions::default(),
        &|| bar.inc(1),
    )
    .with_context(|| format!("simulating {what} at friction {}", settings.friction))
}

/// Compares both strokes' `J`, predicted and measured: the optimized one from the physics
/// check's `runs` (at the validation friction), the nominal one from its cycle and run. Returns
/// the JSON of `stroke-torque.json` and summary lines.
pub fn validate(
    inputs: &Inputs<'_>,
    nominal_checked: &Result<CheckedCycle>,
    nominal_run: Result<SimReport>,
    runs: &[SimReport],
    cycles: usize,
) -> Result<(Value, String)> {
    let Inputs {
        model,
        cost,
        outcome,
        ..
    } = *inputs;
    let weights = SeedTorqueWeights::new(model, cost.settings.weights);
    let optimized_run = runs
        .iter()
        .find(|r| is_validation_friction(&r.settings))
        .or_else(|| runs.first())
        .context("the physics check played no run")?;
    let chosen = &optimized_run.settings;
    let nominal = &outcome.best_nominal;
    let stroke_s = stroke_duration(inputs.optimized)?;

    let opt_report = &inputs.optimized.report;
    let optimized = row(
        "optimized",
        predicted_stroke_integral(
            &opt_report.torque_joints,
            &opt_report.frame_torques,
            &weights,
        )
        .map_err(anyhow::Error::from),
        measured_stroke_integral(optimized_run, &weights),
        json!({ "joints": per_joint(&weights, inputs.optimized, Some(optimized_run)) }),
    );
    let mut joints = Value::Null;
    let (predicted, measured) = match nominal_checked {
        Ok(c) => {
            joints = per_joint(&weights, c, nominal_run.as_ref().ok());
            (
                predicted_stroke_integral(
                    &c.report.torque_joints,
                    &c.report.frame_torques,
                    &weights,
                )
                .map_err(anyhow::Error::from),
                nominal_run.and_then(|r| measured_stroke_integral(&r, &weights)),
            )
        }
        Err(e) => (Err(anyhow::anyhow!("{e:#}")), Err(anyhow::anyhow!("{e:#}"))),
    };
    let best_nominal = row(
        &format!(
            "best nominal ({:.1}, {:.1} deg)",
            rad_to_deg(nominal.theta3_rad),
            rad_to_deg(nominal.theta4_rad)
        ),
        predicted,
        measured,
        json!({
            "theta3_deg": rad_to_deg(nominal.theta3_rad),
            "theta4_deg": rad_to_deg(nominal.theta4_rad),
            "joints": joints,
        }),
    );
    let cost_model_ratio = nominal.cost.torque_cost / outcome.optimized.cost.torque_cost;
    let mut value = json!({
        "stroke_duration_s": stroke_s,
        "quantity": "integral over the stroke of sum_k w_k (tau_k_left^2 + tau_k_right^2) / 2 dt, \
                     per cycle, k = ankle, knee, hip and shoulder pitch",
        "weights": weights.weights,
        "friction": chosen.friction,
        "cycles": cycles,
        "optimized": optimized.0,
        "best_nominal": best_nominal.0,
        "cost_model_torque_ratio_nominal_over_optimized": cost_model_ratio,
    });
    let mut text = format!(
        "  the optimization in physics (friction {}, {} cycles): stroke integral of sum w tau^2 \
         per cycle\n",
        chosen.friction, cycles
    );
    text += &optimized.1;
    text += &best_nominal.1;
    match (optimized.2, best_nominal.2) {
        (Some((po, mo)), Some((pn, mn))) => {
            let predicted_saving = 1.0 - po / pn;
            let measured_saving = 1.0 - mo / mn;
            value["saving_predicted_fraction"] = json!(predicted_saving);
            value["saving_measured_fraction"] = json!(measured_saving);
            value["passed"] = json!(true);
            text += &format!(
                "    saving of the optimized stroke over the best nominal: predicted {:.1} %, \
                 measured {:.1} % (the cost model's torque ratio {:.3}; the thesis measured \
                 4-21.5 % in V-REP)\n",
                100.0 * predicted_saving,
                100.0 * measured_saving,
                cost_model_ratio
            );
        }
        _ => {
            value["passed"] = json!(false);
            text += "    saving: FAILED (a prediction or a measurement failed)\n";
        }
    }
    Ok((value, text))
}

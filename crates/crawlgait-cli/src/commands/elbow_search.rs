//! `--elbow-distance auto` for `optimize` and `run`: the toe-to-elbow distance searched with the
//! gait (the search is the library's [`crawlgait_core::gait::elbow_search`]; this module gives
//! it the evaluation: a table on the full grid per candidate, its cost model and the optimizer).
//!
//! Each candidate's gait is optimized with a fifth of the run's evaluation budget (the
//! screening); the chosen distance's gait is then optimized again with the whole budget, and so
//! is the default distance's, the reference the result is reported against. Each candidate's
//! table is built once (they are kept only while the search runs).

use std::time::Instant;

use anyhow::{Context, Result};
use crawlgait_core::gait::checks::ViolationKind;
use crawlgait_core::gait::cost::CostModel;
use crawlgait_core::gait::cycle::CycleSettings;
use crawlgait_core::gait::elbow_search::{
    ElbowScore, ElbowSearchSettings, lattice, search_elbow_distance,
};
use crawlgait_core::kinematics::crawl_model::{
    CrawlModel, ElbowDistance, reachable_elbow_distance_interval_fast,
};
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::quasi_static::StaticsSettings;
use crawlgait_core::statics::table::TorqueTable;
use serde_json::{Value, json};

use super::gait::CheckedCycle;
use super::optimize::Outcome;
use super::setup;

/// Share of the evaluation budget each candidate's screening optimization gets.
pub const SCREENING_SHARE: u64 = 5;

/// The interval searched: the distances (m) over which every pose of `grid` closes with its
/// joints above the floor, from the grid's extreme poses.
pub fn search_interval(model: &CrawlModel, grid: &Grid3) -> Result<(f64, f64)> {
    let axis = |a: &crawlgait_core::statics::grid::GridAxis| (a.min, a.max(), a.step);
    let spec = ElbowDistance::MiddleOfCommonInterval {
        theta3: axis(&grid.theta3),
        theta4: axis(&grid.theta4),
        alpha: axis(&grid.alpha),
    };
    reachable_elbow_distance_interval_fast(&model.geometry, &spec).with_context(|| {
        format!(
            "--elbow-distance auto: no toe-to-elbow distance reaches every pose of the {}-pose \
             grid; narrow the grid (--theta3, --theta4, --alpha) or give --elbow-distance in metres",
            grid.len()
        )
    })
}

/// What the search needs besides the candidate distance.
pub struct Inputs<'a> {
    /// The model with the default distance (the reference).
    pub model: &'a CrawlModel,
    /// The interval searched (m): where every grid pose is reachable.
    pub interval: (f64, f64),
    /// The table's grid.
    pub grid: &'a Grid3,
    /// The statics of the tables.
    pub statics: &'a StaticsSettings,
    /// The cycle settings for the forward distance per cycle of the chosen and default gaits.
    pub cycle: &'a CycleSettings,
    /// The run's evaluation budget (the chosen and default gaits get all of it).
    pub max_evaluations: u64,
    /// The cost model of a model and its table.
    pub cost: &'a dyn Fn(&CrawlModel, &TorqueTable) -> Result<CostModel>,
    /// The optimizer (baselines and optimized gait) with an evaluation budget.
    pub design: &'a dyn Fn(&CostModel, u64) -> Result<Outcome>,
    /// No progress bar.
    pub quiet: bool,
}

/// One distance's table, cost model and designed gait.
pub struct Design {
    /// The model with this distance.
    pub model: CrawlModel,
    /// Its table.
    pub table: TorqueTable,
    /// Its cost model.
    pub cost: CostModel,
    /// Its gait, optimized with the whole budget.
    pub outcome: Outcome,
    /// Seconds spent building the table.
    pub table_s: f64,
    /// Its gait's cycle, one cycle built and checked with the run's cycle settings (`None` when
    /// it cannot be built: the reason is in the search's record), so that `run` need not build
    /// it again.
    pub checked: Option<CheckedCycle>,
}

/// The search's outcome: the chosen distance's design, the default's, and the record.
pub struct Searched {
    /// The chosen distance.
    pub chosen: Design,
    /// The default distance (the reference).
    pub default: Design,
    /// `elbow_distance_search` of gait.json.
    pub json: Value,
    /// Summary lines.
    pub text: String,
}

/// A candidate's whole cycle: the failed checks that make it unplayable, by kind, its forward
/// distance per cycle (m) and planned speed (m/s); or why no cycle could be built.
type CycleFailures = std::result::Result<CycleRecord, String>;

/// See [`CycleFailures`].
#[derive(Debug, Clone)]
struct CycleRecord {
    kinds: std::collections::BTreeMap<String, u64>,
    forward_per_cycle_m: f64,
    speed_m_s: f64,
    duration_s: f64,
    /// Every failed check, the unplayable ones and the others.
    failed_checks: usize,
    lowest_point_m: f64,
}

impl CycleRecord {
    /// The unplayable failed checks.
    fn failures(&self) -> u64 {
        self.kinds.values().sum()
    }
}

/// The checks that make a cycle unplayable: beyond a joint's position, velocity or torque
/// limit, or a body in the floor. Stability and statics failures are reported, not ranked (the
/// cycle of the embedded Nao has none at any distance).
fn unplayable(kind: ViolationKind) -> bool {
    matches!(
        kind,
        ViolationKind::JointPosition
            | ViolationKind::JointVelocity
            | ViolationKind::Torque
            | ViolationKind::BelowFloor
    )
}

/// Builds and checks one cycle of the candidate's optimized gait.
fn cycle_failures(
    inputs: &Inputs<'_>,
    model: &CrawlModel,
    cost: &CostModel,
    outcome: &Outcome,
) -> CycleFailures {
    failures_of(&one_cycle(inputs, model, cost, outcome))
}

/// The design's gait's cycle (one cycle), built and checked, or why it cannot be.
fn one_cycle(
    inputs: &Inputs<'_>,
    model: &CrawlModel,
    cost: &CostModel,
    outcome: &Outcome,
) -> std::result::Result<CheckedCycle, String> {
    super::gait::checked_cycle(
        model,
        &cost.parameterization,
        &outcome.optimized.result.x,
        inputs.cycle,
        1,
    )
    .map_err(|e| format!("{e:#}"))
}

/// See [`cycle_failures`].
fn failures_of(checked: &std::result::Result<CheckedCycle, String>) -> CycleFailures {
    let checked = checked.as_ref().map_err(Clone::clone)?;
    let mut kinds = std::collections::BTreeMap::new();
    for v in checked
        .report
        .violations
        .iter()
        .filter(|v| unplayable(v.kind))
    {
        let name = serde_json::to_value(v.kind)
            .ok()
            .and_then(|k| k.as_str().map(str::to_string))
            .unwrap_or_else(|| format!("{:?}", v.kind));
        *kinds.entry(name).or_insert(0) += 1;
    }
    Ok(CycleRecord {
        kinds,
        forward_per_cycle_m: checked.cycle.forward_distance_m,
        speed_m_s: checked.cycle.speed_m_s,
        duration_s: checked.cycle.duration_s,
        failed_checks: checked.report.violations.len(),
        lowest_point_m: checked.report.lowest_point_m,
    })
}

/// The failures by kind (or the reason there is no cycle), the forward distance per cycle and
/// the planned speed (null without a cycle).
fn failures_json(f: &CycleFailures) -> (Value, Value, Value) {
    match f {
        Ok(r) => (
            json!(r.kinds),
            json!(r.forward_per_cycle_m),
            json!(r.speed_m_s),
        ),
        Err(e) => (json!({ "cycle_error": e }), Value::Null, Value::Null),
    }
}

/// A candidate kept for the best: its model, table, cost model and table time (s).
type Candidate = (CrawlModel, TorqueTable, CostModel, f64);

fn screening_budget(max_evaluations: u64) -> u64 {
    max_evaluations.div_ceil(SCREENING_SHARE).max(1)
}

fn table_for(inputs: &Inputs<'_>, model: &CrawlModel) -> Result<(TorqueTable, f64)> {
    let started = Instant::now();
    let table = setup::build_table_with(model, inputs.grid, inputs.statics, true)?;
    Ok((table, started.elapsed().as_secs_f64()))
}

/// The forward distance per cycle (m), speed (m/s) and failed checks of a design's optimized
/// gait's cycle, or the reason it cannot be built.
fn cycle_figures(failures: &CycleFailures) -> Value {
    match failures {
        Ok(r) => json!({
            "forward_per_cycle_m": r.forward_per_cycle_m,
            "cycle_duration_s": r.duration_s,
            "speed_m_s": r.speed_m_s,
            "cycle_failures": r.failures(),
            "cycle_failed_checks_all": r.failed_checks,
            "lowest_body_point_m": r.lowest_point_m,
        }),
        Err(e) => json!({ "cycle_error": e }),
    }
}

fn design_json(d: &Design, failures: &CycleFailures) -> Value {
    let b = &d.outcome.optimized.cost;
    let mut v = json!({
        "elbow_distance_m": d.model.chain.elbow_distance,
        "torque_cost_n2m2s": b.torque_cost,
        "violations_s": b.violations.total_s(),
        "violation_measure": b.violation_measure,
        "feasible": b.violation_measure <= 0.0,
        "best_nominal_torque_cost_n2m2s": d.outcome.best_nominal.cost.torque_cost,
    });
    if let (Value::Object(m), Value::Object(c)) = (&mut v, cycle_figures(failures)) {
        m.extend(c);
    }
    v
}

fn design_line(label: &str, v: &Value) -> String {
    let cycle = match (v["forward_per_cycle_m"].as_f64(), v["speed_m_s"].as_f64()) {
        (Some(f), Some(s)) => format!(
            "{:.1} mm per cycle at {:.1} mm/s, {} unplayable failed checks ({} in all)",
            f * 1e3,
            s * 1e3,
            v["cycle_failures"],
            v["cycle_failed_checks_all"]
        ),
        _ => format!(
            "no cycle: {}",
            v["cycle_error"].as_str().unwrap_or("unknown")
        ),
    };
    format!(
        "    {label:<8} d_e {:.4} m: torque cost {:.5} N^2 m^2 s, violations {:.3} s ({}), {cycle}\n",
        v["elbow_distance_m"].as_f64().unwrap_or(f64::NAN),
        v["torque_cost_n2m2s"].as_f64().unwrap_or(f64::NAN),
        v["violations_s"].as_f64().unwrap_or(f64::NAN),
        if v["feasible"].as_bool() == Some(true) {
            "feasible"
        } else {
            "INFEASIBLE"
        },
    )
}

/// Searches the distance, then designs the chosen and the default distances' gaits with the
/// whole budget.
pub fn search(inputs: &Inputs<'_>) -> Result<Searched> {
    let started = Instant::now();
    let settings = ElbowSearchSettings::default();
    let screening = screening_budget(inputs.max_evaluations);
    let lattice_size = lattice(inputs.interval, settings.step_m).len();
    let bar = crate::progress::bar(
        lattice_size as u64,
        "elbow distance search {bar:30} {pos} candidates {msg} {elapsed}",
        inputs.quiet,
    );
    let mut timings: Vec<(f64, f64, f64, CycleFailures)> = Vec::new();
    let mut evaluate = |d: f64| -> Result<(ElbowScore, Candidate)> {
        bar.set_message(format!("d_e {d:.4} m"));
        let model = inputs
            .model
            .with_elbow_distance(d)
            .with_context(|| format!("the crawl model at d_e {d} m"))?;
        let (table, table_s) = table_for(inputs, &model)?;
        let cost = (inputs.cost)(&model, &table)?;
        let optimize_started = Instant::now();
        let outcome = (inputs.design)(&cost, screening)?;
        let optimize_s = optimize_started.elapsed().as_secs_f64();
        let failures = cycle_failures(inputs, &model, &cost, &outcome);
        timings.push((d, table_s, optimize_s, failures.clone()));
        bar.inc(1);
        let b = &outcome.optimized.cost;
        let score = ElbowScore {
            torque_cost: b.torque_cost,
            violation_measure: b.violation_measure,
            cycle_failures: match &failures {
                Ok(r) => r.failures(),
                Err(_) => u64::MAX,
            },
        };
        Ok((score, (model, table, cost, table_s)))
    };
    let found = search_elbow_distance(inputs.interval, &settings, |d| {
        evaluate(d).map_err(|e| crawlgait_core::Error::Solver {
            what: format!("evaluating d_e {d} m"),
            message: format!("{e:#}"),
        })
    });
    bar.finish_and_clear();
    let found = found.context("searching the toe-to-elbow distance")?;
    let (model, table, cost, table_s) = found.best_payload;
    let outcome = (inputs.design)(&cost, inputs.max_evaluations)
        .context("optimizing the gait at the chosen d_e")?;
    let checked = one_cycle(inputs, &model, &cost, &outcome);
    let chosen_failures = failures_of(&checked);
    let chosen = Design {
        model,
        table,
        cost,
        outcome,
        table_s,
        checked: checked.ok(),
    };
    let (default_table, default_table_s) = table_for(inputs, inputs.model)?;
    let default_cost = (inputs.cost)(inputs.model, &default_table)?;
    let default_outcome = (inputs.design)(&default_cost, inputs.max_evaluations)
        .context("optimizing the gait at the default d_e")?;
    let checked = one_cycle(inputs, inputs.model, &default_cost, &default_outcome);
    let default_failures = failures_of(&checked);
    let default = Design {
        model: inputs.model.clone(),
        table: default_table,
        cost: default_cost,
        outcome: default_outcome,
        table_s: default_table_s,
        checked: checked.ok(),
    };
    let elapsed = started.elapsed().as_secs_f64();
    let timing = |d: f64| {
        timings
            .iter()
            .find(|t| t.0.to_bits() == d.to_bits())
            .map_or(
                (f64::NAN, f64::NAN, (Value::Null, Value::Null, Value::Null)),
                |t| (t.1, t.2, failures_json(&t.3)),
            )
    };
    let candidates: Vec<Value> = found
        .candidates
        .iter()
        .map(|c| {
            let (_, _, (failures, forward, speed)) = timing(c.elbow_distance_m);
            json!({
                "elbow_distance_m": c.elbow_distance_m,
                "torque_cost_n2m2s": c.score.torque_cost,
                "violation_measure": c.score.violation_measure,
                "cycle_failures": c.score.cycle_failures,
                "cycle_failures_by_kind": failures,
                "forward_per_cycle_m": forward,
                "speed_m_s": speed,
                "feasible": c.score.feasible(),
                "evaluated_order": c.order,
            })
        })
        .collect();
    // The wall-clock times, apart: the only numbers of the search that are not a function of
    // its inputs.
    let candidate_times: Vec<Value> = found
        .candidates
        .iter()
        .map(|c| {
            let (table_s, optimize_s, _) = timing(c.elbow_distance_m);
            json!({
                "elbow_distance_m": c.elbow_distance_m,
                "table_build_s": table_s,
                "optimize_s": optimize_s,
            })
        })
        .collect();
    let chosen_json = design_json(&chosen, &chosen_failures);
    let default_json = design_json(&default, &default_failures);
    let json = json!({
        "chosen_elbow_distance_m": chosen.model.chain.elbow_distance,
        "default_elbow_distance_m": inputs.model.chain.elbow_distance,
        "interval_m": [inputs.interval.0, inputs.interval.1],
        "step_m": settings.step_m,
        "coarse_points": settings.coarse_points,
        "lattice_candidates": lattice_size,
        "evaluated_candidates": found.candidates.len(),
        "screening_max_evaluations": screening,
        "max_evaluations": inputs.max_evaluations,
        "order": "feasible first (violation measure 0), then fewer unplayable failed checks of \
                  the whole cycle (joint position, velocity or torque limit, body below the \
                  floor), then the optimized gait's torque cost",
        "candidates": candidates,
        "chosen": chosen_json,
        "default": default_json,
        "timing": {
            "elapsed_s": elapsed,
            "candidates": candidate_times,
            "default_table_build_s": default.table_s,
        },
    });
    let mut text = format!(
        "  elbow distance searched with the gait: {} of {} candidates ({:.1} mm steps over \
         [{:.4}, {:.4}] m, each with its own {}-pose table and a {}-evaluation optimization) \
         in {:.1} s\n",
        found.candidates.len(),
        lattice_size,
        settings.step_m * 1e3,
        inputs.interval.0,
        inputs.interval.1,
        inputs.grid.len(),
        screening,
        elapsed
    );
    text += &design_line("chosen", &chosen_json);
    text += &design_line("default", &default_json);
    Ok(Searched {
        chosen,
        default,
        json,
        text,
    })
}

/// `elbow-distance.json` (the search's record `search` with the chosen and default distances'
/// cycles played at one friction, `physics`) and its summary line.
pub fn physics_record(
    search: &Value,
    chosen: &crawlgait_sim::SimReport,
    default: &crawlgait_sim::SimReport,
) -> (Value, String) {
    let run_json = |r: &crawlgait_sim::SimReport| {
        let s = &r.summary;
        json!({
            "friction_coefficient": r.settings.friction,
            "cycles": r.cycles,
            "forward_per_cycle_m": s.forward_per_cycle_m,
            "predicted_forward_per_cycle_m": s.predicted_forward_per_cycle_m,
            "mean_speed_m_s": s.mean_speed_m_s,
            "predicted_speed_m_s": s.predicted_speed_m_s,
            "lateral_drift_per_cycle_m": s.lateral_drift_per_cycle_m,
            "yaw_drift_per_cycle_rad": s.yaw_drift_per_cycle_rad,
            "max_at_torque_limit_fraction": s.max_at_limit_fraction,
            "max_at_torque_limit_joint": s.max_at_limit_joint,
            "fell": s.fell,
            "passed": r.passed,
        })
    };
    let mut record = search.clone();
    record["physics"] = json!({
        "chosen": run_json(chosen),
        "default": run_json(default),
    });
    let distance = |key: &str| search[key].as_f64().unwrap_or(f64::NAN);
    let figures = |r: &crawlgait_sim::SimReport| {
        format!(
            "{:.1} mm per cycle at {:.1} mm/s, {:.1} % at a torque limit",
            1e3 * r.summary.forward_per_cycle_m,
            1e3 * r.summary.mean_speed_m_s,
            100.0 * r.summary.max_at_limit_fraction
        )
    };
    let line = format!(
        "  elbow distance in physics (friction {}): chosen {:.4} m {}; default {:.4} m {}",
        chosen.settings.friction,
        distance("chosen_elbow_distance_m"),
        figures(chosen),
        distance("default_elbow_distance_m"),
        figures(default),
    );
    (record, line)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_screening_gets_a_fifth_of_the_budget_and_at_least_one_evaluation() {
        assert_eq!(screening_budget(100_000), 20_000);
        assert_eq!(screening_budget(101), 21);
        assert_eq!(screening_budget(1), 1);
    }
}

//! `crawlgait optimize`: nominal and optimized closed-chain gaits, torque cost and violations
//! reported apart.

use anyhow::{Context, Result};
use crawlgait_core::gait::cost::{CostBreakdown, CostModel};
use crawlgait_core::gait::design::{
    DesignResult, NominalGait, OptimizerKind, OptimizerTuning, best_nominal_gait, nominal_gait,
    optimize_gait,
};
use crawlgait_core::units::{deg_to_rad, rad_to_deg};
use serde_json::{Value, json};

use super::{elbow_search, setup};
use crate::args::OptimizeCommand;
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::table::TorqueTable;

/// Progress bar on the optimizer's generations.
pub struct ProgressObserver(pub indicatif::ProgressBar);

impl crawlgait_core::optimize::Observer for ProgressObserver {
    fn observe(&mut self, state: &crawlgait_core::optimize::State) -> std::ops::ControlFlow<()> {
        self.0.set_message(format!(
            "generation {} evaluations {} best torque cost {:.5}",
            state.generation, state.evaluations, state.best.cost
        ));
        self.0.tick();
        std::ops::ControlFlow::Continue(())
    }
}

/// The nominal baselines and the optimized gait.
pub struct Outcome {
    /// At the centre of the table's (theta3, theta4) ranges (20, -7.5 deg on the seed's Table 1).
    pub centre: NominalGait,
    /// The original code's nominal (16.5, 27.5 deg).
    pub original: NominalGait,
    /// Best constant (theta3, theta4) over the table's nodes.
    pub best_nominal: NominalGait,
    /// The optimizer's result.
    pub optimized: DesignResult,
    /// The optimizer settings changed from its defaults.
    pub tuning: OptimizerTuning,
}

/// Runs the baselines and the optimizer (`tuning` is checked by the caller, whose error names
/// the flag or key).
pub fn design(
    cost: &CostModel,
    optimizer: &str,
    tuning: OptimizerTuning,
    seed: u64,
    max_evaluations: Option<u64>,
    quiet: bool,
) -> Result<Outcome> {
    let kind: OptimizerKind = optimizer.parse()?;
    let [[t3lo, t3hi], [t4lo, t4hi]] = cost.table_ranges_rad;
    // The robot's own grid, not the Nao's Table 1 (whose centre another robot's grid may not hold).
    let centre = nominal_gait(cost, 0.5 * (t3lo + t3hi), 0.5 * (t4lo + t4hi))?;
    let original = nominal_gait(cost, deg_to_rad(16.5), deg_to_rad(27.5))?;
    let nodes = |min: f64, max: f64| -> Vec<f64> {
        let n = ((max - min) / deg_to_rad(2.5)).round() as usize;
        (0..=n)
            .map(|i| min + (max - min) * i as f64 / n.max(1) as f64)
            .collect()
    };
    let best_nominal = best_nominal_gait(cost, &nodes(t3lo, t3hi), &nodes(t4lo, t4hi))?;
    let bar = crate::progress::spinner("optimizing", quiet);
    let optimized = optimize_gait(
        cost,
        kind,
        tuning,
        seed,
        Some(best_nominal.parameters.clone()),
        max_evaluations,
        ProgressObserver(bar.clone()),
    )
    .context("optimizing the gait")?;
    bar.finish_and_clear();
    Ok(Outcome {
        centre,
        original,
        best_nominal,
        optimized,
        tuning,
    })
}

fn breakdown_json(b: &CostBreakdown) -> Value {
    let v = &b.violations;
    json!({
        "torque_cost_n2m2s": b.torque_cost,
        "torque_cost": b.torque_cost,
        "violations": {
            "total_s": v.total_s(),
            "theta3_range_s": v.theta3_range_s,
            "theta4_range_s": v.theta4_range_s,
            "alpha_range_s": v.alpha_range_s,
            "hip_height_s": v.hip_height_s,
            "alpha_rate_s": v.alpha_rate_s,
            "joint_limits_s": v.joint_limits_s,
            "body_in_floor_s": v.body_in_floor_s,
            "no_torque_s": v.no_torque_s,
        },
        "penalty": b.penalty,
        "seed_total": b.seed_total,
        "feasible": b.violation_measure <= 0.0,
    })
}

fn nominal_json(n: &NominalGait) -> Value {
    let mut v = breakdown_json(&n.cost);
    v["theta3_deg"] = json!(rad_to_deg(n.theta3_rad));
    v["theta4_deg"] = json!(rad_to_deg(n.theta4_rad));
    v
}

/// The outcome as JSON (`nominal` is the best feasible constant gait).
pub fn outcome_json(cost: &CostModel, o: &Outcome) -> Value {
    let r = &o.optimized.result;
    let ratio = if o.optimized.cost.torque_cost > 0.0 {
        o.best_nominal.cost.torque_cost / o.optimized.cost.torque_cost
    } else {
        f64::NAN
    };
    json!({
        "torque_model": cost.torque_source,
        "torque_joints": cost.torque_joints,
        "hip_threshold_m": cost.hip_threshold_m,
        "nominal": nominal_json(&o.best_nominal),
        "nominal_grid_centre": nominal_json(&o.centre),
        "nominal_original_code": nominal_json(&o.original),
        "optimized": breakdown_json(&o.optimized.cost),
        "torque_cost_ratio_nominal_over_optimized": ratio,
        "optimizer": {
            "name": r.solver, "seed": o.optimized.seed, "generations": r.generations, "evaluations": r.evaluations,
            "population_size": o.tuning.population_size, "initial_step_size": o.tuning.initial_step_size,
            "termination": format!("{:?}", r.termination), "elapsed_s": r.elapsed.as_secs_f64(),
        },
        "parameters": r.x,
        "parameterization": serde_json::to_value(cost.parameterization).unwrap_or(Value::Null),
        "history": r.history.iter().map(|g| json!({
            "generation": g.generation, "evaluations": g.evaluations, "best_cost": g.best_cost,
            "mean_cost": g.mean_cost, "median_cost": g.median_cost, "run": g.run, "best_violation": g.best_violation, "stall_generations": g.stall_generations,
        })).collect::<Vec<_>>(),
    })
}

/// A human summary.
pub fn outcome_text(cost: &CostModel, o: &Outcome) -> String {
    let line = |name: &str, b: &CostBreakdown| {
        format!(
            "  {name:<36} torque cost {:>9.5} N^2 m^2 s   violations {:>5.3} s   {}\n",
            b.torque_cost,
            b.violations.total_s(),
            if b.violation_measure <= 0.0 {
                "feasible"
            } else {
                "INFEASIBLE"
            }
        )
    };
    // A nominal gait's line, named with its (theta3, theta4) in degrees.
    let nominal = |name: &str, n: &NominalGait| {
        line(
            &format!(
                "{name} ({:.1}, {:.1})",
                rad_to_deg(n.theta3_rad),
                rad_to_deg(n.theta4_rad)
            ),
            &n.cost,
        )
    };
    let mut s = format!("torques from: {}\n", cost.torque_source);
    s += &nominal("nominal at grid centre", &o.centre);
    s += &nominal("nominal of the original", &o.original);
    s += &nominal("best nominal", &o.best_nominal);
    s += &line(
        &format!("optimized ({})", o.optimized.result.solver),
        &o.optimized.cost,
    );
    if o.optimized.cost.torque_cost > 0.0 {
        s += &format!(
            "  torque-only ratio best nominal / optimized: {:.3}\n",
            o.best_nominal.cost.torque_cost / o.optimized.cost.torque_cost
        );
    }
    let v = o.optimized.cost.violations;
    if v.total_s() > 0.0 {
        s += &format!("  optimized gait violations (s): {v:?}\n");
    }
    s += &format!(
        "  {} evaluations, {} generations, stopped by {:?}\n",
        o.optimized.result.evaluations,
        o.optimized.result.generations,
        o.optimized.result.termination
    );
    s
}

/// Adds the optimized gait's full-body poses at the cost's sample times (`trajectory`) and the
/// re-check of its indicators on them (`optimized_exact_violations`).
pub fn add_exact_check(
    model: &crawlgait_core::kinematics::crawl_model::CrawlModel,
    cost: &CostModel,
    outcome: &Outcome,
    value: &mut Value,
    text: &mut String,
) -> Result<()> {
    let x = &outcome.optimized.result.x;
    // The poses are solved once, for both the re-check and the trajectory.
    let gait = cost
        .sampled_gait(model, x)
        .context("sampling the optimized gait's poses")?;
    let exact = cost
        .exact_violations_on(&gait, x)
        .context("re-checking the optimized gait on exact poses")?;
    value["trajectory"] = serde_json::to_value(gait)?;
    value["optimized_exact_violations"] = serde_json::to_value(exact)?;
    value["optimized_exact_violations"]["total_s"] = json!(exact.total_s());
    *text += &format!(
        "  exact re-check of the optimized gait on full-body poses: {:.3} s of violation\n",
        exact.total_s()
    );
    Ok(())
}

/// Runs the command.
pub fn run(args: &OptimizeCommand) -> Result<()> {
    let kind: OptimizerKind = args.optimizer.parse()?;
    let tuning = OptimizerTuning {
        population_size: args.population,
        initial_step_size: args.sigma0,
    };
    match tuning.validate(kind) {
        Ok(()) => {}
        Err(crawlgait_core::Error::InvalidParameter {
            name,
            value,
            reason,
        }) => {
            // The value as given (Debug prints 1e-300 as such, Display in full).
            let (flag, value) = match (name.as_str(), args.sigma0, args.population) {
                ("initial_step_size", Some(s), _) => ("--sigma0", format!("{s:?}")),
                (_, _, Some(p)) => ("--population", p.to_string()),
                _ => ("--population", value),
            };
            anyhow::bail!("{flag} {value}: {reason}");
        }
        Err(e) => return Err(e.into()),
    }
    let (loaded, search) = super::load_crawl_model_for_search(&args.model)?;
    let quiet = args.json;
    let (model, cost, outcome, searched) = if search {
        if args.table_file.is_some() {
            anyhow::bail!(
                "--elbow-distance auto builds a table for each candidate distance; it cannot use \
                 --table-file (give --elbow-distance in metres with a table file)"
            );
        }
        let grid = setup::grid(&args.table, &loaded.model)?;
        let statics = setup::statics_settings(&loaded.model, &args.table)?;
        let cycle = crawlgait_core::gait::cycle::CycleSettings::default();
        let cost_of = |m: &CrawlModel, t: &TorqueTable| setup::cost_model(m, t, &args.gait);
        let design_with = |c: &CostModel, budget: u64| {
            design(c, &args.optimizer, tuning, args.seed, Some(budget), true)
        };
        let inputs = elbow_search::Inputs {
            model: &loaded.model,
            interval: elbow_search::search_interval(&loaded.model, &grid)?,
            grid: &grid,
            statics: &statics,
            cycle: &cycle,
            max_evaluations: args.max_evaluations,
            cost: &cost_of,
            design: &design_with,
            quiet,
        };
        let elbow_search::Searched {
            chosen, json, text, ..
        } = elbow_search::search(&inputs)?;
        (
            chosen.model,
            chosen.cost,
            chosen.outcome,
            Some((json, text)),
        )
    } else {
        let model = loaded.model;
        let table = setup::table(&model, args.table_file.as_deref(), &args.table, quiet)?;
        let cost = setup::cost_model(&model, &table, &args.gait)?;
        let outcome = design(
            &cost,
            &args.optimizer,
            tuning,
            args.seed,
            Some(args.max_evaluations),
            quiet,
        )?;
        (model, cost, outcome, None)
    };
    let mut value = outcome_json(&cost, &outcome);
    let mut text = outcome_text(&cost, &outcome);
    add_exact_check(&model, &cost, &outcome, &mut value, &mut text)?;
    value["elbow_distance_m"] = json!(model.chain.elbow_distance);
    if let Some((json, lines)) = searched {
        value["elbow_distance_search"] = json;
        text += &lines;
    }
    if let Some(path) = &args.out {
        crawlgait_core::io::write_atomic(path, serde_json::to_string_pretty(&value)?.as_bytes())
            .with_context(|| format!("writing {path:?}"))?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        print!("{text}");
    }
    Ok(())
}

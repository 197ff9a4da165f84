//! `crawlgait table --compare A B`: B's torques judged by what they mean under our model (their
//! distance to the statically consistent set at B's own poses, under each sign convention), the
//! old value-by-value statistics after it, and whether the optimum of each table lands in the
//! same place on the other's.

use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use crawlgait_core::gait::cost::CostModel;
use crawlgait_core::gait::design::OptimizerTuning;
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::compare::compare_tables;
use crawlgait_core::statics::consistency::summary::{ConsistencySummary, summarize};
use crawlgait_core::statics::consistency::table::{TableConsistencySettings, table_consistency};
use crawlgait_core::statics::table::TorqueTable;
use crawlgait_core::units::rad_to_deg;

use super::setup;
use crate::args::{GaitArgs, TableCommand};

/// A pose (and a joint at a pose) agrees when its distance is at most this (N m): 1.7 % of the
/// Nao's leg pitch effort limit (3.023 N m).
pub const AGREEMENT_TOLERANCE_NM: f64 = 0.05;

/// Evaluations of each optimizer run in the cross-optimization.
const CROSS_EVALUATIONS: u64 = 50_000;

/// Runs the comparison.
pub fn compare(args: &TableCommand, a: &Path, b: &Path) -> Result<()> {
    let ta = TorqueTable::load(a).with_context(|| format!("loading {a:?}"))?;
    let tb = TorqueTable::load(b).with_context(|| format!("loading {b:?}"))?;
    let (model, _) = setup::crawl_model(&args.model)?;
    let mut settings = TableConsistencySettings::new(&model);
    settings.statics = setup::statics_settings(&model, &args.table)?;
    println!(
        "A = {} ({})\nB = {} ({})",
        a.display(),
        ta.source,
        b.display(),
        tb.source
    );
    let started = Instant::now();
    let consistency = table_consistency(&model, &tb, &settings)
        .with_context(|| format!("checking the torques of {b:?} against our statics"))?;
    let elapsed = started.elapsed().as_secs_f64();
    let summary = summarize(&consistency, &tb.grid, AGREEMENT_TOLERANCE_NM);
    print!(
        "{}",
        consistency_text(&summary, consistency.conventions.len(), elapsed)
    );

    match compare_tables(&ta, &tb) {
        Ok(rows) => {
            println!(
                "\nvalue by value on the common grid points (not a test of either table: the \
                 chain is statically indeterminate)"
            );
            println!(
                "{:<16} {:>7} {:>12} {:>13} {:>11} {:>11} {:>11}",
                "joint",
                "points",
                "correlation",
                "median_A/B",
                "rms_diff_nm",
                "mean_A_nm",
                "mean_B_nm"
            );
            let opt = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
            for r in rows {
                println!(
                    "{:<16} {:>7} {:>12} {:>13} {:>11.4} {:>11.4} {:>11.4}",
                    r.name,
                    r.points,
                    opt(r.correlation),
                    opt(r.median_ratio),
                    r.rms_difference_nm,
                    r.mean_a_nm,
                    r.mean_b_nm
                );
            }
        }
        Err(e) => println!("\nvalue by value: {e}"),
    }
    print!("{}", cross_optimization(&model, &ta, &tb)?);
    Ok(())
}

fn consistency_text(s: &ConsistencySummary, conventions: usize, elapsed_s: f64) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "\nconsistency of B's torques with our statics at B's own poses (rebuilt from B's joint \
         angles; {} of {} poses counted, {conventions} sign conventions, {elapsed_s:.2} s)",
        s.counted, s.poses
    );
    let _ = writeln!(
        t,
        "  left out: {} without torques, {} not resting on toes and elbows, {} beyond a joint \
         limit, {} unsolved; elbow distance of B's angles on our links {:.4}-{:.4} m",
        s.no_data,
        s.not_on_floor,
        s.beyond_limits,
        s.unsolved,
        s.elbow_distance_range_m[0],
        s.elbow_distance_range_m[1]
    );
    let signs: Vec<&str> = s
        .best_signs
        .iter()
        .map(|x| if *x > 0.0 { "+" } else { "-" })
        .collect();
    let _ = writeln!(
        t,
        "  best sign convention ({}): RMS distance {:.4} N m, median {:.4} N m; B's own \
         convention {:.4} N m; next best {}",
        signs.join(" "),
        s.best_rms_distance_nm,
        s.best_median_distance_nm,
        s.own_rms_distance_nm,
        s.next_best_rms_distance_nm
            .map(|v| format!("{v:.4} N m"))
            .unwrap_or_else(|| "-".into())
    );
    let _ = writeln!(
        t,
        "  poses within {:.3} N m of a consistent torque vector: {:.1} %",
        s.tolerance_nm,
        100.0 * s.agreeing_fraction
    );
    let _ = writeln!(
        t,
        "{:<16} {:>5} {:>15} {:>16} {:>10} {:>19}",
        "joint", "sign", "flip_margin_nm", "rms_residual_nm", "agree_%", "rms_vs_ours_nm"
    );
    for j in &s.joints {
        let _ = writeln!(
            t,
            "{:<16} {:>5} {:>15} {:>16.4} {:>10.1} {:>19.4}",
            j.name,
            if j.sign > 0.0 { "+" } else { "-" },
            j.flip_margin_nm
                .map(|m| format!("{m:.4}"))
                .unwrap_or_else(|| "-".into()),
            j.rms_residual_nm,
            100.0 * j.agreeing_fraction,
            j.rms_difference_to_min_effort_nm
        );
    }
    let _ = writeln!(
        t,
        "  median distance (N m) and agreeing poses (%) along each axis:"
    );
    for axis in &s.axes {
        let cells: Vec<String> = axis
            .values_rad
            .iter()
            .zip(&axis.median_distance_nm)
            .zip(&axis.agreeing_fraction)
            .map(|((v, d), f)| format!("{:.1}: {d:.3}/{:.0}%", rad_to_deg(*v), 100.0 * f))
            .collect();
        let _ = writeln!(t, "  {:<7} {}", axis.axis, cells.join("  "));
    }
    if !s.forces.is_empty() {
        let _ = writeln!(
            t,
            "  contact forces by group, median over the counted poses (N, world x forward, z \
             up): B's nearest consistent vs our minimum effort at the same pose"
        );
        for g in &s.forces {
            let v = |f: [f64; 3]| format!("({:>7.3}, {:>7.3}, {:>7.3})", f[0], f[1], f[2]);
            let _ = writeln!(
                t,
                "  {:<14} B {}  ours {}  B - ours {}",
                g.group,
                v(g.median_table_n),
                v(g.median_ours_n),
                v(g.median_difference_n)
            );
        }
    }
    t
}

/// The default gait settings of `crawlgait optimize`.
fn default_gait_args() -> GaitArgs {
    use clap::Parser;
    #[derive(Parser)]
    struct Wrapper {
        #[command(flatten)]
        gait: GaitArgs,
    }
    Wrapper::parse_from(["crawlgait"]).gait
}

/// Optimizes on each table and evaluates each optimum on the other's.
fn cross_optimization(model: &CrawlModel, ta: &TorqueTable, tb: &TorqueTable) -> Result<String> {
    let mut t = String::new();
    let gait = default_gait_args();
    let (cost_a, cost_b) = match (
        setup::cost_model(model, ta, &gait),
        setup::cost_model(model, tb, &gait),
    ) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            let _ = writeln!(t, "\ncross-optimization skipped: {e:#}");
            return Ok(t);
        }
    };
    if cost_a.table_ranges_rad != cost_b.table_ranges_rad {
        let _ = writeln!(
            t,
            "\ncross-optimization skipped: the tables' theta3/theta4 ranges differ, so a gait's \
             parameters mean different gaits on them"
        );
        return Ok(t);
    }
    let run = |cost: &CostModel| {
        super::optimize::design(
            cost,
            "cmaes",
            OptimizerTuning::default(),
            1,
            Some(CROSS_EVALUATIONS),
            true,
        )
    };
    let (oa, ob) = (run(&cost_a)?, run(&cost_b)?);
    let (xa, xb) = (&oa.optimized.result.x, &ob.optimized.result.x);
    let on = |cost: &CostModel, x: &[f64]| -> Result<(f64, f64)> {
        let b = cost.evaluate(x, &mut cost.scratch())?;
        Ok((b.torque_cost, b.violations.total_s()))
    };
    let (aa, ab) = (on(&cost_a, xa)?, on(&cost_b, xa)?);
    let (ba, bb) = (on(&cost_a, xb)?, on(&cost_b, xb)?);
    let _ = writeln!(
        t,
        "\nthe optima of the two tables (seed12, alpha {} to {} deg, CMA-ES seed 1, {} \
         evaluations each; torque cost N^2 m^2 s, violation s)",
        cost_a.stroke_alpha_deg()[0],
        cost_a.stroke_alpha_deg()[1],
        CROSS_EVALUATIONS
    );
    let _ = writeln!(t, "{:<14} {:>22} {:>22}", "gait", "on A", "on B");
    for (name, (ca, va), (cb, vb)) in [("optimum of A", aa, ab), ("optimum of B", ba, bb)] {
        let _ = writeln!(
            t,
            "{name:<14} {:>22} {:>22}",
            format!("{ca:.4} ({va:.3} s)"),
            format!("{cb:.4} ({vb:.3} s)")
        );
    }
    let _ = writeln!(
        t,
        "  A's optimum costs {:.2}x B's own on B; B's optimum costs {:.2}x A's own on A",
        ab.0 / bb.0,
        ba.0 / aa.0
    );
    let gait_a = cost_a.sampled_gait(model, xa)?;
    let gait_b = cost_a.sampled_gait(model, xb)?;
    let largest = |p: &[f64], q: &[f64]| {
        p.iter()
            .zip(q)
            .map(|(x, y)| rad_to_deg((x - y).abs()))
            .fold(0.0, f64::max)
    };
    let mean = |p: &[f64]| rad_to_deg(p.iter().sum::<f64>() / p.len().max(1) as f64);
    let _ = writeln!(
        t,
        "  the two optimal paths: theta3 mean {:.1} vs {:.1} deg (largest difference {:.1} deg), \
         theta4 mean {:.1} vs {:.1} deg (largest difference {:.1} deg)",
        mean(&gait_a.theta3_rad),
        mean(&gait_b.theta3_rad),
        largest(&gait_a.theta3_rad, &gait_b.theta3_rad),
        mean(&gait_a.theta4_rad),
        mean(&gait_b.theta4_rad),
        largest(&gait_a.theta4_rad, &gait_b.theta4_rad)
    );
    Ok(t)
}

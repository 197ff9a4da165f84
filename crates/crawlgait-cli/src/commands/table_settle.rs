//! `crawlgait table --method settle`: the thesis's settle method in our engine, compared with
//! the quasi-static table on the same grid.

use std::time::Instant;

use anyhow::{Context, Result};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::table::PoseStatus;
use crawlgait_sim::SimSettings;
use crawlgait_sim::settle::{settle_table, settled_consistency};
use rayon::prelude::*;

use super::setup;
use crate::args::TableCommand;

fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Runs `table --method settle`.
pub fn run(args: &TableCommand, model: &CrawlModel) -> Result<()> {
    let grid = setup::grid(&args.table, model)?;
    let mut settings = SimSettings::default();
    if let Some(mu) = args.table.friction {
        settings.friction = mu;
    }
    settings
        .validate()
        .with_context(|| format!("--friction {}", settings.friction))?;
    let bar = crate::progress::bar(
        grid.len() as u64,
        "settling {bar:40} {pos}/{len} poses {elapsed}",
        false,
    );
    let started = Instant::now();
    let (table, settled) = settle_table(model, &grid, &settings, &|done| {
        bar.set_position(done as u64)
    })
    .context("settling the poses")?;
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    super::table::write(&table, &args.out)?;
    let quasi = setup::build_table(model, &args.table, true)?;
    let distances: Vec<f64> = settled
        .par_iter()
        .map(|s| settled_consistency(model, &settings, s))
        .collect::<std::result::Result<_, _>>()
        .context("the settled torques' consistency")?;
    let ok: Vec<usize> = (0..table.poses.len())
        .filter(|&i| table.poses[i].status == PoseStatus::Ok)
        .collect();
    println!(
        "settled torque table: {} poses ({} reachable) in {:.1} s, {:.2} s a pose on {} threads \
         (friction {}, {} s held each) -> {}",
        table.poses.len(),
        ok.len(),
        elapsed,
        elapsed / table.poses.len().max(1) as f64
            * rayon::current_num_threads().min(table.poses.len().max(1)) as f64,
        rayon::current_num_threads(),
        settings.friction,
        settings.settle_s,
        args.out.display()
    );
    let mut d: Vec<f64> = ok
        .iter()
        .map(|&i| distances[i])
        .filter(|d| d.is_finite())
        .collect();
    let worst = d.iter().copied().fold(0.0f64, f64::max);
    println!(
        "  consistency of the settled torques with the quasi-static model (distance to the \
         nearest consistent torque vector): median {:.4} N m, worst {:.4} N m over {} poses",
        median(&mut d),
        worst,
        d.len()
    );
    println!("  settled against quasi-static (ours, minimum effort), same poses:");
    for (k, name) in table.torque_names.iter().enumerate() {
        let mut diff: Vec<f64> = ok
            .iter()
            .filter(|&&i| quasi.poses[i].status == PoseStatus::Ok)
            .map(|&i| (table.poses[i].torques_nm[k] - quasi.poses[i].torques_nm[k]).abs())
            .collect();
        let mean_settled = ok
            .iter()
            .map(|&i| table.poses[i].torques_nm[k].abs())
            .sum::<f64>()
            / ok.len().max(1) as f64;
        let n = diff.len();
        println!(
            "    {name:<16} median |settled - quasi-static| {:.4} N m over {n} poses (mean |settled| {:.4} N m)",
            median(&mut diff),
            mean_settled
        );
    }
    let at_limit = table
        .poses
        .iter()
        .filter(|p| {
            p.limit_violations
                .iter()
                .any(|v| v.ends_with("torque limit"))
        })
        .count();
    println!("  poses with a motor at its torque limit while held: {at_limit}");
    Ok(())
}

//! `crawlgait table`: build the torque table, or compare two.

use std::time::Instant;

use anyhow::{Context, Result};
use crawlgait_core::statics::compare::compare_tables;
use crawlgait_core::statics::table::{PoseStatus, TorqueTable};

use super::setup;
use crate::args::TableCommand;

/// Runs the command.
pub fn run(args: &TableCommand) -> Result<()> {
    if let Some(files) = &args.compare {
        return compare(&files[0], &files[1]);
    }
    let (model, interval) = setup::crawl_model(&args.model)?;
    let started = Instant::now();
    let table = setup::build_table(&model, &args.table, false)?;
    let elapsed = started.elapsed();
    write(&table, &args.out)?;
    let count = |s: PoseStatus| table.poses.iter().filter(|p| p.status == s).count();
    println!(
        "torque table: {} poses in {:.2} s ({})",
        table.poses.len(),
        elapsed.as_secs_f64(),
        table.source
    );
    println!(
        "  ok {}, infeasible {}, unreachable {}; poses beyond a joint limit: {}",
        count(PoseStatus::Ok),
        count(PoseStatus::Infeasible),
        count(PoseStatus::Unreachable),
        table
            .poses
            .iter()
            .filter(|p| !p.limit_violations.is_empty())
            .count()
    );
    print!("  elbow distance d_e = {:.4} m", model.chain.elbow_distance);
    match interval {
        Some((lo, hi)) => println!(
            " (middle of [{lo:.4}, {hi:.4}] m, where every Table 1 pose closes with its joints \
             above the floor; `crawlgait pose` gives the body's clearance)"
        ),
        None => println!(" (given)"),
    }
    println!("  written to {}", args.out.display());
    Ok(())
}

/// Writes CSV or binary by extension.
pub fn write(table: &TorqueTable, path: &std::path::Path) -> Result<()> {
    let binary = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bin"));
    if binary {
        table.write_binary(path)
    } else {
        table.write_csv(path)
    }
    .with_context(|| format!("writing {path:?}"))
}

fn compare(a: &std::path::Path, b: &std::path::Path) -> Result<()> {
    let ta = TorqueTable::load(a).with_context(|| format!("loading {a:?}"))?;
    let tb = TorqueTable::load(b).with_context(|| format!("loading {b:?}"))?;
    let rows = compare_tables(&ta, &tb).with_context(|| format!("comparing {a:?} with {b:?}"))?;
    println!(
        "A = {} ({})\nB = {} ({})",
        a.display(),
        ta.source,
        b.display(),
        tb.source
    );
    println!(
        "{:<16} {:>7} {:>12} {:>13} {:>11} {:>11} {:>11}",
        "joint", "points", "correlation", "median_A/B", "rms_diff_nm", "mean_A_nm", "mean_B_nm"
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
    Ok(())
}

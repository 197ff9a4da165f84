//! `crawlgait table`: build the torque table, or compare two.

use std::time::Instant;

use anyhow::{Context, Result};
use crawlgait_core::statics::table::{PoseStatus, TorqueTable};

use super::setup;
use crate::args::TableCommand;

/// Runs the command.
pub fn run(args: &TableCommand) -> Result<()> {
    if let Some(files) = &args.compare {
        return super::table_compare::compare(args, &files[0], &files[1]);
    }
    let (model, interval) = setup::crawl_model(&args.model)?;
    match args.method.as_str() {
        "quasi-static" => {}
        "settle" => return super::table_settle::run(args, &model),
        other => anyhow::bail!("--method {other:?}: expected quasi-static or settle"),
    }
    let started = Instant::now();
    let table = if is_binary(&args.out) {
        // Written as it is built: each row's numbers go to the file from the thread that
        // solved it.
        setup::build_table_to_binary(&model, &args.table, false, &args.out)?
    } else {
        let table = setup::build_table(&model, &args.table, false)?;
        write(&table, &args.out)?;
        table
    };
    let elapsed = started.elapsed();
    let count = |s: PoseStatus| table.poses.iter().filter(|p| p.status == s).count();
    println!(
        "torque table: {} poses in {:.2} s, written ({})",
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
            " (middle of [{lo:.4}, {hi:.4}] m, where every pose of the profile's grid closes with \
             its joints above the floor; `crawlgait pose` gives the body's clearance)"
        ),
        None if args.model.elbow_distance.is_none() => {
            println!(" (the most feasible of the robot's feasibility map: see the note)")
        }
        None => println!(" (given)"),
    }
    println!("  written to {}", args.out.display());
    // The process ends here: its exit returns the table's memory at once, where dropping it
    // frees its tens of thousands of allocations one by one (about 3 ms for Table 1).
    std::mem::forget(table);
    Ok(())
}

/// Whether `path` names a binary table (extension `.bin`, any case).
fn is_binary(path: &std::path::Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bin"))
}

/// Writes CSV or binary by extension.
pub fn write(table: &TorqueTable, path: &std::path::Path) -> Result<()> {
    if is_binary(path) {
        table.write_binary(path)
    } else {
        table.write_csv(path)
    }
    .with_context(|| format!("writing {path:?}"))
}

//! Building the whole Table 1 torque table (9,975 poses, seed 4.3.1) from first principles, and
//! the share of poses per statics path (closed form, active set, Clarabel) with the reduced
//! solves the working-set method spends, cold (each pose alone, [`pose_statics`]) and warm
//! (the table builder's order: rows along alpha, each pose started from its predecessor's
//! working set).
//!
//! `cargo bench -p crawlgait-core --bench table_build`

use std::hint::black_box;

use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::{closed_chain_configuration, closed_chain_contacts};
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::quasi_static::{
    Contact, StaticsScratch, StaticsSettings, StaticsSolution, StaticsStatus, WarmStart,
    solve_quasi_static_warm,
};
use crawlgait_core::statics::table::{PoseStatus, TorqueTable};
use crawlgait_core::statics::table_builder::{
    build_torque_table, build_torque_table_to_binary, pose_statics,
};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Unit, Vector3};

/// Per path: name, poses, infeasible poses, seconds, reduced solves (all, as a sorted list).
type Paths = Vec<(&'static str, usize, usize, f64, Vec<usize>)>;

fn count(paths: &mut Paths, name: &'static str, infeasible: bool, seconds: f64, solves: usize) {
    match paths.iter_mut().find(|p| p.0 == name) {
        Some(p) => {
            p.1 += 1;
            p.2 += usize::from(infeasible);
            p.3 += seconds;
            p.4.push(solves);
        }
        None => paths.push((name, 1, usize::from(infeasible), seconds, vec![solves])),
    }
}

fn report(label: &str, paths: &mut Paths) {
    for (name, count, infeasible, seconds, solves) in paths.iter_mut() {
        solves.sort_unstable();
        let median = solves.get(solves.len() / 2).copied().unwrap_or(0);
        let max = solves.last().copied().unwrap_or(0);
        let mean = solves.iter().sum::<usize>() as f64 / solves.len().max(1) as f64;
        eprintln!(
            "Table 1 {label} path {name}: {count} poses ({infeasible} infeasible), {seconds:.3} s total, {:.1} us per pose, reduced solves median {median} mean {mean:.1} max {max}",
            1e6 * *seconds / *count as f64
        );
    }
}

fn bench(c: &mut Criterion) {
    let (model, _) = CrawlModel::nao().expect("embedded Nao");
    let grid = Grid3::table1();
    let settings = StaticsSettings::new(&model.robot);

    // Cold: which path each pose takes alone, and the time per path (single-threaded, once).
    let mut cold: Paths = Vec::new();
    for index in 0..grid.len() {
        let start = std::time::Instant::now();
        let (record, solution) = pose_statics(&model, &settings, grid.point(index)).expect("pose");
        let seconds = start.elapsed().as_secs_f64();
        let name = if record.status == PoseStatus::Unreachable {
            "unreachable"
        } else {
            solution.solver
        };
        let infeasible = record.status == PoseStatus::Infeasible;
        count(
            &mut cold,
            name,
            infeasible,
            seconds,
            solution.working_set_solves,
        );
    }
    report("cold", &mut cold);

    // Warm: the builder's order (rows along alpha, warm start cleared at each row).
    let mut warm_paths: Paths = Vec::new();
    let mut workspace = model.workspace();
    let mut q = vec![0.0; model.robot.nq()];
    let mut points = Vec::new();
    let n_contacts = (0..2)
        .map(|s| model.frames.toes[s].len() + model.frames.forearms[s].len())
        .sum();
    let mut scratch = StaticsScratch::new(&model.robot, n_contacts);
    let mut solution = StaticsSolution::empty(&model.robot, n_contacts);
    let mut warm = WarmStart::new();
    for index in 0..grid.len() {
        if index % grid.alpha.count == 0 {
            warm.clear();
        }
        let start = std::time::Instant::now();
        if closed_chain_configuration(&model, &mut workspace, grid.point(index), 0.0, &mut q)
            .is_err()
        {
            warm.clear();
            count(&mut warm_paths, "unreachable", false, 0.0, 0);
            continue;
        }
        center_of_mass(&model.robot, &mut workspace);
        closed_chain_contacts(&model, &workspace, &mut points);
        let contacts: Vec<Contact> = points
            .iter()
            .map(|p| Contact {
                name: String::new(),
                body: p.body,
                point: p.world,
                normal: Unit::new_unchecked(Vector3::z()),
            })
            .collect();
        solve_quasi_static_warm(
            &model.robot,
            &workspace,
            &contacts,
            &settings,
            &mut scratch,
            &mut solution,
            &mut warm,
        )
        .expect("pose");
        let seconds = start.elapsed().as_secs_f64();
        let infeasible = solution.status != StaticsStatus::Optimal;
        count(
            &mut warm_paths,
            solution.solver,
            infeasible,
            seconds,
            solution.working_set_solves,
        );
    }
    report("warm", &mut warm_paths);

    // The same torques as stop 26's builder (commit d1bca3f) on its nine rows at d_e 0.4 m
    // (`tests/data/table-stop26-d0400-rows.bin`; target 1e-9 N m, issue #16).
    let reference = TorqueTable::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/table-stop26-d0400-rows.bin"),
    )
    .expect("the stop 26 rows");
    let at = model.with_elbow_distance(0.4).expect("d_e 0.4 m");
    let rows = build_torque_table(&at, &reference.grid, &settings, &|_| {}).expect("table");
    let largest = rows
        .poses
        .iter()
        .zip(&reference.poses)
        .flat_map(|(a, b)| a.torques_nm.iter().zip(&b.torques_nm))
        .filter(|(x, y)| !(x.is_nan() && y.is_nan()))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f64, f64::max);
    eprintln!(
        "Table 1: largest torque difference to stop 26's builder on its {} poses: {largest:.1e} N m (target 1e-9)",
        reference.poses.len()
    );

    c.bench_function("build_torque_table (Table 1, 9,975 poses)", |b| {
        b.iter(|| build_torque_table(&model, black_box(&grid), &settings, &|_| {}).expect("table"))
    });

    // The table to a new binary file: written as it is built (what `crawlgait table --out
    // t.bin` does), and built then written whole, for comparison.
    let dir = std::env::temp_dir().join(format!("crawlgait-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let path = dir.join("table.bin");
    c.bench_function(
        "build_torque_table_to_binary (Table 1, written as built to a new file)",
        |b| {
            b.iter(|| {
                let _ = std::fs::remove_file(&path);
                build_torque_table_to_binary(&model, black_box(&grid), &settings, &|_| {}, &path)
                    .expect("table")
            })
        },
    );
    c.bench_function(
        "build_torque_table + write_binary (Table 1, written whole to a new file)",
        |b| {
            b.iter(|| {
                let _ = std::fs::remove_file(&path);
                let table = build_torque_table(&model, black_box(&grid), &settings, &|_| {})
                    .expect("table");
                table.write_binary(&path).expect("written");
                table
            })
        },
    );
    std::fs::remove_dir_all(&dir).expect("temporary folder removed");
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(20)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);

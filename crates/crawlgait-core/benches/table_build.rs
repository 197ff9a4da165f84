//! Building the whole Table 1 torque table (9,975 poses, seed 4.3.1) from first principles, and
//! the share of poses per statics path (closed form, active set, Clarabel).
//!
//! `cargo bench -p crawlgait-core --bench table_build`

use std::hint::black_box;

use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::quasi_static::StaticsSettings;
use crawlgait_core::statics::table::PoseStatus;
use crawlgait_core::statics::table_builder::{build_torque_table, pose_statics};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let (model, _) = CrawlModel::nao().expect("embedded Nao");
    let grid = Grid3::table1();
    let settings = StaticsSettings::new(&model.robot);

    // Which path each pose takes, and the time per path (single-threaded, once).
    let mut paths: Vec<(&'static str, usize, usize, f64)> = Vec::new();
    for index in 0..grid.len() {
        let start = std::time::Instant::now();
        let (record, solution) = pose_statics(&model, &settings, grid.point(index)).expect("pose");
        let seconds = start.elapsed().as_secs_f64();
        let name = if record.status == PoseStatus::Unreachable {
            "unreachable"
        } else {
            solution.solver
        };
        let infeasible = usize::from(record.status == PoseStatus::Infeasible);
        match paths.iter_mut().find(|p| p.0 == name) {
            Some(p) => {
                p.1 += 1;
                p.2 += infeasible;
                p.3 += seconds;
            }
            None => paths.push((name, 1, infeasible, seconds)),
        }
    }
    for (name, count, infeasible, seconds) in &paths {
        eprintln!(
            "Table 1 path {name}: {count} poses ({infeasible} infeasible), {:.3} s total, {:.1} us per pose",
            seconds,
            1e6 * seconds / *count as f64
        );
    }

    c.bench_function("build_torque_table (Table 1, 9,975 poses)", |b| {
        b.iter(|| build_torque_table(&model, black_box(&grid), &settings, &|_| {}).expect("table"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(20)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);

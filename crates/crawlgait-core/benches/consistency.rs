//! The consistency of a whole torque table with our statics (issue 15): our own Table 1 table
//! (9,975 poses, every motor claimed, the table's own sign convention), each pose rebuilt from
//! the table's joint angles. Target: under 2 s on the 2-core test machine.
//!
//! `cargo bench -p crawlgait-core --bench consistency`

use std::hint::black_box;

use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::consistency::summary::summarize;
use crawlgait_core::statics::consistency::table::{TableConsistencySettings, table_consistency};
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::quasi_static::StaticsSettings;
use crawlgait_core::statics::table_builder::build_torque_table;
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let (model, _) = CrawlModel::nao().expect("embedded Nao");
    let grid = Grid3::table1();
    let statics = StaticsSettings::new(&model.robot);
    let table = build_torque_table(&model, &grid, &statics, &|_| {}).expect("table");
    let mut settings = TableConsistencySettings::new(&model);
    settings.with_min_effort = false;
    let once = table_consistency(&model, &table, &settings).expect("consistency");
    let summary = summarize(&once, &table.grid, 1e-4);
    eprintln!(
        "our Table 1 against itself: {} of {} poses counted, RMS distance {:.2e} N m, largest {:.2e} N m",
        summary.counted,
        summary.poses,
        summary.best_rms_distance_nm,
        once.poses
            .iter()
            .filter(|p| p.counted())
            .map(|p| p.conventions[0].distance_nm)
            .fold(0.0, f64::max)
    );
    c.bench_function("table_consistency (our Table 1, 9,975 poses)", |b| {
        b.iter(|| table_consistency(&model, black_box(&table), &settings).expect("consistency"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(20)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);

//! Speed of the planar kinematics of the projected profile: open-chain inverse, closed-chain
//! solve, the elbow-distance interval scan of one pose and of the Table 1 grid, and the whole
//! default-d_e setup of the Nao (`CrawlModel::new` with the Table 1 grid, run at every CLI start).

use std::hint::black_box;

use crawlgait_core::kinematics::closed_chain::{
    ClosedChain, common_elbow_distance_interval, elbow_distance_interval,
};
use crawlgait_core::kinematics::crawl_model::{CrawlModel, ElbowDistance};
use crawlgait_core::kinematics::open_chain::OpenChain;
use crawlgait_core::kinematics::profile::RobotProfile;
use criterion::{Criterion, criterion_group, criterion_main};

/// The original thesis code's closed-chain lengths (mm converted to m).
fn nao_lengths() -> [f64; 5] {
    [
        45.19f64.hypot(93.5) / 1000.0,
        0.1029,
        0.100,
        0.1885,
        0.08975,
    ]
}

fn planar(c: &mut Criterion) {
    let open = OpenChain::new([0.02, 0.06], 0.105, 0.113).unwrap();
    c.bench_function("open_chain_inverse", |b| {
        b.iter(|| open.inverse(black_box([0.15, 0.02])))
    });
    let closed = ClosedChain::new(nao_lengths(), 0.430, 0.0).unwrap();
    let (t3, t4, a) = (
        16.5f64.to_radians(),
        10f64.to_radians(),
        (-60f64).to_radians(),
    );
    c.bench_function("closed_chain_solve", |b| {
        b.iter(|| closed.solve(black_box(t3), black_box(t4), black_box(a)))
    });
    c.bench_function("elbow_distance_interval", |b| {
        b.iter(|| elbow_distance_interval(nao_lengths(), 0.0, black_box(t3), t4, a))
    });
}

fn grid_setup(c: &mut Criterion) {
    let poses: Vec<(f64, f64, f64)> = ElbowDistance::table1()
        .grid_poses()
        .into_iter()
        .map(|[a, b, c]| (a, b, c))
        .collect();
    let mut group = c.benchmark_group("table1_grid");
    group.sample_size(10);
    group.bench_function("common_elbow_distance_interval", |b| {
        b.iter(|| common_elbow_distance_interval(nao_lengths(), 0.025, poses.iter().copied()))
    });
    group.bench_function("crawl_model_nao_default_elbow_distance", |b| {
        b.iter(|| {
            CrawlModel::new(
                crawlgait_core::model::nao(),
                RobotProfile::nao(),
                ElbowDistance::table1(),
            )
            .map(|m| m.0.chain.elbow_distance)
        })
    });
    group.finish();
}

criterion_group!(benches, planar, grid_setup);
criterion_main!(benches);

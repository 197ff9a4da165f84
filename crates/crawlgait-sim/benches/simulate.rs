//! The engine's speed on the full Nao: one simulated second holding a stroke pose (1,000 steps
//! of 1 ms with every servo working). Target: 10x real time on one core, i.e. under 0.1 s.
//! `cargo bench -p crawlgait-sim --bench simulate`.

use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_configuration;
use crawlgait_sim::servo::Servos;
use crawlgait_sim::{RobotWorld, SimSettings};
use criterion::{Criterion, criterion_group, criterion_main};

fn one_simulated_second(c: &mut Criterion) {
    let (crawl, _) = CrawlModel::nao().expect("the embedded Nao");
    let mut ws = crawl.workspace();
    let mut q0 = vec![0.0; crawl.robot.nq()];
    let parameters = [20.0, -7.5, -60.0].map(f64::to_radians);
    let (_, base) = closed_chain_configuration(&crawl, &mut ws, parameters, 0.0, &mut q0)
        .expect("a reachable pose");
    let model = &crawl.robot;
    let settings = SimSettings::default();
    let n = model.nq();
    let mut group = c.benchmark_group("simulate");
    group.sample_size(10);
    group.bench_function("nao_one_simulated_second", |b| {
        b.iter(|| {
            let mut world = RobotWorld::new(model, &settings, &q0, &base).expect("a world");
            let mut servos = Servos::new(model, &settings);
            let zero = vec![0.0; n];
            for _ in 0..1000 {
                servos.step(&mut world, &q0, &zero).expect("a finite state");
            }
            world.body_placement(0)
        })
    });
    group.finish();
}

criterion_group!(benches, one_simulated_second);
criterion_main!(benches);

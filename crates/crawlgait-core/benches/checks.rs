//! Motion checks (`gait::checks::check_motion`) on the nominal closed-chain stroke of the
//! embedded Nao (theta3 20, theta4 -7.5 deg, alpha -45 to -88 deg), sampled at 50 Hz over 1 s
//! (51 frames) and over 6 s (301 frames), on all threads and on one; without inertia; the
//! inverse dynamics of one frame; the whole default cycle of the best feasible nominal gait.
//!
//! Run: `cargo bench -p crawlgait-core --bench checks`.

use std::hint::black_box;

use crawlgait_core::gait::checks::rates::generalized_rates_into;
use crawlgait_core::gait::checks::{CheckSettings, check_motion};
use crawlgait_core::gait::cycle::{CycleSettings, build_cycle};
use crawlgait_core::gait::frames::{ActiveContact, MotionFrame, PhaseKind};
use crawlgait_core::gait::spline::{GaitParameterization, Parameterization, Seed12};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_configuration;
use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::kinematics::inverse_dynamics::{DynamicsScratch, inverse_dynamics_into};
use crawlgait_core::statics::gravity::default_gravity;
use crawlgait_core::units::deg_to_rad;
use criterion::{Criterion, criterion_group, criterion_main};

fn stroke(model: &CrawlModel, frames: usize) -> Vec<MotionFrame> {
    let mut contacts = Vec::new();
    for side in 0..2 {
        for &frame in &model.frames.toes[side] {
            contacts.push(ActiveContact {
                frame,
                radius_m: 0.0,
            });
        }
        for &frame in &model.frames.forearms[side] {
            contacts.push(ActiveContact {
                frame,
                radius_m: model.geometry.elbow_height,
            });
        }
    }
    let mut ws = model.workspace();
    let n = frames - 1;
    (0..=n)
        .map(|k| {
            let s = k as f64 / n as f64;
            let parameters = [20.0, -7.5, -45.0 - 43.0 * s].map(deg_to_rad);
            let mut q = vec![0.0; model.robot.nq()];
            let (_, base) = closed_chain_configuration(model, &mut ws, parameters, 0.0, &mut q)
                .expect("the nominal stroke is reachable");
            MotionFrame {
                time_s: k as f64 / 50.0,
                q,
                base,
                phase: PhaseKind::ClosedChain,
                segment: "stroke".into(),
                contacts: contacts.clone(),
            }
        })
        .collect()
}

fn bench_checks(c: &mut Criterion) {
    let model = CrawlModel::nao().expect("the embedded Nao").0;
    let settings = CheckSettings::default();
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a thread pool");
    // The per-frame cost of the inertia: the same stroke with the quasi-static torques alone,
    // and the inverse dynamics of one frame by itself.
    let motion = stroke(&model, 51);
    let quasi_static = CheckSettings {
        inertia: false,
        ..CheckSettings::default()
    };
    c.bench_function("check_motion 51 frames, 1 thread, without inertia", |b| {
        b.iter(|| {
            one_thread.install(|| check_motion(&model.robot, black_box(&motion), &quasi_static))
        })
    });
    let robot = &model.robot;
    let mut ws = model.workspace();
    forward_kinematics(robot, &mut ws, &motion[25].base, &motion[25].q);
    let n = 6 + robot.nq();
    let (mut v, mut a, mut slope, mut out) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    generalized_rates_into(&motion, 25, &mut v, &mut a, &mut slope);
    let mut scratch = DynamicsScratch::new(robot);
    let gravity = default_gravity();
    c.bench_function("inverse dynamics of one frame", |b| {
        b.iter(|| {
            inverse_dynamics_into(
                robot,
                &ws,
                black_box(&v),
                black_box(&a),
                &gravity,
                &mut scratch,
                &mut out,
            )
        })
    });
    // The whole cycle of the best feasible nominal gait (every frame on its planned contacts).
    let parameterization = GaitParameterization::Seed12(Seed12 {
        alpha_start_rad: deg_to_rad(-45.0),
        alpha_end_rad: deg_to_rad(-88.0),
        ..Seed12::default()
    });
    let params = parameterization.nominal_parameters(deg_to_rad(-2.5), deg_to_rad(-30.0));
    let cycle = build_cycle(
        &model,
        &parameterization,
        &params,
        &CycleSettings::default(),
    )
    .expect("the nominal cycle");
    c.bench_function(
        &format!("check_motion cycle {} frames, 1 thread", cycle.frames.len()),
        |b| {
            b.iter(|| {
                one_thread.install(|| check_motion(robot, black_box(&cycle.frames), &settings))
            })
        },
    );
    for frames in [51, 301] {
        let motion = stroke(&model, frames);
        c.bench_function(&format!("check_motion {frames} frames"), |b| {
            b.iter(|| check_motion(&model.robot, black_box(&motion), &settings))
        });
        c.bench_function(&format!("check_motion {frames} frames, 1 thread"), |b| {
            b.iter(|| {
                one_thread.install(|| check_motion(&model.robot, black_box(&motion), &settings))
            })
        });
    }
}

criterion_group!(benches, bench_checks);
criterion_main!(benches);

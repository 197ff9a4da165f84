//! Holds a closed-chain pose of the embedded Nao and prints what the floor and the motors do.
//! `cargo run --release -p crawlgait-sim --example probe -- THETA3 THETA4 ALPHA` (degrees).

use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_configuration;
use crawlgait_sim::servo::Servos;
use crawlgait_sim::{RobotWorld, SimSettings};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let p = if args.len() == 3 {
        [args[0], args[1], args[2]]
    } else {
        [20.0, -7.5, -60.0]
    };
    let (crawl, _) = CrawlModel::nao().expect("the embedded Nao");
    let mut ws = crawl.workspace();
    let mut q0 = vec![0.0; crawl.robot.nq()];
    let (_, base) =
        closed_chain_configuration(&crawl, &mut ws, p.map(f64::to_radians), 0.0, &mut q0)
            .expect("a reachable pose");
    let model = &crawl.robot;
    let settings = SimSettings::default();
    let mut world = RobotWorld::new(model, &settings, &q0, &base).expect("a world");
    let mut servos = Servos::new(model, &settings);
    let zero = vec![0.0; model.nq()];
    let mut normal = vec![0.0; model.bodies().len()];
    for k in 0..3000 {
        servos.step(&mut world, &q0, &zero).expect("a finite state");
        let sat = &servos.saturated;
        if k % 250 == 0 {
            world.floor_normal_forces(&mut normal);
            let r = world.body_placement(0).translation.vector - base.translation.vector;
            let touching: Vec<String> = normal
                .iter()
                .enumerate()
                .filter(|(_, f)| **f > 0.01)
                .map(|(b, f)| format!("{}:{:.1}", model.bodies()[b].name, f))
                .collect();
            let sats: Vec<&str> = sat
                .iter()
                .enumerate()
                .filter(|(_, s)| **s)
                .map(|(j, _)| model.joints()[j].name.as_str())
                .collect();
            println!(
                "t={:.2} drift {:+.4} {:+.4} {:+.4}  N={:.2}  {:?} saturated {:?}",
                k as f64 * settings.time_step_s,
                r.x,
                r.y,
                r.z,
                normal.iter().sum::<f64>(),
                touching,
                sats
            );
        }
    }
    for (j, joint) in model.joints().iter().enumerate() {
        println!(
            "{:16} tau {:+.3} of {:.3} N m, error {:+.4} rad",
            joint.name,
            servos.torques_nm[j],
            servos.gains[j].limit_nm,
            q0[j] - servos.q[j]
        );
    }
}

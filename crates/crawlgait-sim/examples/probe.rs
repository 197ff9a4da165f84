//! Holds a closed-chain pose of the embedded Nao and prints what the floor and the motors do.
//! `cargo run --release -p crawlgait-sim --example probe -- THETA3 THETA4 ALPHA` (degrees).

use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_configuration;
use crawlgait_sim::servo::{ServoCommand, applied_torque, servo_commands, servo_gains};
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
    let gains = servo_gains(model, &settings);
    let n = model.nq();
    let (mut q, mut v, mut vn, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut commands = vec![ServoCommand::Off; n];
    let mut sat = vec![false; n];
    let zero = vec![0.0; n];
    let mut normal = vec![0.0; model.bodies().len()];
    for k in 0..3000 {
        world.joint_positions(&mut q);
        world.joint_velocities(&mut v);
        servo_commands(&gains, &q, &v, &q0, &zero, &mut commands, &mut sat);
        world.set_servo_commands(&commands);
        world.step().expect("a finite state");
        world.joint_velocities(&mut vn);
        for j in 0..n {
            tau[j] = applied_torque(&commands[j], q[j], vn[j], settings.time_step_s);
        }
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
            tau[j],
            gains[j].limit_nm,
            q0[j] - q[j]
        );
    }
}

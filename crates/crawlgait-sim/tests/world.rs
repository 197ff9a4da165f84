//! The world as built from the model: the engine's bodies where the model's kinematics puts
//! them, the joints reading back the configuration they were given.

use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::model::{Workspace, load_robot};
use crawlgait_sim::{RobotWorld, SimSettings};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};

fn nao() -> std::sync::Arc<crawlgait_core::model::RobotModel> {
    load_robot("nao").expect("the embedded Nao loads")
}

/// A configuration with every joint away from zero, within its limits.
fn spread_configuration(model: &crawlgait_core::model::RobotModel, u: f64) -> Vec<f64> {
    let mut q: Vec<f64> = model
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let l = joint.limits;
            let s = 0.5 + 0.4 * ((j as f64 * 1.7 + u).sin());
            l.lower + s * (l.upper - l.lower)
        })
        .collect();
    model.enforce_mimic(&mut q);
    q
}

#[test]
fn engine_bodies_sit_where_the_model_kinematics_puts_them() {
    let model = nao();
    for u in [0.0, 1.0, 2.5] {
        let q = spread_configuration(&model, u);
        let base = IsometryMatrix3::from_parts(
            Translation3::new(0.1, -0.2, 0.5),
            Rotation3::from_axis_angle(&Vector3::y_axis(), 1.2)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3),
        );
        let world = RobotWorld::new(&model, &SimSettings::default(), &q, &base).unwrap();
        let mut ws = Workspace::new(&model);
        forward_kinematics(&model, &mut ws, &base, &q);
        for b in 0..model.bodies().len() {
            let ours = ws.body_placements[b];
            let engine = world.body_placement(b);
            let dp = (ours.translation.vector - engine.translation.vector).norm();
            let dr = (ours.rotation.matrix() - engine.rotation.matrix()).norm();
            assert!(
                dp < 1e-9 && dr < 1e-9,
                "body {} ({}): position off by {dp:e} m, rotation by {dr:e}",
                b,
                model.bodies()[b].name
            );
        }
        let mut read = vec![0.0; model.nq()];
        world.joint_positions(&mut read);
        for (j, joint) in model.joints().iter().enumerate() {
            assert!(
                (read[j] - q[j]).abs() < 1e-12,
                "{}: engine reads {} rad, set {} rad",
                joint.name,
                read[j],
                q[j]
            );
        }
    }
}

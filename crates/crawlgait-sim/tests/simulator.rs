//! The simulator tested as a simulator: free fall, a pendulum's torque at rest, the prone Nao
//! at rest on a closed-chain pose, the same bits for the same inputs, and the played cycles
//! reported for a progress bar.

use crawlgait_core::gait::checks::floor_supports::floor_points;
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_configuration;
use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::model::urdf::from_urdf_str;
use crawlgait_core::model::{RobotModel, Workspace};
use crawlgait_core::statics::consistency::{TorqueClaim, torque_consistency};
use crawlgait_core::statics::quasi_static::StaticsSettings;
use crawlgait_sim::servo::{Servos, servo_gains};
use crawlgait_sim::{RobotWorld, SimSettings};
use nalgebra::{IsometryMatrix3, Translation3};

/// A heavy box with a rod on a pitch joint: the rod's centre of mass `l` = 0.2 m along x from
/// the joint, its mass `m` = 0.5 kg.
const PENDULUM: &str = r#"<robot name="pendulum">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="50"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <collision><geometry><box size="0.4 0.4 0.1"/></geometry></collision>
  </link>
  <link name="rod">
    <inertial><origin xyz="0.2 0 0"/><mass value="0.5"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="2e-3" iyz="0" izz="2e-3"/></inertial>
    <collision><origin xyz="0.2 0 0"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="pitch" type="revolute">
    <parent link="base"/><child link="rod"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="5" velocity="10"/>
  </joint>
</robot>"#;

/// One step of every servo toward `target` (zero target speed); returns the torques applied.
fn servo_step(world: &mut RobotWorld, target: &[f64]) -> (Vec<f64>, Vec<bool>) {
    let mut servos = Servos::new(world.model(), &SimSettings::default());
    let zero = vec![0.0; target.len()];
    servos.step(world, target, &zero).unwrap();
    (servos.torques_nm, servos.saturated)
}

fn pendulum() -> RobotModel {
    from_urdf_str(PENDULUM, "pendulum").expect("the pendulum parses")
}

fn at(z: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(0.0, 0.0, z),
        nalgebra::Rotation3::identity(),
    )
}

#[test]
fn a_dropped_robot_falls_freely_then_rests_on_the_floor() {
    let model = pendulum();
    let settings = SimSettings::default();
    let z0 = 2.0;
    let mut world = RobotWorld::new(&model, &settings, &[0.0], &at(z0)).unwrap();
    let dt = settings.time_step_s;
    let g = settings.gravity_m_s2;
    // No torque: the whole system's root falls like a point under gravity until the box's
    // bottom (z0 - 0.05) reaches the floor, at t = sqrt(2 (z0 - 0.05) / g) = 0.63 s.
    for n in 1..=500 {
        world.set_joint_torques(&[0.0]);
        world.step().unwrap();
        let t = n as f64 * dt;
        let z = world.body_placement(0).translation.z;
        // The engine takes `solver_iterations` substeps of semi-implicit Euler a step: after
        // m substeps of h, z = z0 - g h^2 m (m + 1) / 2.
        let substeps = settings.solver_iterations;
        let h = dt / substeps as f64;
        let m = (n * substeps) as f64;
        let expected = z0 - g * h * h * m * (m + 1.0) / 2.0;
        assert!(
            (z - expected).abs() < 1e-6,
            "t = {t} s: z = {z} m, free fall gives {expected} m"
        );
    }
    for _ in 0..2500 {
        world.set_joint_torques(&[0.0]);
        world.step().unwrap();
    }
    let z = world.body_placement(0).translation.z;
    assert!(
        (z - 0.05).abs() < 2e-3,
        "the box rests at z = {z} m, its half height is 0.05 m"
    );
}

#[test]
fn a_held_pendulum_needs_exactly_its_gravity_torque() {
    let model = pendulum();
    let settings = SimSettings::default();
    let mut world = RobotWorld::new(&model, &settings, &[0.0], &at(0.05)).unwrap();
    let kp = servo_gains(&model, &settings)[0].kp_nm_per_rad;
    for target in [0.0, 0.6, -0.9] {
        let mut tau = vec![0.0];
        for _ in 0..3000 {
            tau = servo_step(&mut world, &[target]).0;
        }
        let (mut q, mut v) = ([0.0], [0.0]);
        world.joint_positions(&mut q);
        world.joint_velocities(&mut v);
        assert!(
            v[0].abs() < 1e-7,
            "the pendulum is at rest: v = {} rad/s",
            v[0]
        );
        // The rod's pitch in the world (the base may settle a little on the floor): about +y, a
        // rod along +x pitched down by p weighs m g l cos p, and the motor holds it with the
        // opposite torque.
        let rod = world.body_placement(1).rotation;
        let x = rod * nalgebra::Vector3::x();
        let closed_form = -0.5 * 9.81 * 0.2 * x.z.hypot(x.x).min(1.0) * (x.x / x.z.hypot(x.x));
        assert!(
            (tau[0] - closed_form).abs() < 1e-6 * closed_form.abs(),
            "target {target} rad: at rest the motor applies {} N m at q = {} rad, closed form {} N m",
            tau[0],
            q[0],
            closed_form
        );
        // The servo's steady error is the gravity torque over its stiffness.
        assert!(((target - q[0]) * kp - tau[0]).abs() < 1e-6 * closed_form.abs().max(1e-3));
    }
}

/// The servo targets of `crawlgait_core::gait::servo_targets` (the planned angle plus the
/// planned torque over the servo stiffness) put the loaded joint on its planned angle: the
/// pendulum's sag of `tau / k_p` (7.5 mrad at 0.7 rad) shrinks to what the base's settling on
/// the floor leaves.
#[test]
fn a_servo_target_with_the_planned_torque_holds_the_planned_angle() {
    use crawlgait_core::gait::checks::{CheckSettings, check_motion};
    use crawlgait_core::gait::frames::{MotionFrame, PhaseKind};
    use crawlgait_core::gait::servo_targets::servo_targets;
    let model = pendulum();
    let settings = SimSettings::default();
    for planned in [0.7, -0.4] {
        // The heavy base rests on the floor: the checks carry it on its box's floor points.
        let frames: Vec<MotionFrame> = (0..2)
            .map(|i| MotionFrame {
                time_s: i as f64 * 0.02,
                q: vec![planned],
                base: at(0.05),
                phase: PhaseKind::OpenChain,
                segment: "hold".into(),
                contacts: Vec::new(),
            })
            .collect();
        let report = check_motion(&model, &frames, &CheckSettings::default()).unwrap();
        let gain = settings.servo.position_gain_per_effort;
        let target = servo_targets(&model, &frames, &report, gain).unwrap()[0][0];
        let hold = |target: f64| {
            let mut world = RobotWorld::new(&model, &settings, &[planned], &at(0.05)).unwrap();
            for _ in 0..3000 {
                servo_step(&mut world, &[target]);
            }
            let mut q = [0.0];
            world.joint_positions(&mut q);
            q[0]
        };
        let sag = (hold(planned) - planned).abs();
        let compensated = (hold(target) - planned).abs();
        assert!(sag > 3e-3, "the plain target sags by {sag} rad");
        assert!(
            compensated < 0.01 * sag,
            "planned {planned} rad: the compensated target {target} rad settles {compensated} rad \
             from it, the plain one {sag} rad"
        );
    }
}

fn prone_nao_pose(parameters_deg: [f64; 3]) -> (CrawlModel, Vec<f64>, IsometryMatrix3<f64>) {
    let (model, _) = CrawlModel::nao().unwrap();
    let mut ws = model.workspace();
    let mut q = vec![0.0; model.robot.nq()];
    let (_, base) = closed_chain_configuration(
        &model,
        &mut ws,
        parameters_deg.map(f64::to_radians),
        0.0,
        &mut q,
    )
    .unwrap();
    (model, q, base)
}

#[test]
fn the_prone_nao_holding_a_closed_chain_pose_rests_on_the_floor_with_its_weight() {
    let (crawl, q0, base) = prone_nao_pose([20.0, -7.5, -60.0]);
    let model = &crawl.robot;
    let settings = SimSettings::default();
    let mut world = RobotWorld::new(model, &settings, &q0, &base).unwrap();
    let mut normal = vec![0.0; model.bodies().len()];
    let mut total = 0.0;
    let steps = 2000;
    let mut sat = vec![];
    for k in 0..steps {
        sat = servo_step(&mut world, &q0).1;
        if k >= steps - 500 {
            world.floor_normal_forces(&mut normal);
            total += normal.iter().sum::<f64>();
        }
    }
    let weight = model.total_mass() * settings.gravity_m_s2;
    let mean = total / 500.0;
    assert!(
        (mean - weight).abs() < 0.01 * weight,
        "the floor carries {mean} N on average over the last 0.5 s; the robot weighs {weight} N"
    );
    let drift = (world.body_placement(0).translation.vector - base.translation.vector).norm();
    assert!(
        drift < 0.01,
        "the settled robot moved {drift} m from the pose it was put in"
    );
    assert!(
        sat.iter().all(|s| !s),
        "no motor at its limit while holding a stroke pose"
    );

    // The motors' torques at rest are a statically consistent set for the settled pose under
    // the quasi-static model: gravity balanced by floor forces in friction cones at the points
    // that touch (the shapes' points within 2 mm of the floor), the base's six rows exact.
    let (tau, _) = servo_step(&mut world, &q0);
    let mut q = vec![0.0; model.nq()];
    world.joint_positions(&mut q);
    let mut ws = Workspace::new(model);
    forward_kinematics(model, &mut ws, &world.body_placement(0), &q);
    center_of_mass(model, &mut ws);
    let mut contacts = Vec::new();
    floor_points(model, &ws, 0.002, &mut contacts);
    let claims: Vec<TorqueClaim> = model
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.mimic.is_none())
        .map(|(j, _)| TorqueClaim::new(j, tau[j]))
        .collect();
    let mut statics = StaticsSettings::new(model);
    statics.friction_coefficient = settings.friction;
    let c = torque_consistency(model, &ws, &contacts, &claims, &statics).unwrap();
    let largest = tau.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    assert!(
        c.distance_nm < 0.02 * largest,
        "the settled torques lie {} N m from the consistent set ({} contact points; largest \
         torque {largest} N m)",
        c.distance_nm,
        contacts.len()
    );
}

#[test]
fn the_same_inputs_give_the_same_bits() {
    let (crawl, q0, base) = prone_nao_pose([10.0, -5.0, -50.0]);
    let model = &crawl.robot;
    let settings = SimSettings::default();
    let run = || {
        let mut world = RobotWorld::new(model, &settings, &q0, &base).unwrap();
        let mut target = q0.clone();
        for k in 0..600 {
            target[14] = q0[14] + 0.3 * (k as f64 * 0.01).sin();
            servo_step(&mut world, &target);
        }
        let mut q = vec![0.0; model.nq()];
        world.joint_positions(&mut q);
        let p = world.body_placement(0);
        (q, p.translation.vector, *p.rotation.matrix())
    };
    let (a, b) = (run(), run());
    assert!(
        a.0.iter()
            .zip(&b.0)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
}

/// The Nao's crawl cycle of the best nominal stroke (-2.5, -30 deg) as a motion to play.
fn nominal_cycle_motion() -> (CrawlModel, crawlgait_sim::Motion) {
    use crawlgait_core::gait::cycle::{CycleSettings, build_cycle};
    use crawlgait_core::gait::spline::{GaitParameterization, Parameterization, Seed12};
    use crawlgait_core::units::deg_to_rad;
    let (model, _) = CrawlModel::nao().unwrap();
    let p = GaitParameterization::Seed12(Seed12 {
        alpha_start_rad: deg_to_rad(-45.0),
        alpha_end_rad: deg_to_rad(-88.0),
        ..Seed12::default()
    });
    let params = p.nominal_parameters(deg_to_rad(-2.5), deg_to_rad(-30.0));
    let cycle = build_cycle(&model, &p, &params, &CycleSettings::default()).unwrap();
    let trajectory = cycle.trajectory(&model.robot).unwrap();
    let motion = crawlgait_sim::Motion::from_trajectory(&trajectory, &model.robot, "test").unwrap();
    (model, motion)
}

/// `simulate_with_progress` reports each played cycle once, in order, and measures as many.
#[test]
fn every_played_cycle_is_reported_once() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let (model, motion) = nominal_cycle_motion();
    let done = AtomicUsize::new(0);
    let report = crawlgait_sim::simulate_with_progress(
        &model.robot,
        &motion,
        2,
        &SimSettings::default(),
        &crawlgait_sim::Conditions::default(),
        &|| {
            done.fetch_add(1, Ordering::Relaxed);
        },
    )
    .unwrap();
    assert_eq!(done.load(Ordering::Relaxed), 2);
    assert_eq!(report.cycles, 2);
    assert_eq!(report.summary.forward_each_cycle_m.len(), 2);
}

/// Supports whose friction forces stay inside their cones do not creep: through the raise of a
/// crawl cycle (toes and forearms planned still, the body pushed up off them) the toes hold
/// within a few millimetres at friction 1.0. With the engine's own default (no friction while
/// it pushes penetrating contacts apart, `friction_in_position_correction = false`) the same
/// toes creep forward by more than a centimetre in every raise, with friction forces at about a
/// quarter of the cone's.
#[test]
fn supports_inside_their_friction_cones_hold_through_the_raise() {
    let (model, motion) = nominal_cycle_motion();
    let toe_slip = |settings: &SimSettings| {
        let report = crawlgait_sim::simulate(
            &model.robot,
            &motion,
            2,
            settings,
            &crawlgait_sim::Conditions::default(),
        )
        .unwrap();
        let raise = report.segments.iter().find(|s| s.name == "raise").unwrap();
        let toes: Vec<f64> = raise
            .slip
            .iter()
            .filter(|s| s.frame.contains("toe"))
            .map(|s| s.mean_slip_m)
            .collect();
        assert_eq!(toes.len(), 4, "the four toe points support the raise");
        toes.iter().fold(0.0f64, |m, s| m.max(*s))
    };
    let settings = SimSettings {
        friction: 1.0,
        ..SimSettings::default()
    };
    let held = toe_slip(&settings);
    assert!(held < 0.003, "the toes slid {held} m in the raise");
    let engine_default = toe_slip(&SimSettings {
        friction_in_position_correction: false,
        ..settings
    });
    assert!(
        engine_default > 0.01,
        "without friction in the position correction the toes crept only {engine_default} m"
    );
}

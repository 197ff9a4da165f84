//! The thesis's settle method: each closed-chain pose held on the floor in the engine by the
//! servos for [`SimSettings::settle_s`] (1 s, as V-REP did for the thesis's table), its motor
//! torques read at the end; a table in the same format as the quasi-static one.

use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_configuration;
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::table::{PoseRecord, PoseStatus, TorqueTable};
use crawlgait_core::statics::table_builder::{actuated_joint_names, contact_names};
use crawlgait_core::{Error, model::Workspace};
use rayon::prelude::*;

use crate::error::{Result, SimError};
use crate::servo::Servos;
use crate::settings::SimSettings;
use crate::world::RobotWorld;

/// The `source` of a settled table.
pub const SETTLE_SOURCE: &str = "crawlgait settle: each pose held on the floor by position \
    servos in rapier for settle_s, motor torques at the end";

/// One settled pose: its record (torques of the actuated joints, the measured joint angles)
/// and what the floor did.
#[derive(Debug, Clone, PartialEq)]
pub struct SettledPose {
    /// The table record.
    pub record: PoseRecord,
    /// Every motor's torque at the end (N m, model order).
    pub torques_nm: Vec<f64>,
    /// The measured joint positions at the end (rad, model order).
    pub q_rad: Vec<f64>,
    /// The root's placement at the end.
    pub base: nalgebra::IsometryMatrix3<f64>,
    /// The floor's total normal force in the last step (N).
    pub floor_force_n: f64,
    /// How far the root moved while settling (m).
    pub drift_m: f64,
}

/// Holds the closed-chain pose `parameters` (rad) on the floor and reads its torques.
pub fn settle_pose(
    model: &CrawlModel,
    settings: &SimSettings,
    parameters: [f64; 3],
) -> Result<SettledPose> {
    let robot = &model.robot;
    let nq = robot.nq();
    let torque_joints: Vec<usize> = actuated_joint_names(model)
        .iter()
        .map(|n| robot.joint_id(n))
        .collect::<std::result::Result<_, _>>()?;
    let n_contacts = contact_names(model).len();
    let mut ws = Workspace::new(robot);
    let mut q0 = vec![0.0; nq];
    let base = match closed_chain_configuration(model, &mut ws, parameters, 0.0, &mut q0) {
        Ok((_, base)) => base,
        Err(
            Error::Unreachable { .. } | Error::ArmUnreachable { .. } | Error::BelowFloor { .. },
        ) => {
            return Ok(SettledPose {
                record: PoseRecord::unknown(
                    PoseStatus::Unreachable,
                    torque_joints.len(),
                    nq,
                    n_contacts,
                ),
                torques_nm: vec![f64::NAN; nq],
                q_rad: vec![f64::NAN; nq],
                base: nalgebra::IsometryMatrix3::identity(),
                floor_force_n: f64::NAN,
                drift_m: f64::NAN,
            });
        }
        Err(e) => return Err(SimError::Core(e)),
    };
    let mut servos = Servos::new(robot, settings);
    let mut world = RobotWorld::new(robot, settings, &q0, &base)?;
    let steps = ((settings.settle_s / settings.time_step_s).round() as usize).max(1);
    let zero = vec![0.0; nq];
    for _ in 0..steps {
        servos.step(&mut world, &q0, &zero)?;
    }
    let (tau, saturated) = (&servos.torques_nm, &servos.saturated);
    let mut q = vec![0.0; nq];
    let mut normal = vec![0.0; robot.bodies().len()];
    world.floor_normal_forces(&mut normal);
    world.joint_positions(&mut q);
    let end = world.body_placement(0);
    let mut record = PoseRecord::unknown(PoseStatus::Ok, torque_joints.len(), nq, n_contacts);
    record.torques_nm = torque_joints.iter().map(|&j| tau[j]).collect();
    record.angles_rad = q.clone();
    record.limit_violations = robot.limit_violations(&q0, 1e-9);
    record.limit_violations.extend(
        saturated
            .iter()
            .zip(robot.joints())
            .filter(|(s, _)| **s)
            .map(|(_, j)| format!("{} at its torque limit", j.name)),
    );
    Ok(SettledPose {
        record,
        torques_nm: tau.clone(),
        q_rad: q,
        drift_m: (end.translation.vector - base.translation.vector).norm(),
        base: end,
        floor_force_n: normal.iter().sum(),
    })
}

/// Every pose of `grid` settled, in parallel over poses (each its own world; the same bits for
/// any thread count), `progress` called with the number done.
pub fn settle_table(
    model: &CrawlModel,
    grid: &Grid3,
    settings: &SimSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(TorqueTable, Vec<SettledPose>)> {
    settings.validate()?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let settled: Vec<SettledPose> = (0..grid.len())
        .into_par_iter()
        .map(|i| {
            let pose = settle_pose(model, settings, grid.point(i));
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            pose
        })
        .collect::<Result<_>>()?;
    let table = TorqueTable::new(
        *grid,
        SETTLE_SOURCE,
        actuated_joint_names(model),
        model
            .robot
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect(),
        contact_names(model),
        settled.iter().map(|s| s.record.clone()).collect(),
    )?;
    Ok((table, settled))
}

/// How far (N m) a settled pose's motor torques lie from the torque vectors statically
/// consistent with its settled placement under the quasi-static model: gravity balanced by
/// floor forces in friction cones (the settings' friction) at the collision shapes' points
/// within 2 mm of the floor, the base's six rows exact. NaN for an unreachable pose or one the
/// model finds no balance for.
pub fn settled_consistency(
    model: &CrawlModel,
    settings: &SimSettings,
    settled: &SettledPose,
) -> Result<f64> {
    use crawlgait_core::gait::checks::floor_supports::floor_points;
    use crawlgait_core::kinematics::center_of_mass::center_of_mass;
    use crawlgait_core::kinematics::forward::forward_kinematics;
    use crawlgait_core::statics::consistency::{
        ConsistencyStatus, TorqueClaim, torque_consistency,
    };
    use crawlgait_core::statics::quasi_static::StaticsSettings;
    if settled.record.status != PoseStatus::Ok {
        return Ok(f64::NAN);
    }
    let robot = &model.robot;
    let mut ws = Workspace::new(robot);
    forward_kinematics(robot, &mut ws, &settled.base, &settled.q_rad);
    center_of_mass(robot, &mut ws);
    let mut contacts = Vec::new();
    floor_points(robot, &ws, 0.002, &mut contacts);
    let claims: Vec<TorqueClaim> = robot
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.mimic.is_none())
        .map(|(j, _)| TorqueClaim::new(j, settled.torques_nm[j]))
        .collect();
    let mut statics = StaticsSettings::new(robot);
    statics.friction_coefficient = settings.friction;
    let c = torque_consistency(robot, &ws, &contacts, &claims, &statics)?;
    Ok(if c.status == ConsistencyStatus::Solved {
        c.distance_nm
    } else {
        f64::NAN
    })
}

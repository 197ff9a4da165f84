//! Building the pseudo-static torque table (seed 4.3.1, eq 4.28) from first principles.
//!
//! For every grid point (theta3, theta4, alpha): the full-body closed-chain pose
//! ([`crate::kinematics::crawl_pose`]), its toe and forearm contacts, and the quasi-static
//! torques of [`crate::statics::quasi_static`]: the contact forces that minimise the weighted
//! squared motor torques within the friction cones. This replaces the seed's simulator settle
//! (0.5-1 s per pose in V-REP) and its arbitrary choice among the statically indeterminate
//! answers. Rows of poses along alpha are solved in parallel (rayon), each row in order: a pose
//! starts its working-set method from its predecessor's working set (see
//! [`crate::statics::quasi_static::WarmStart`]), cleared at the start of each row, so the result
//! does not depend on the thread count or the scheduling.

use nalgebra::{Unit, Vector3};
use rayon::prelude::*;

use crate::kinematics::center_of_mass::center_of_mass;
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::{
    LIMIT_TOLERANCE, closed_chain_configuration, closed_chain_contacts,
};
use crate::statics::grid::Grid3;
use crate::statics::quasi_static::{
    Contact, StaticsScratch, StaticsSettings, StaticsSolution, StaticsStatus, WarmStart,
    solve_quasi_static_warm,
};
use crate::statics::table::{PoseRecord, PoseStatus, TorqueTable};
use crate::{Error, Result};

/// Which model the torques come from, as recorded in the table.
pub const QUASI_STATIC_SOURCE: &str =
    "crawlgait quasi-static: min sum w tau^2 over contact forces in friction cones";

/// Torque columns: the motors (joints that do not mimic another), in model order.
pub fn actuated_joint_names(model: &CrawlModel) -> Vec<String> {
    model
        .robot
        .joints()
        .iter()
        .filter(|j| j.mimic.is_none())
        .map(|j| j.name.clone())
        .collect()
}

/// Per-thread scratch for one pose.
struct PoseScratch {
    workspace: crate::model::Workspace,
    statics: StaticsScratch,
    solution: StaticsSolution,
    q: Vec<f64>,
    contact_points: Vec<crate::kinematics::crawl_pose::ContactPoint>,
    contacts: Vec<Contact>,
    /// The previous pose's working set along the current row.
    warm: WarmStart,
}

impl PoseScratch {
    fn new(model: &CrawlModel, n_contacts: usize) -> Self {
        Self {
            workspace: model.workspace(),
            statics: StaticsScratch::new(&model.robot, n_contacts),
            solution: StaticsSolution::empty(&model.robot, n_contacts),
            q: vec![0.0; model.robot.nq()],
            contact_points: Vec::with_capacity(n_contacts),
            contacts: Vec::with_capacity(n_contacts),
            warm: WarmStart::new(),
        }
    }
}

fn contact_count(model: &CrawlModel) -> usize {
    (0..2)
        .map(|s| model.frames.toes[s].len() + model.frames.forearms[s].len())
        .sum()
}

/// Contact names in table order (toes then forearms, left then right).
pub fn contact_names(model: &CrawlModel) -> Vec<String> {
    let mut names = Vec::new();
    for side in 0..2 {
        for &f in model.frames.toes[side]
            .iter()
            .chain(&model.frames.forearms[side])
        {
            names.push(model.robot.frame(f).name.clone());
        }
    }
    names
}

fn solve_point(
    model: &CrawlModel,
    settings: &StaticsSettings,
    actuated: &[usize],
    parameters: [f64; 3],
    s: &mut PoseScratch,
) -> Result<PoseRecord> {
    let n_contacts = contact_count(model);
    let nq = model.robot.nq();
    match closed_chain_configuration(model, &mut s.workspace, parameters, 0.0, &mut s.q) {
        Err(
            Error::Unreachable { .. } | Error::ArmUnreachable { .. } | Error::BelowFloor { .. },
        ) => {
            s.warm.clear();
            return Ok(PoseRecord::unknown(
                PoseStatus::Unreachable,
                actuated.len(),
                nq,
                n_contacts,
            ));
        }
        Err(e) => return Err(e),
        Ok(_) => {}
    }
    center_of_mass(&model.robot, &mut s.workspace);
    closed_chain_contacts(model, &s.workspace, &mut s.contact_points);
    s.contacts.clear();
    let up = Unit::new_unchecked(Vector3::z());
    for c in &s.contact_points {
        s.contacts.push(Contact {
            name: String::new(),
            body: c.body,
            point: c.world,
            normal: up,
        });
    }
    solve_quasi_static_warm(
        &model.robot,
        &s.workspace,
        &s.contacts,
        settings,
        &mut s.statics,
        &mut s.solution,
        &mut s.warm,
    )?;
    let status = match s.solution.status {
        StaticsStatus::Optimal => PoseStatus::Ok,
        _ => PoseStatus::Infeasible,
    };
    let torques_nm = if status == PoseStatus::Ok {
        actuated
            .iter()
            .map(|&j| s.solution.joint_torques_nm[j])
            .collect()
    } else {
        vec![f64::NAN; actuated.len()]
    };
    Ok(PoseRecord {
        status,
        torques_nm,
        angles_rad: s.q.clone(),
        contact_forces_n: s
            .solution
            .contact_forces_n
            .iter()
            .map(|f| [f.x, f.y, f.z])
            .collect(),
        limit_violations: model.robot.limit_violations(&s.q, LIMIT_TOLERANCE),
    })
}

/// The torque table of `model` over `grid` with `settings`. `progress` is called with the
/// number of poses finished so far, from worker threads.
pub fn build_torque_table(
    model: &CrawlModel,
    grid: &Grid3,
    settings: &StaticsSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<TorqueTable> {
    settings.validate(&model.robot)?;
    let actuated: Vec<usize> = model
        .robot
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.mimic.is_none())
        .map(|(i, _)| i)
        .collect();
    let n_contacts = contact_count(model);
    let done = std::sync::atomic::AtomicUsize::new(0);
    // One row: the poses along alpha at fixed (theta3, theta4), in order, warm-started.
    let row_length = grid.alpha.count.max(1);
    let rows = grid.len() / row_length;
    let poses: Result<Vec<Vec<PoseRecord>>> = (0..rows)
        .into_par_iter()
        .map_init(
            || PoseScratch::new(model, n_contacts),
            |scratch, row| {
                scratch.warm.clear();
                let records = (row * row_length..(row + 1) * row_length)
                    .map(|index| {
                        solve_point(model, settings, &actuated, grid.point(index), scratch)
                    })
                    .collect::<Result<Vec<_>>>();
                let before = done.fetch_add(row_length, std::sync::atomic::Ordering::Relaxed);
                let finished = before + row_length;
                if finished / 256 != before / 256 || finished == grid.len() {
                    progress(finished);
                }
                records
            },
        )
        .collect();
    let poses: Vec<PoseRecord> = poses?.into_iter().flatten().collect();
    let table = TorqueTable::new(
        *grid,
        QUASI_STATIC_SOURCE.to_string(),
        actuated_joint_names(model),
        model
            .robot
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect(),
        contact_names(model),
        poses,
    )?;
    Ok(table)
}

/// Torques (N m) and statics of one pose, for tests and the CLI.
pub fn pose_statics(
    model: &CrawlModel,
    settings: &StaticsSettings,
    parameters: [f64; 3],
) -> Result<(PoseRecord, StaticsSolution)> {
    let actuated: Vec<usize> = model
        .robot
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.mimic.is_none())
        .map(|(i, _)| i)
        .collect();
    let mut scratch = PoseScratch::new(model, contact_count(model));
    let record = solve_point(model, settings, &actuated, parameters, &mut scratch)?;
    Ok((record, scratch.solution))
}

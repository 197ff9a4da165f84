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

use std::path::Path;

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
use crate::statics::table::binary::{BinaryTableFile, POSITIONED_WRITES};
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

/// Poses' values waiting to be written to a [`BinaryTableFile`]: consecutive rows of one
/// worker, written in one positioned write when the next row is not adjacent or the run
/// reaches [`PendingValues::RUN_BYTES`].
#[derive(Default)]
struct PendingValues {
    bytes: Vec<u8>,
    first: usize,
    count: usize,
}

impl PendingValues {
    /// About 650 KB: runs this long write the file as fast as one write of it all (measured on
    /// this project's VM: 6.1 MB in 1.2-1.5 ms either way, where rows alone, 15 KB each for
    /// Table 1, took 2.6-3.6 ms and made the sync slower too).
    const RUN_BYTES: usize = 640 * 1024;

    fn add(&mut self, file: &BinaryTableFile, first: usize, records: &[PoseRecord]) -> Result<()> {
        if self.count > 0
            && (self.first + self.count != first || self.bytes.len() >= Self::RUN_BYTES)
        {
            self.write(file)?;
        }
        if self.count == 0 {
            self.first = first;
        }
        for record in records {
            file.push_pose_values(record, &mut self.bytes)?;
        }
        self.count += records.len();
        Ok(())
    }

    fn write(&mut self, file: &BinaryTableFile) -> Result<()> {
        file.write_values(self.first, self.count, &self.bytes)?;
        self.bytes.clear();
        self.count = 0;
        Ok(())
    }

    fn flush(mut self, file: &BinaryTableFile) -> Result<()> {
        if self.count > 0 {
            self.write(file)?;
        }
        Ok(())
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
    build(model, grid, settings, progress, None)
}

/// [`build_torque_table`], written to `path` in the binary form
/// ([`crate::statics::table::binary`]) as it is built: each row's numbers go to their place in
/// the file from the thread that solved it, so writing costs the build next to nothing; the
/// statuses and limit violations follow at the end, then sync and rename. The file is byte for
/// byte [`TorqueTable::to_binary`] of the table returned; on an error no file is left (nothing
/// ever has the final name half-written).
pub fn build_torque_table_to_binary(
    model: &CrawlModel,
    grid: &Grid3,
    settings: &StaticsSettings,
    progress: &(dyn Fn(usize) + Sync),
    path: &Path,
) -> Result<TorqueTable> {
    settings.validate(&model.robot)?;
    if !POSITIONED_WRITES {
        let table = build(model, grid, settings, progress, None)?;
        table.write_binary(path)?;
        return Ok(table);
    }
    let file = BinaryTableFile::create(path, &layout(model, grid))?;
    let table = build(model, grid, settings, progress, Some(&file))?;
    file.finish(&table)?;
    Ok(table)
}

/// The table of `model` over `grid` without its poses: source and name lists.
fn layout(model: &CrawlModel, grid: &Grid3) -> TorqueTable {
    TorqueTable {
        grid: *grid,
        source: QUASI_STATIC_SOURCE.to_string(),
        torque_names: actuated_joint_names(model),
        angle_names: model
            .robot
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect(),
        contact_names: contact_names(model),
        poses: Vec::new(),
    }
}

/// The table, its settings already checked; each finished row's values go to `file` if given.
fn build(
    model: &CrawlModel,
    grid: &Grid3,
    settings: &StaticsSettings,
    progress: &(dyn Fn(usize) + Sync),
    file: Option<&BinaryTableFile>,
) -> Result<TorqueTable> {
    let mut table = layout(model, grid);
    table.validate_layout()?;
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
    // The poses are solved in place (no copy of the table at the end): empty records first,
    // made in parallel, then one row at a time, the poses along alpha at fixed (theta3,
    // theta4), in order, warm-started; each pose checked as `TorqueTable::validate` would.
    let row_length = grid.alpha.count.max(1);
    let mut poses = Vec::with_capacity(grid.len());
    (0..grid.len())
        .into_par_iter()
        .map(|_| PoseRecord::unknown(PoseStatus::Missing, 0, 0, 0))
        .collect_into_vec(&mut poses);
    let layout = &table;
    poses
        .par_chunks_mut(row_length)
        .enumerate()
        .try_fold(
            || {
                (
                    PoseScratch::new(model, n_contacts),
                    PendingValues::default(),
                )
            },
            |(mut scratch, mut pending), (row, records)| -> Result<_> {
                scratch.warm.clear();
                let first = row * row_length;
                for (k, record) in records.iter_mut().enumerate() {
                    let index = first + k;
                    *record =
                        solve_point(model, settings, &actuated, grid.point(index), &mut scratch)?;
                    layout.validate_pose(index, record)?;
                }
                if let Some(file) = file {
                    pending.add(file, first, records)?;
                }
                let before = done.fetch_add(records.len(), std::sync::atomic::Ordering::Relaxed);
                let finished = before + records.len();
                if finished / 256 != before / 256 || finished == grid.len() {
                    progress(finished);
                }
                Ok((scratch, pending))
            },
        )
        .try_for_each(|state| match (state, file) {
            (Ok((_, pending)), Some(file)) => pending.flush(file),
            (state, _) => state.map(|_| ()),
        })?;
    table.poses = poses;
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

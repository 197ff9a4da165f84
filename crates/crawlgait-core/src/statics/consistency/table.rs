//! The consistency of a whole torque table, under every sign convention of its joints.
//!
//! Each pose of the table is rebuilt from the table's own joint angles
//! ([`super::pose::pose_from_joint_angles`]) and its torques are checked
//! ([`super::torque_consistency_with`]) under each sign convention `s` (the claimed torque of
//! joint `k` is `s_k` times the table's): all `2^n` of them when the table has at most
//! [`TableConsistencySettings::max_sign_search_joints`] torque columns, else only the table's
//! own. A convention's score is the RMS of the distance over the *counted* poses: the table has
//! torques there, the rebuilt pose rests on the floor, every joint is within its limits (a
//! position-controlled simulator cannot have held a pose beyond them as commanded) and the check
//! was solved. Optionally the minimum-effort statics of the same pose are solved too, so that the
//! table's contact forces can be compared with ours at the same pose.
//!
//! Rows along alpha run in parallel (rayon), each in order with one warm start per convention
//! cleared at the row's start, so the result does not depend on the thread count.

use rayon::prelude::*;

use super::pose::{JointAnglePose, planar_joint_angles, pose_from_joint_angles};
use super::{ConsistencyScratch, ConsistencyStatus, TorqueClaim, torque_consistency_with};
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::ContactPoint;
use crate::statics::quasi_static::{
    Contact, StaticsScratch, StaticsSettings, StaticsSolution, StaticsStatus, WarmStart,
    solve_quasi_static_warm,
};
use crate::statics::table::TorqueTable;
use crate::statics::table_builder::contact_names;
use crate::{Error, Result};

/// Settings of [`table_consistency`].
#[derive(Debug, Clone, PartialEq)]
pub struct TableConsistencySettings {
    /// Friction, gravity and regularisation of the statics; its joint weights are those of the
    /// minimum-effort comparison (the distance weighs every claimed joint 1, so it is in N m).
    pub statics: StaticsSettings,
    /// Search all `2^n` sign conventions when the table has at most this many torque columns
    /// (default 6, 64 conventions); otherwise only the table's own convention is checked.
    pub max_sign_search_joints: usize,
    /// Also solve our minimum-effort statics at each pose (default true).
    pub with_min_effort: bool,
}

impl TableConsistencySettings {
    /// The defaults for `model` (the statics' defaults, a search up to 6 joints, with our
    /// minimum-effort solution).
    pub fn new(model: &CrawlModel) -> Self {
        Self {
            statics: StaticsSettings::new(&model.robot),
            max_sign_search_joints: 6,
            with_min_effort: true,
        }
    }
}

/// What happened at one pose of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseCheck {
    /// Checked under every convention.
    Checked,
    /// The table has no torques there.
    NoData,
    /// The table's joint angles do not rest on toes and elbows (a joint at or below the floor).
    NotOnFloor,
    /// No admissible contact forces balance the pose.
    PoseInfeasible,
    /// The solver gave no answer for some convention.
    NotConverged,
}

/// One pose of the table under one sign convention.
#[derive(Debug, Clone, PartialEq)]
pub struct ConventionResult {
    /// The distance to the nearest consistent torque vector (N m).
    pub distance_nm: f64,
    /// Claimed minus nearest consistent torque, per torque column (N m).
    pub residuals_nm: Vec<f64>,
    /// The contact forces of the nearest consistent torques (N, world), table contact order.
    pub forces_n: Vec<[f64; 3]>,
}

/// One pose of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseConsistency {
    /// Its index in the table's grid.
    pub index: usize,
    /// Its grid key `[theta3, theta4, alpha]` (rad).
    pub key_rad: [f64; 3],
    /// Whether and how it was checked.
    pub check: PoseCheck,
    /// Every joint within its URDF limits in the rebuilt pose.
    pub within_limits: bool,
    /// The toe-to-elbow distance the table's angles give on our links (m; NaN without data).
    pub elbow_distance_m: f64,
    /// Per convention (in [`TableConsistency::conventions`] order); empty unless checked.
    pub conventions: Vec<ConventionResult>,
    /// The table's torques as recorded, one per torque column (N m).
    pub table_torques_nm: Vec<f64>,
    /// Our minimum-effort contact forces at the same pose (N); empty when not computed.
    pub min_effort_forces_n: Vec<[f64; 3]>,
    /// Our minimum-effort torques at the table's joints (N m); empty when not computed.
    pub min_effort_torques_nm: Vec<f64>,
}

impl PoseConsistency {
    /// Whether the pose enters the scores (checked and within the joint limits).
    pub fn counted(&self) -> bool {
        self.check == PoseCheck::Checked && self.within_limits
    }
}

/// A sign convention's score over the counted poses.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConventionScore {
    /// The sign applied to each torque column (+1 the table's own, -1 flipped).
    pub signs: Vec<f64>,
    /// RMS of the distance (N m).
    pub rms_distance_nm: f64,
    /// Median of the distance (N m).
    pub median_distance_nm: f64,
}

/// The consistency of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableConsistency {
    /// The table's source.
    pub source: String,
    /// Its torque columns (the claimed joints).
    pub joints: Vec<String>,
    /// Contact names of the forces (toes then forearms, left then right).
    pub contact_names: Vec<String>,
    /// The contacts by group (`left toes`, `left forearm`, `right toes`, `right forearm`): a
    /// name and the indices into the forces.
    pub contact_groups: Vec<(String, Vec<usize>)>,
    /// The sign conventions checked (the table's own first), each a sign per torque column.
    pub conventions: Vec<Vec<f64>>,
    /// Their scores, in the same order.
    pub scores: Vec<ConventionScore>,
    /// The index of the best convention (lowest RMS distance).
    pub best: usize,
    /// Whether every convention was searched (else only the table's own).
    pub searched: bool,
    /// One entry per grid point of the table.
    pub poses: Vec<PoseConsistency>,
}

/// Per-thread buffers.
struct RowScratch {
    workspace: crate::model::Workspace,
    q: Vec<f64>,
    contact_points: Vec<ContactPoint>,
    contacts: Vec<Contact>,
    consistency: ConsistencyScratch,
    warm: Vec<WarmStart>,
    statics: StaticsScratch,
    solution: StaticsSolution,
    min_effort_warm: WarmStart,
    claims: Vec<TorqueClaim>,
}

/// Checks every pose of `table` against `model` (see the module documentation).
pub fn table_consistency(
    model: &CrawlModel,
    table: &TorqueTable,
    settings: &TableConsistencySettings,
) -> Result<TableConsistency> {
    settings.statics.validate(&model.robot)?;
    let joints: Vec<usize> = table
        .torque_names
        .iter()
        .map(|name| {
            model.robot.joint_id(name).map_err(|_| {
                Error::invalid_parameter(
                    format!("torque column {name} of table '{}'", table.source),
                    name,
                    format!("is not a joint of robot {}", model.robot.name()),
                )
            })
        })
        .collect::<Result<_>>()?;
    let probe: Vec<TorqueClaim> = joints.iter().map(|&j| TorqueClaim::new(j, 0.0)).collect();
    super::validate_claims(&model.robot, &probe)?;
    if planar_joint_angles(
        model,
        &table.angle_names,
        &vec![0.0; table.angle_names.len()],
    )
    .is_none()
    {
        return Err(Error::invalid_parameter(
            format!("angle columns of table '{}'", table.source),
            table.angle_names.join(", "),
            "the table must hold the ankle, knee, hip and shoulder pitch angles of one side to \
             rebuild its poses",
        ));
    }
    let n = joints.len();
    let searched = n <= settings.max_sign_search_joints;
    let conventions: Vec<Vec<f64>> = if searched {
        (0..1usize << n)
            .map(|bits| {
                (0..n)
                    .map(|k| if bits >> k & 1 == 1 { -1.0 } else { 1.0 })
                    .collect()
            })
            .collect()
    } else {
        vec![vec![1.0; n]]
    };
    let n_contacts = contact_names(model).len();
    let row_length = table.grid.alpha.count.max(1);
    let rows = table.grid.len() / row_length;
    let poses: Result<Vec<Vec<PoseConsistency>>> = (0..rows)
        .into_par_iter()
        .map_init(
            || RowScratch {
                workspace: model.workspace(),
                q: vec![0.0; model.robot.nq()],
                contact_points: Vec::with_capacity(n_contacts),
                contacts: Vec::with_capacity(n_contacts),
                consistency: ConsistencyScratch::new(&model.robot, n_contacts),
                warm: vec![WarmStart::new(); conventions.len()],
                statics: StaticsScratch::new(&model.robot, n_contacts),
                solution: StaticsSolution::empty(&model.robot, n_contacts),
                min_effort_warm: WarmStart::new(),
                claims: Vec::with_capacity(n),
            },
            |scratch, row| {
                scratch.warm.iter_mut().for_each(WarmStart::clear);
                scratch.min_effort_warm.clear();
                (row * row_length..(row + 1) * row_length)
                    .map(|index| {
                        check_pose(
                            model,
                            table,
                            settings,
                            &joints,
                            &conventions,
                            index,
                            scratch,
                        )
                    })
                    .collect()
            },
        )
        .collect();
    let poses: Vec<PoseConsistency> = poses?.into_iter().flatten().collect();
    let scores: Vec<ConventionScore> = conventions
        .iter()
        .enumerate()
        .map(|(c, signs)| {
            let distances: Vec<f64> = poses
                .iter()
                .filter(|p| p.counted())
                .map(|p| p.conventions[c].distance_nm)
                .collect();
            ConventionScore {
                signs: signs.clone(),
                rms_distance_nm: super::summary::rms(&distances),
                median_distance_nm: super::summary::median(&distances),
            }
        })
        .collect();
    let best = (0..scores.len())
        .min_by(|&a, &b| {
            scores[a]
                .rms_distance_nm
                .total_cmp(&scores[b].rms_distance_nm)
        })
        .unwrap_or(0);
    Ok(TableConsistency {
        source: table.source.clone(),
        joints: table.torque_names.clone(),
        contact_names: contact_names(model),
        contact_groups: contact_groups(model),
        conventions,
        scores,
        best,
        searched,
        poses,
    })
}

fn check_pose(
    model: &CrawlModel,
    table: &TorqueTable,
    settings: &TableConsistencySettings,
    joints: &[usize],
    conventions: &[Vec<f64>],
    index: usize,
    s: &mut RowScratch,
) -> Result<PoseConsistency> {
    let record = &table.poses[index];
    let mut out = PoseConsistency {
        index,
        key_rad: table.grid.point(index),
        check: PoseCheck::NoData,
        within_limits: false,
        elbow_distance_m: f64::NAN,
        conventions: Vec::new(),
        table_torques_nm: record.torques_nm.clone(),
        min_effort_forces_n: Vec::new(),
        min_effort_torques_nm: Vec::new(),
    };
    let angles = planar_joint_angles(model, &table.angle_names, &record.angles_rad);
    let Some(angles) = angles.filter(|a| record.status.is_ok() && a.iter().all(|v| v.is_finite()))
    else {
        clear_warm(s);
        return Ok(out);
    };
    let pose: JointAnglePose = match pose_from_joint_angles(
        model,
        angles,
        &mut s.workspace,
        &mut s.q,
        &mut s.contact_points,
        &mut s.contacts,
    ) {
        Ok(pose) => pose,
        Err(Error::Unreachable { .. } | Error::ArmUnreachable { .. }) => {
            out.check = PoseCheck::NotOnFloor;
            clear_warm(s);
            return Ok(out);
        }
        Err(e) => return Err(e),
    };
    out.elbow_distance_m = pose.elbow_distance_m;
    out.within_limits = pose.limit_violations.is_empty();
    if !pose.above_floor {
        out.check = PoseCheck::NotOnFloor;
        clear_warm(s);
        return Ok(out);
    }
    out.check = PoseCheck::Checked;
    for (c, signs) in conventions.iter().enumerate() {
        s.claims.clear();
        s.claims.extend(
            joints
                .iter()
                .zip(signs)
                .zip(&record.torques_nm)
                .map(|((&j, sign), t)| TorqueClaim::new(j, sign * t)),
        );
        let result = torque_consistency_with(
            &model.robot,
            &s.workspace,
            &s.contacts,
            &s.claims,
            &settings.statics,
            &mut s.consistency,
            Some(&mut s.warm[c]),
        )?;
        match result.status {
            ConsistencyStatus::Solved => {}
            ConsistencyStatus::PoseInfeasible => out.check = PoseCheck::PoseInfeasible,
            ConsistencyStatus::NotConverged => out.check = PoseCheck::NotConverged,
        }
        out.conventions.push(ConventionResult {
            distance_nm: result.distance_nm,
            residuals_nm: result.residuals_nm,
            forces_n: result
                .contact_forces_n
                .iter()
                .map(|f| [f.x, f.y, f.z])
                .collect(),
        });
    }
    if settings.with_min_effort {
        solve_quasi_static_warm(
            &model.robot,
            &s.workspace,
            &s.contacts,
            &settings.statics,
            &mut s.statics,
            &mut s.solution,
            &mut s.min_effort_warm,
        )?;
        if s.solution.status == StaticsStatus::Optimal {
            out.min_effort_forces_n = s
                .solution
                .contact_forces_n
                .iter()
                .map(|f| [f.x, f.y, f.z])
                .collect();
            out.min_effort_torques_nm = joints
                .iter()
                .map(|&j| s.solution.joint_torques_nm[j])
                .collect();
        }
    }
    if out.check != PoseCheck::Checked {
        out.conventions.clear();
    }
    Ok(out)
}

/// The contact groups of [`TableConsistency::contact_groups`], in the order of
/// [`contact_names`].
fn contact_groups(model: &CrawlModel) -> Vec<(String, Vec<usize>)> {
    let mut groups = Vec::new();
    let mut next = 0;
    for (side, word) in ["left", "right"].iter().enumerate() {
        for (kind, count) in [
            ("toes", model.frames.toes[side].len()),
            ("forearm", model.frames.forearms[side].len()),
        ] {
            groups.push((format!("{word} {kind}"), (next..next + count).collect()));
            next += count;
        }
    }
    groups
}

fn clear_warm(s: &mut RowScratch) {
    s.warm.iter_mut().for_each(WarmStart::clear);
    s.min_effort_warm.clear();
}

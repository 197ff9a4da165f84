//! The torque check of one frame: gravity plus the inertia of the motion, carried by the
//! frame's planned contacts, or by every body point on the floor when those cannot carry it.
//!
//! The frame's generalized velocity and acceleration come from finite differences of the motion
//! ([`super::rates`]); the inverse dynamics ([`crate::kinematics::inverse_dynamics`]) gives the
//! inertial force `M a + h`, which the quasi-static solver carries with gravity
//! ([`crate::statics::quasi_static::solve_loaded_into`]: friction cones, the base's six equations
//! exact, the weighted least-squares motor torques). The models, tried in order:
//!
//! 1. [`TorqueModel::PlannedContacts`]: the frame's own contacts;
//! 2. [`TorqueModel::FloorPoints`]: those plus every collision-shape point within
//!    `support_height_m` of the floor ([`super::floor_supports`]): the trunk's edge, the hip
//!    spheres, knees, toes, forearms, whatever touches in that pose;
//! 3. [`TorqueModel::UnboundedLeastSquares`]: on the same points, the least-squares forces with
//!    the cones dropped (points may pull, friction is unlimited): the robot cannot be carried at
//!    all, the figure says what the motors would need if it could;
//! 4. [`TorqueModel::Unbalanced`]: no support point balances the base (in the air); the joint
//!    rows of `g + M a + h` with whatever forces the least squares found.
//!
//! Every frame gets a torque figure from one of them, and the report names it. Its quasi-static
//! companion (the same supports without the inertial force) says how much of it inertia adds.

use nalgebra::Vector3;
use serde::Serialize;

use super::floor_supports::floor_points;
use super::rates::generalized_rates_into;
use crate::Result;
use crate::gait::frames::MotionFrame;
use crate::kinematics::inverse_dynamics::{DynamicsScratch, inverse_dynamics_into};
use crate::kinematics::jacobian::BASE_DOF;
use crate::model::{RobotModel, Workspace};
use crate::statics::quasi_static::{
    Contact, EQUILIBRIUM_TOLERANCE, StaticsScratch, StaticsSettings, StaticsSolution,
    StaticsStatus, WarmStart, solve_loaded_into,
};

/// Which supports and forces a frame's torque figure comes from (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TorqueModel {
    /// The frame's planned contacts carry it within their friction cones.
    PlannedContacts,
    /// The planned contacts cannot; every body point on the floor in that pose can.
    FloorPoints,
    /// Not even those within their cones: least-squares forces that may pull or slide.
    UnboundedLeastSquares,
    /// No support balances the base: the torques are not a balanced answer.
    Unbalanced,
}

impl TorqueModel {
    /// A short phrase for summaries.
    pub fn describe(self) -> &'static str {
        match self {
            Self::PlannedContacts => "the planned contacts",
            Self::FloorPoints => "every body point on the floor",
            Self::UnboundedLeastSquares => "unbounded least squares (cannot be carried)",
            Self::Unbalanced => "unbalanced (no support)",
        }
    }
}

/// The torque figure of one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTorque {
    /// Index of the frame.
    pub frame_index: usize,
    /// Its time (s).
    pub time_s: f64,
    /// Its segment.
    pub segment: String,
    /// Where the figure comes from.
    pub model: TorqueModel,
    /// The support points the model used (contact frame names, or collision links' points).
    pub supports: Vec<String>,
    /// Whether the frame's planned contacts carry gravity and inertia within their cones.
    pub planned_contacts_feasible: bool,
    /// Motor torques with inertia (N m, or N for prismatic joints), in the order of
    /// [`super::MotionReport::torque_joints`]; mimic followers folded onto their leader (0).
    pub torque_nm: Vec<f64>,
    /// The same supports without the inertial force (N m); `None` when they cannot carry the
    /// robot at rest within the cones.
    pub quasi_static_torque_nm: Option<Vec<f64>>,
    /// Largest `|tau| / (effort_scale * effort)` over the motors.
    pub peak_ratio: f64,
    /// Its joint.
    pub peak_joint: String,
    /// The same of the quasi-static torques.
    pub quasi_static_peak_ratio: Option<f64>,
    /// Largest `|tau - tau_quasi_static| / limit`: the inertial share, as a fraction of the limit.
    pub inertial_ratio: Option<f64>,
    /// Norm of the base rows of `g + M a + h - J^T f` (N and N m mixed): below 1e-9 but for
    /// `unbalanced`.
    pub base_residual: f64,
}

/// Why the planned contacts failed: the violation's text and value (N or N m).
pub(super) struct PlannedFailure {
    pub reason: String,
    pub value: f64,
}

/// Per-thread buffers of [`frame_torque`].
pub(super) struct TorqueScratch {
    dynamics: DynamicsScratch,
    v: Vec<f64>,
    a: Vec<f64>,
    slope: Vec<f64>,
    load: Vec<f64>,
    statics: StaticsScratch,
    solution: StaticsSolution,
    quasi: StaticsSolution,
    supports: Vec<Contact>,
    /// The working sets of the last frame's planned contacts (with the motion's inertia, and
    /// without), the start of the next frame's solves when it has the same contacts.
    warm_loaded: WarmStart,
    warm_quasi: WarmStart,
    /// The names of the contacts those working sets belong to.
    warm_contacts: Vec<String>,
}

impl TorqueScratch {
    pub(super) fn new(robot: &RobotModel) -> Self {
        let n = BASE_DOF + robot.nq();
        Self {
            dynamics: DynamicsScratch::new(robot),
            v: vec![0.0; n],
            a: vec![0.0; n],
            slope: vec![0.0; n],
            load: vec![0.0; n],
            statics: StaticsScratch::new(robot, 0),
            solution: StaticsSolution::empty(robot, 0),
            quasi: StaticsSolution::empty(robot, 0),
            supports: Vec::new(),
            warm_loaded: WarmStart::new(),
            warm_quasi: WarmStart::new(),
            warm_contacts: Vec::new(),
        }
    }

    /// Forgets the last frame's working sets: the next frame starts cold (as the first frame
    /// of each of [`super::check_motion`]'s fixed runs of frames, so that the results do not
    /// depend on how the frames are shared among threads).
    pub(super) fn forget_working_sets(&mut self) {
        self.warm_loaded.clear();
        self.warm_quasi.clear();
        self.warm_contacts.clear();
    }

    /// Keeps the working sets only if `planned` are the contacts they belong to.
    fn keep_working_sets_for(&mut self, planned: &[Contact]) {
        let same = self.warm_contacts.len() == planned.len()
            && self
                .warm_contacts
                .iter()
                .zip(planned)
                .all(|(a, b)| *a == b.name);
        if !same {
            self.forget_working_sets();
            self.warm_contacts
                .extend(planned.iter().map(|c| c.name.clone()));
        }
    }
}

/// Settings of the torque check (from [`super::CheckSettings`]).
pub(super) struct TorqueSettings<'a> {
    pub statics: &'a StaticsSettings,
    pub effort_scale: f64,
    pub inertia: bool,
    pub support_height_m: f64,
}

/// The largest `|tau| / limit` over the motors with a positive effort limit, and its joint.
pub(super) fn peak(robot: &RobotModel, torques: &[f64], scale: f64) -> (f64, usize) {
    let mut best = (0.0, 0);
    for (j, joint) in robot.joints().iter().enumerate() {
        let limit = scale * joint.limits.effort;
        if joint.mimic.is_some() || !(limit.is_finite() && limit > 0.0) {
            continue;
        }
        let ratio = torques[j].abs() / limit;
        if ratio > best.0 {
            best = (ratio, j);
        }
    }
    best
}

/// The quasi-static companion: `contacts` without the inertial force (`planned`: they are the
/// frame's planned contacts, whose last working set starts the solve).
fn quasi_static(
    robot: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    planned: bool,
    settings: &TorqueSettings,
    s: &mut TorqueScratch,
) -> Result<Option<Vec<f64>>> {
    s.load.fill(0.0);
    solve_loaded_into(
        robot,
        workspace,
        contacts,
        settings.statics,
        &s.load,
        &mut s.statics,
        &mut s.quasi,
        planned.then_some(&mut s.warm_quasi),
    )?;
    Ok((s.quasi.status == StaticsStatus::Optimal).then(|| s.quasi.joint_torques_nm.clone()))
}

/// Why `solution` (not optimal) on `contacts` fails: the base's equations, or the cone worst
/// violated by the unbounded least-squares forces, and by how much.
fn diagnose(solution: &StaticsSolution, contacts: &[Contact], mu: f64) -> PlannedFailure {
    let what = if solution.status == StaticsStatus::NotConverged {
        "not converged"
    } else {
        "infeasible"
    };
    if contacts.is_empty() || solution.equilibrium_residual >= EQUILIBRIUM_TOLERANCE {
        return PlannedFailure {
            reason: format!(
                "{what}: the planned contacts cannot meet the base's six equations \
                 (residual, N and N m)"
            ),
            value: solution.equilibrium_residual,
        };
    }
    let (slack, worst) = solution
        .contact_forces_n
        .iter()
        .enumerate()
        .map(|(c, f)| (mu * f.z - f.x.hypot(f.y), c))
        .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
    let f: Vector3<f64> = solution.contact_forces_n[worst];
    PlannedFailure {
        reason: format!(
            "{what}: cone slack at {} (unbounded least squares: f_n {:.3} N, |f_t| {:.3} N)",
            contacts[worst].name,
            f.z,
            f.x.hypot(f.y)
        ),
        value: slack,
    }
}

/// The torque figure of frame `index` (forward kinematics and centre of mass of it in
/// `workspace`; `planned` its contacts, named), and the reason its planned contacts fail if
/// they do.
pub(super) fn frame_torque(
    robot: &RobotModel,
    frames: &[MotionFrame],
    index: usize,
    workspace: &Workspace,
    planned: &[Contact],
    settings: &TorqueSettings,
    s: &mut TorqueScratch,
) -> Result<(FrameTorque, Option<PlannedFailure>)> {
    let frame = &frames[index];
    if settings.inertia {
        generalized_rates_into(frames, index, &mut s.v, &mut s.a, &mut s.slope);
        // Linear in gravity: without it, the result is the inertial force M a + h alone.
        inverse_dynamics_into(
            robot,
            workspace,
            &s.v,
            &s.a,
            &Vector3::zeros(),
            &mut s.dynamics,
            &mut s.load,
        );
    } else {
        s.load.fill(0.0);
    }
    let mu = settings.statics.friction_coefficient;
    let mut failure = None;
    let mut model = TorqueModel::PlannedContacts;
    let mut feasible = false;
    if !planned.is_empty() {
        s.keep_working_sets_for(planned);
        solve_loaded_into(
            robot,
            workspace,
            planned,
            settings.statics,
            &s.load,
            &mut s.statics,
            &mut s.solution,
            Some(&mut s.warm_loaded),
        )?;
        feasible = s.solution.status == StaticsStatus::Optimal;
        if !feasible {
            failure = Some(diagnose(&s.solution, planned, mu));
        }
    }
    s.supports.clear();
    s.supports.extend_from_slice(planned);
    if !feasible {
        floor_points(robot, workspace, settings.support_height_m, &mut s.supports);
        solve_loaded_into(
            robot,
            workspace,
            &s.supports,
            settings.statics,
            &s.load,
            &mut s.statics,
            &mut s.solution,
            None,
        )?;
        model = match s.solution.status {
            StaticsStatus::Optimal => TorqueModel::FloorPoints,
            _ if s.solution.equilibrium_residual < EQUILIBRIUM_TOLERANCE => {
                TorqueModel::UnboundedLeastSquares
            }
            _ => TorqueModel::Unbalanced,
        };
    }
    let torque_nm = s.solution.joint_torques_nm.clone();
    let base_residual = s.solution.equilibrium_residual;
    let supports = std::mem::take(&mut s.supports);
    let quasi_static_torque_nm = if settings.inertia {
        let planned_supports = model == TorqueModel::PlannedContacts;
        quasi_static(robot, workspace, &supports, planned_supports, settings, s)?
    } else if model == TorqueModel::PlannedContacts || model == TorqueModel::FloorPoints {
        Some(torque_nm.clone())
    } else {
        None
    };
    let scale = settings.effort_scale;
    let (peak_ratio, peak_joint) = peak(robot, &torque_nm, scale);
    let quasi_static_peak_ratio = quasi_static_torque_nm
        .as_ref()
        .map(|t| peak(robot, t, scale).0);
    let inertial_ratio = quasi_static_torque_nm.as_ref().map(|t| {
        let difference: Vec<f64> = torque_nm.iter().zip(t).map(|(a, b)| a - b).collect();
        peak(robot, &difference, scale).0
    });
    let names = supports.iter().map(|c| c.name.clone()).collect();
    s.supports = supports;
    Ok((
        FrameTorque {
            frame_index: index,
            time_s: frame.time_s,
            segment: frame.segment.clone(),
            model,
            supports: names,
            planned_contacts_feasible: feasible,
            torque_nm,
            quasi_static_torque_nm,
            peak_ratio,
            peak_joint: robot.joints()[peak_joint].name.clone(),
            quasi_static_peak_ratio,
            inertial_ratio,
            base_residual,
        },
        failure,
    ))
}

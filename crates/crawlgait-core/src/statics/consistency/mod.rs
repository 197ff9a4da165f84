//! Whether a claimed torque vector is statically consistent with a pose, and how far it is from
//! the nearest one that is.
//!
//! # Why
//!
//! The crawl's closed chain rests on more contacts than the six balance equations determine, so a
//! pose has a whole *set* of torque vectors `u(f) = F (g_q - J_q^T f)` (motor torques, mimic
//! followers folded, see [`super::quasi_static`]), one for each admissible force distribution `f`:
//! balanced (`A f = b`, the base's six equations, exact) and inside the friction cones. A
//! simulator's settle returns one member of that set, our minimum-effort solution another; two
//! tables are therefore not comparable value by value. What can be asked of a foreign torque
//! vector `t` on some joints `J` is its distance to the set:
//!
//! ```text
//! d(t) = min_f sqrt( sum_{j in J} w_j (t_j - u_j(f))^2 )   s.t.   A f = b,  f_c in cone_c
//! ```
//!
//! (`w_j` the claim's weight, 1 by default, so that `d` is in N m). It is zero exactly when some
//! admissible contact forces produce the claimed torques, and the minimiser is the contact-force
//! distribution that comes closest.
//!
//! # Method
//!
//! `d^2` is the quasi-static objective with the target shifted: `c = sqrt(W) F g_q` becomes
//! `sqrt(W) (F g_q - t)`, the weights of the unclaimed joints are zero. So the same exact solver
//! runs (closed form, the certified working set of lifting and sliding contacts, Clarabel's SOCP
//! when neither certifies), with its Tikhonov term `eps ||f||^2` selecting the least-norm forces
//! among the minimisers; by convexity it raises `d^2` by at most `eps ||f*||^2`, the same bound as
//! for the torque table (about 1e-5 N m). A pose with no admissible force distribution at all
//! has no consistent torque vector: that is a status, not an error.
//!
//! Submodules: [`pose`] builds a crawl pose from a table's own joint angles, [`table`] runs the
//! check over a whole torque table under every sign convention of its joints, [`summary`] says
//! which joints and which parts of the grid agree.

pub mod pose;
pub mod summary;
pub mod table;
#[cfg(test)]
mod tests;

use nalgebra::Vector3;

use super::quasi_static::solve::solve_toward_target;
use super::quasi_static::{
    Contact, StaticsScratch, StaticsSettings, StaticsSolution, StaticsStatus, WarmStart,
};
use crate::model::{RobotModel, Workspace};
use crate::{Error, Result};

/// The working set's answer is accepted when the weighted torques are provably within this
/// (N m, times `max(1, sqrt(d^2))`) of the exact nearest ones: the size of the Tikhonov term's
/// bias (about 1e-5 N m). The quasi-static table's 5e-7 sent 45 % of consistent claims to
/// Clarabel (7 % with this), whose answer takes ten times longer for the same precision.
pub const CERTIFICATE_TOLERANCE_NM: f64 = 1e-5;

/// One claimed motor torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueClaim {
    /// The joint (model index); it must be a motor, not a mimic follower.
    pub joint: usize,
    /// The claimed motor torque (N m).
    pub torque_nm: f64,
    /// Its weight `w_j > 0` in the distance (1: the distance is in N m).
    pub weight: f64,
}

impl TorqueClaim {
    /// A claim of weight 1.
    pub fn new(joint: usize, torque_nm: f64) -> Self {
        Self {
            joint,
            torque_nm,
            weight: 1.0,
        }
    }
}

/// Whether the distance could be computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConsistencyStatus {
    /// The nearest consistent torque vector was found (certified or by Clarabel).
    Solved,
    /// No admissible contact forces balance the pose at all: no torque vector is consistent.
    PoseInfeasible,
    /// The conic solver stopped without an answer.
    NotConverged,
}

/// The result of [`torque_consistency`].
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueConsistency {
    /// Solved, or why not.
    pub status: ConsistencyStatus,
    /// `d`: the weighted Euclidean distance (N m for weights 1) from the claim to the nearest
    /// statically consistent torque vector; NaN unless solved.
    pub distance_nm: f64,
    /// Per claim, in the claims' order: claimed minus nearest consistent torque (N m).
    pub residuals_nm: Vec<f64>,
    /// The nearest consistent motor torques, every joint (`nq`, N m; followers zero).
    pub nearest_torques_nm: Vec<f64>,
    /// The contact forces that produce them (N, world frame), one per contact.
    pub contact_forces_n: Vec<Vector3<f64>>,
    /// Which path solved it (`"closed-form"`, `"active-set"`, `"clarabel"`).
    pub solver: &'static str,
}

/// Reusable buffers for [`torque_consistency_with`] (one per thread).
#[derive(Debug, Clone)]
pub struct ConsistencyScratch {
    statics: StaticsScratch,
    solution: StaticsSolution,
    settings: Option<StaticsSettings>,
    target: Vec<f64>,
}

impl ConsistencyScratch {
    /// Buffers for `model` with `n_contacts` contacts.
    pub fn new(model: &RobotModel, n_contacts: usize) -> Self {
        Self {
            statics: StaticsScratch::new(model, n_contacts),
            solution: StaticsSolution::empty(model, n_contacts),
            settings: None,
            target: vec![0.0; model.nq()],
        }
    }
}

/// Checks `claims` against `model`: joints in range and motors, each at most once, torques
/// finite, weights finite and positive.
pub fn validate_claims(model: &RobotModel, claims: &[TorqueClaim]) -> Result<()> {
    if claims.is_empty() {
        return Err(Error::invalid_parameter(
            "claimed torques",
            "none",
            "claim the torque of at least one joint",
        ));
    }
    let mut seen = vec![false; model.nq()];
    for claim in claims {
        let Some(joint) = model.joints().get(claim.joint) else {
            return Err(Error::OutOfRange {
                field: "claimed joint index".into(),
                value: claim.joint as f64,
                min: 0.0,
                max: model.nq().saturating_sub(1) as f64,
                unit: "",
            });
        };
        if let Some(mimic) = joint.mimic {
            return Err(Error::invalid_parameter(
                format!("claimed torque of {}", joint.name),
                claim.torque_nm,
                format!(
                    "{} follows {}: claim the torque of its motor {} instead",
                    joint.name,
                    model.joints()[mimic.leader].name,
                    model.joints()[mimic.leader].name
                ),
            ));
        }
        if std::mem::replace(&mut seen[claim.joint], true) {
            return Err(Error::invalid_parameter(
                format!("claimed torque of {}", joint.name),
                claim.torque_nm,
                "the joint is claimed twice",
            ));
        }
        crate::error::ensure_finite(
            &format!("claimed torque of {}", joint.name),
            claim.torque_nm,
        )?;
        if !claim.weight.is_finite() || claim.weight <= 0.0 {
            return Err(Error::invalid_parameter(
                format!("weight of the claimed torque of {}", joint.name),
                claim.weight,
                "weights must be finite and > 0",
            ));
        }
    }
    Ok(())
}

/// The distance of `claims` to the torque vectors that are statically consistent with the pose
/// in `workspace` (after forward kinematics and centre of mass) resting on `contacts`, under
/// `settings` (friction, gravity, regularisation; its joint weights are not used), with the
/// contact forces of the nearest one. See the module documentation.
pub fn torque_consistency(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    claims: &[TorqueClaim],
    settings: &StaticsSettings,
) -> Result<TorqueConsistency> {
    let mut scratch = ConsistencyScratch::new(model, contacts.len());
    torque_consistency_with(
        model,
        workspace,
        contacts,
        claims,
        settings,
        &mut scratch,
        None,
    )
}

/// As [`torque_consistency`] with reusable buffers and, optionally, the working set of a
/// neighbouring pose's check of the same joints (see [`WarmStart`]; it is updated).
pub fn torque_consistency_with(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    claims: &[TorqueClaim],
    settings: &StaticsSettings,
    scratch: &mut ConsistencyScratch,
    warm: Option<&mut WarmStart>,
) -> Result<TorqueConsistency> {
    validate_claims(model, claims)?;
    let mut weighted = scratch.settings.take().unwrap_or_else(|| settings.clone());
    weighted.clone_from(settings);
    weighted.joint_weights.clear();
    weighted.joint_weights.resize(model.nq(), 0.0);
    scratch.target.clear();
    scratch.target.resize(model.nq(), 0.0);
    for claim in claims {
        weighted.joint_weights[claim.joint] = claim.weight;
        scratch.target[claim.joint] = claim.torque_nm;
    }
    let outcome = solve_toward_target(
        model,
        workspace,
        contacts,
        &weighted,
        &mut scratch.statics,
        &mut scratch.solution,
        warm,
        &scratch.target,
        CERTIFICATE_TOLERANCE_NM,
    );
    scratch.settings = Some(weighted);
    outcome?;
    let solution = &scratch.solution;
    let status = match solution.status {
        StaticsStatus::Optimal => ConsistencyStatus::Solved,
        StaticsStatus::Infeasible => ConsistencyStatus::PoseInfeasible,
        StaticsStatus::NotConverged => ConsistencyStatus::NotConverged,
    };
    let solved = status == ConsistencyStatus::Solved;
    let residuals_nm: Vec<f64> = claims
        .iter()
        .map(|c| {
            if solved {
                c.torque_nm - solution.joint_torques_nm[c.joint]
            } else {
                f64::NAN
            }
        })
        .collect();
    let distance_nm = claims
        .iter()
        .zip(&residuals_nm)
        .map(|(c, r)| c.weight * r * r)
        .sum::<f64>()
        .sqrt();
    Ok(TorqueConsistency {
        status,
        distance_nm,
        residuals_nm,
        nearest_torques_nm: solution.joint_torques_nm.clone(),
        contact_forces_n: solution.contact_forces_n.clone(),
        solver: solution.solver,
    })
}

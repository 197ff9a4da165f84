//! The torque rule of the cycle's timing: how much a segment must be slowed so that its torques
//! with inertia stay within the effort limits (see [`super::CycleSettings::respect_torque_limits`]).

use super::{SEGMENT_NAMES, SEGMENTS};
use crate::Result;
use crate::gait::frames::MotionFrame;
use crate::kinematics::crawl_model::CrawlModel;

/// The share of the effort limits a segment slowed for its torques aims at.
const TORQUE_TARGET: f64 = 0.95;
/// The slowdown per round of a segment with a frame its planned contacts carry at rest only.
const INERTIA_INFEASIBLE_SLOWDOWN: f64 = 1.25;

/// Per segment, the factor its duration must grow by so that its torques with inertia stay within
/// [`TORQUE_TARGET`] of the effort limits, from the frames' checks (1 when they do). Inertial
/// torques of a rest-to-rest segment scale with 1 / duration^2, so with the largest quasi-static
/// share `q` and the largest inertial share `i` of the segment's frames (|tau - tau_qs| / limit;
/// a bound, by the triangle inequality) the factor is `sqrt(i / (TORQUE_TARGET - q))`. Only the
/// frames carried by their planned contacts count (the others' figures are not the plan's), and
/// a segment whose quasi-static torques alone reach the target is left alone: time cannot help.
/// In a segment whose every frame its planned contacts carry at rest, a frame they cannot carry
/// with its inertia (the friction cones or the unilateral contacts fail) slows the segment by
/// [`INERTIA_INFEASIBLE_SLOWDOWN`] a round (a segment they cannot carry at rest is not a matter
/// of time).
pub(super) fn torque_slowdowns(
    model: &CrawlModel,
    frames: &[MotionFrame],
) -> Result<[f64; SEGMENTS]> {
    use crate::gait::checks::{CheckSettings, TorqueModel, check_motion};
    let report = check_motion(&model.robot, frames, &CheckSettings::default())?;
    let mut factors = [1.0; SEGMENTS];
    for (k, factor) in factors.iter_mut().enumerate() {
        let mut peak: f64 = 0.0;
        let mut quasi_static: f64 = 0.0;
        let mut inertial: f64 = 0.0;
        let segment = || {
            report
                .frame_torques
                .iter()
                .filter(|f| f.segment == SEGMENT_NAMES[k])
        };
        let at_rest = segment().all(|f| f.quasi_static_torque_nm.is_some());
        if at_rest && segment().any(|f| !f.planned_contacts_feasible) {
            *factor = INERTIA_INFEASIBLE_SLOWDOWN;
        }
        for f in segment().filter(|f| f.model == TorqueModel::PlannedContacts) {
            peak = peak.max(f.peak_ratio);
            quasi_static = quasi_static.max(f.quasi_static_peak_ratio.unwrap_or(0.0));
            inertial = inertial.max(f.inertial_ratio.unwrap_or(0.0));
        }
        if peak > 1.0 && quasi_static < TORQUE_TARGET {
            let needed = (inertial / (TORQUE_TARGET - quasi_static)).sqrt() * 1.02;
            *factor = factor.max(needed);
        }
    }
    Ok(factors)
}

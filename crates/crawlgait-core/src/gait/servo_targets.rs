//! The joint targets a position-servoed robot is sent so that, under the load the plan puts on
//! it, its joints sit where the plan has them.
//!
//! A position servo with stiffness `k` (N m/rad) that must apply a torque `tau` settles `tau / k`
//! away from its target. The plan's poses are exact; commanded as they are, every loaded joint
//! sags by its torque over its stiffness, and in a crawl the sag is not harmless: with toes,
//! forearms and trunk on the floor at once the support is statically indeterminate, so how the
//! load is shared is set by these deflections rather than by the plan. On the embedded Nao in
//! `crawlgait-sim` the uncompensated cycle leaned on a forearm that was meant to lift
//! (`left_arm_forward`), and its shoulder pitch sat at its torque limit in 10 % of the steps at
//! friction 0.7 and 1.0; with the targets below, under 2 % at 0.4, 0.7 and 1.0 (README,
//! "Physics").
//!
//! The target of each motor is `q + tau / k` with `tau` the checks' torque of the frame
//! (gravity and the motion's inertia, carried by the frame's planned contacts:
//! [`crate::gait::checks::FrameTorque`]) and `k = position_gain_per_effort * effort`, the servo
//! model of `crawlgait-sim` ([`DEFAULT_POSITION_GAIN_PER_EFFORT`]); clamped to the joint's limits,
//! mimic followers set from their leader. The stiffness of the real Nao's motor boards is not
//! published: the gain is a stated assumption (a setting), and 0 sends the plan's angles as they
//! are.

use crate::gait::checks::MotionReport;
use crate::gait::frames::MotionFrame;
use crate::model::RobotModel;
use crate::{Error, Result};

/// Servo stiffness per N m of effort limit (N m/rad per N m, i.e. 1/rad) assumed by default: a
/// motor reaches its effort limit 0.05 rad (2.9 deg) away from its target. `crawlgait-sim`'s
/// servos use the same default.
pub const DEFAULT_POSITION_GAIN_PER_EFFORT: f64 = 20.0;

/// Per frame, the servo targets (rad, model order) for `frames` under the torques of `report`
/// (the checks of exactly these frames), with stiffness `gain_per_effort * effort` per motor.
/// The targets of the last frame are those of the first when the two frames have the same
/// joints (a cycle that repeats keeps doing so). `gain_per_effort` 0 returns the frames' angles.
pub fn servo_targets(
    robot: &RobotModel,
    frames: &[MotionFrame],
    report: &MotionReport,
    gain_per_effort: f64,
) -> Result<Vec<Vec<f64>>> {
    crate::error::ensure_finite("servo gain per effort", gain_per_effort)?;
    if gain_per_effort < 0.0 {
        return Err(Error::invalid_parameter(
            "servo gain per effort",
            gain_per_effort,
            "must be 0 (no compensation) or positive",
        ));
    }
    let mut targets: Vec<Vec<f64>> = frames.iter().map(|f| f.q.clone()).collect();
    if gain_per_effort == 0.0 {
        return Ok(targets);
    }
    if report.frame_torques.len() != frames.len() {
        return Err(Error::Dimension {
            what: "frame torques of the checks against the frames".into(),
            expected: frames.len(),
            actual: report.frame_torques.len(),
        });
    }
    // The report's torque columns, as model joints.
    let columns: Vec<usize> = report
        .torque_joints
        .iter()
        .map(|name| robot.joint_id(name))
        .collect::<Result<_>>()?;
    for (i, (target, torque)) in targets.iter_mut().zip(&report.frame_torques).enumerate() {
        if torque.frame_index != i || torque.torque_nm.len() != columns.len() {
            return Err(Error::Dimension {
                what: format!("torques of frame {i} in the checks"),
                expected: columns.len(),
                actual: torque.torque_nm.len(),
            });
        }
        for (&j, &tau) in columns.iter().zip(&torque.torque_nm) {
            let joint = &robot.joints()[j];
            let effort = joint.limits.effort;
            if joint.mimic.is_some() || !(effort.is_finite() && effort > 0.0) {
                continue;
            }
            let k = gain_per_effort * effort;
            let l = joint.limits;
            target[j] = (target[j] + tau / k).clamp(l.lower, l.upper);
        }
        robot.enforce_mimic(target);
    }
    if let (Some(first), Some(last)) = (frames.first(), frames.last()) {
        let same = first
            .q
            .iter()
            .zip(&last.q)
            .all(|(a, b)| (a - b).abs() <= 1e-9);
        if frames.len() > 1 && same {
            let start = targets[0].clone();
            *targets.last_mut().expect("at least two frames") = start;
        }
    }
    Ok(targets)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::checks::{CheckSettings, check_motion};
    use crate::gait::frames::PhaseKind;
    use nalgebra::IsometryMatrix3;

    fn hanging_frames(robot: &RobotModel) -> Vec<MotionFrame> {
        // The robot hanging by its root in the air (no contacts): gravity loads every joint.
        let mut q = robot.neutral_configuration();
        for (j, joint) in robot.joints().iter().enumerate() {
            if joint.mimic.is_none() {
                q[j] = 0.5 * (joint.limits.lower.max(-0.3) + joint.limits.upper.min(0.3));
            }
        }
        robot.enforce_mimic(&mut q);
        let base = IsometryMatrix3::translation(0.0, 0.0, 1.0);
        (0..3)
            .map(|i| MotionFrame {
                time_s: i as f64 * 0.02,
                q: q.clone(),
                base,
                phase: PhaseKind::OpenChain,
                segment: "hold".into(),
                contacts: Vec::new(),
            })
            .collect()
    }

    #[test]
    fn targets_are_the_angles_plus_torque_over_stiffness() {
        let robot = crate::model::load_robot("nao").unwrap();
        let frames = hanging_frames(&robot);
        let report = check_motion(&robot, &frames, &CheckSettings::default()).unwrap();
        let targets = servo_targets(&robot, &frames, &report, 20.0).unwrap();
        let mut moved = 0;
        for (i, frame) in frames.iter().enumerate() {
            let torque = &report.frame_torques[i].torque_nm;
            for (c, name) in report.torque_joints.iter().enumerate() {
                let j = robot.joint_id(name).unwrap();
                let joint = &robot.joints()[j];
                if let Some(m) = joint.mimic {
                    let want = m.multiplier * targets[i][m.leader] + m.offset;
                    assert!(
                        (targets[i][j] - want).abs() < 1e-12,
                        "{name} follows its leader"
                    );
                    continue;
                }
                let l = joint.limits;
                let want = (frame.q[j] + torque[c] / (20.0 * l.effort)).clamp(l.lower, l.upper);
                assert!(
                    (targets[i][j] - want).abs() < 1e-12,
                    "{name}: {} vs {want}",
                    targets[i][j]
                );
                if (targets[i][j] - frame.q[j]).abs() > 1e-4 {
                    moved += 1;
                }
            }
        }
        assert!(
            moved > 10,
            "gravity loads the joints of a hanging robot: {moved} moved"
        );
        // A repeating motion keeps repeating: the last frame's targets are the first's.
        assert_eq!(targets[0], targets[2]);
        // No gain, no change.
        let plain = servo_targets(&robot, &frames, &report, 0.0).unwrap();
        assert!(plain.iter().zip(&frames).all(|(t, f)| *t == f.q));
    }

    #[test]
    fn a_bad_gain_or_a_foreign_report_is_refused() {
        let robot = crate::model::load_robot("nao").unwrap();
        let frames = hanging_frames(&robot);
        let report = check_motion(&robot, &frames, &CheckSettings::default()).unwrap();
        for gain in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(
                servo_targets(&robot, &frames, &report, gain).is_err(),
                "{gain}"
            );
        }
        assert!(servo_targets(&robot, &frames[..2], &report, 20.0).is_err());
    }
}

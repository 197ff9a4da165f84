//! The stroke's weighted torque integral, the quantity the optimization lowers, in a form that a
//! plan and a physics run can both give (issue #12 item 9: the optimization validated in physics,
//! as the thesis did in V-REP).
//!
//! The seed's cost (4.29) weighs the squared ankle, knee, hip and shoulder pitch torques of one
//! side. A physics run is not exactly symmetric, so both sides count here, each by half:
//!
//! `J = integral over the stroke of sum_k w_k (tau_k,left^2 + tau_k,right^2) / 2 dt` (N^2 m^2 s),
//!
//! per cycle. For a symmetric plan this is the seed's torque integral on the cycle's own time
//! base (the stroke as the cycle plays it, time warp included), not on the cost model's samples.

use crate::gait::checks::FrameTorque;
use crate::kinematics::crawl_model::CrawlModel;
use crate::{Error, Result};

/// The name of the closed-chain stroke segment in a cycle.
pub const STROKE_SEGMENT: &str = "stroke";

/// The joints and weights of the seed's torque cost.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedTorqueWeights {
    /// `[ankle, knee, hip, shoulder][left, right]` joint names.
    pub joints: [[String; 2]; 4],
    /// Their weights (the cost's `weights`).
    pub weights: [f64; 4],
}

impl SeedTorqueWeights {
    /// The planar pitch joints of `model` with the cost's `weights`.
    pub fn new(model: &CrawlModel, weights: [f64; 4]) -> Self {
        let joints = model
            .joints
            .planar
            .map(|sides| sides.map(|j| model.robot.joints()[j].name.clone()));
        Self { joints, weights }
    }

    /// The eight joint names, ankle to shoulder, left before right.
    pub fn names(&self) -> Vec<&str> {
        self.joints.iter().flatten().map(String::as_str).collect()
    }

    /// Each joint's weight in `J`: half its role's.
    pub fn joint_weight(&self, name: &str) -> Option<f64> {
        self.joints
            .iter()
            .zip(self.weights)
            .find(|(sides, _)| sides.iter().any(|n| n == name))
            .map(|(_, w)| 0.5 * w)
    }

    /// `sum_k w_k (f(left_k) + f(right_k)) / 2`, where `f` gives a joint's squared torque (or its
    /// integral). Errors naming the joint `f` has no value for.
    pub fn combine(&self, what: &str, f: impl Fn(&str) -> Option<f64>) -> Result<f64> {
        let mut sum = 0.0;
        for (sides, w) in self.joints.iter().zip(self.weights) {
            for name in sides {
                let value = f(name).ok_or_else(|| Error::Solver {
                    what: what.to_string(),
                    message: format!("no torque for joint {name}"),
                })?;
                sum += w * 0.5 * value;
            }
        }
        Ok(sum)
    }
}

/// Each of `joints`' torque-squared integral over the stroke per cycle (N^2 m^2 s) from the
/// quasi-static torques of a checked motion's stroke frames (its
/// [`crate::gait::checks::MotionReport`]'s `torque_joints` and `frame_torques`; trapezoidal
/// rule between consecutive frames of each stroke, averaged over the strokes). Errors when the
/// motion has no stroke, when a joint is not among `torque_joints`, or when a stroke frame has
/// no quasi-static torques (its planned contacts cannot carry it): a prediction that cannot see
/// a frame is a failed one, not a smaller number.
pub fn predicted_joint_integrals(
    torque_joints: &[String],
    frames: &[FrameTorque],
    joints: &[&str],
) -> Result<Vec<f64>> {
    let what = "the stroke's quasi-static torque integral";
    let columns: Vec<usize> = joints
        .iter()
        .map(|name| {
            torque_joints
                .iter()
                .position(|j| j == name)
                .ok_or_else(|| Error::Solver {
                    what: what.to_string(),
                    message: format!("no torque for joint {name}"),
                })
        })
        .collect::<Result<_>>()?;
    let mut strokes: Vec<Vec<f64>> = Vec::new();
    let mut previous: Option<(usize, f64, Vec<f64>)> = None;
    for frame in frames {
        if frame.segment != STROKE_SEGMENT {
            previous = None;
            continue;
        }
        let tau = frame
            .quasi_static_torque_nm
            .as_ref()
            .ok_or_else(|| Error::Solver {
                what: what.to_string(),
                message: format!(
                    "the stroke frame {} at {:.3} s has no quasi-static torques (its planned \
                     contacts cannot carry it)",
                    frame.frame_index, frame.time_s
                ),
            })?;
        let squares: Vec<f64> = columns.iter().map(|&c| tau[c] * tau[c]).collect();
        match (&previous, strokes.last_mut()) {
            (Some((i, t, before)), Some(last)) if i + 1 == frame.frame_index => {
                for (k, sum) in last.iter_mut().enumerate() {
                    *sum += 0.5 * (before[k] + squares[k]) * (frame.time_s - t);
                }
            }
            _ => strokes.push(vec![0.0; columns.len()]),
        }
        previous = Some((frame.frame_index, frame.time_s, squares));
    }
    if strokes.is_empty() {
        return Err(Error::Solver {
            what: what.to_string(),
            message: format!("the motion has no frame of segment {STROKE_SEGMENT:?}"),
        });
    }
    let n = strokes.len() as f64;
    Ok((0..columns.len())
        .map(|k| strokes.iter().map(|s| s[k]).sum::<f64>() / n)
        .collect())
}

/// `J` per cycle from the quasi-static torques of the stroke frames: the weighted combination
/// of [`predicted_joint_integrals`] of the seed's joints.
pub fn predicted_stroke_integral(
    torque_joints: &[String],
    frames: &[FrameTorque],
    weights: &SeedTorqueWeights,
) -> Result<f64> {
    let names = weights.names();
    let per_joint = predicted_joint_integrals(torque_joints, frames, &names)?;
    weights.combine("the stroke's quasi-static torque integral", |name| {
        names.iter().position(|n| *n == name).map(|i| per_joint[i])
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::checks::TorqueModel;

    fn weights() -> SeedTorqueWeights {
        SeedTorqueWeights {
            joints: [
                ["LA".into(), "RA".into()],
                ["LK".into(), "RK".into()],
                ["LH".into(), "RH".into()],
                ["LS".into(), "RS".into()],
            ],
            weights: [1.0, 1.0, 1.0, 5.0],
        }
    }

    fn frame(i: usize, t: f64, segment: &str, tau: Option<Vec<f64>>) -> FrameTorque {
        FrameTorque {
            frame_index: i,
            time_s: t,
            segment: segment.into(),
            model: TorqueModel::PlannedContacts,
            supports: vec![],
            planned_contacts_feasible: tau.is_some(),
            torque_nm: vec![0.0; 9],
            quasi_static_torque_nm: tau,
            peak_ratio: 0.0,
            peak_joint: String::new(),
            quasi_static_peak_ratio: None,
            inertial_ratio: None,
            base_residual: 0.0,
        }
    }

    fn predicted(frames: &[FrameTorque]) -> Result<f64> {
        let joints = ["LA", "RA", "LK", "RK", "LH", "RH", "LS", "RS", "X"].map(String::from);
        predicted_stroke_integral(&joints, frames, &weights())
    }

    /// Hand-solved: a torque growing linearly in time gives the trapezoid's exact integral of its
    /// square's linear interpolant; two strokes are averaged; other segments do not count.
    #[test]
    fn integral_by_hand() {
        // Shoulders at 1 N m (weight 5, both sides by half: 5), the left knee at 2 N m (1 * 4 / 2
        // = 2): 7 N^2 m^2 at every frame; the unweighted joint X does not count.
        let tau = vec![0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0, 1.0, 100.0];
        let mut frames = vec![frame(0, 0.0, "raise", Some(vec![9.0; 9]))];
        for i in 1..=3 {
            frames.push(frame(i, 0.1 * i as f64, "stroke", Some(tau.clone())));
        }
        frames.push(frame(4, 0.4, "set_down", Some(vec![9.0; 9])));
        for i in 5..=6 {
            let scaled = tau.iter().map(|v| 2.0 * v).collect();
            frames.push(frame(i, 0.1 * i as f64, "stroke", Some(scaled)));
        }
        let j = predicted(&frames).unwrap();
        // First stroke: 7 * 0.2 s; second: 28 * 0.1 s; mean 2.1.
        assert!((j - 0.5 * (7.0 * 0.2 + 28.0 * 0.1)).abs() < 1e-12, "{j}");
        // The left knee alone: 4 * 0.2 and 16 * 0.1, mean 1.2; an unknown joint is named.
        let joints = ["LA", "RA", "LK", "RK", "LH", "RH", "LS", "RS", "X"].map(String::from);
        let knee = predicted_joint_integrals(&joints, &frames, &["LK", "X"]).unwrap();
        assert!((knee[0] - 1.2).abs() < 1e-12, "{knee:?}");
        assert!(
            (knee[1] - 0.5 * (1e4 * 0.2 + 4e4 * 0.1)).abs() < 1e-9,
            "{knee:?}"
        );
        let err = predicted_joint_integrals(&joints, &frames, &["Nope"]).unwrap_err();
        assert!(err.to_string().contains("Nope"), "{err}");
        assert_eq!(weights().joint_weight("RS"), Some(2.5));
    }

    /// A stroke frame without quasi-static torques, or no stroke at all, is an error.
    #[test]
    fn blind_frames_fail() {
        let frames = vec![
            frame(0, 0.0, "stroke", Some(vec![1.0; 9])),
            frame(1, 0.1, "stroke", None),
        ];
        let err = predicted(&frames).unwrap_err();
        assert!(err.to_string().contains("frame 1 at 0.100 s"), "{err}");
        let frames = vec![frame(0, 0.0, "raise", Some(vec![1.0; 9]))];
        let err = predicted(&frames).unwrap_err();
        assert!(err.to_string().contains("no frame of segment"), "{err}");
    }

    /// A joint the torque source lacks is named.
    #[test]
    fn missing_joint_is_named() {
        let err = weights()
            .combine("test", |n| (n != "RH").then_some(1.0))
            .unwrap_err();
        assert!(err.to_string().contains("RH"), "{err}");
    }
}

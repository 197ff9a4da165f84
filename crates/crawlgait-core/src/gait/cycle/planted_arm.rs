//! The arm that stands on its hand tip while the other moves forward and the trunk turns above it
//! (the cycle's `left_arm_forward`): the tip is held where the raise pose `A`'s flat forearm puts
//! it, the forearm and hand keep their heading along the direction of travel and their sideways
//! level, and the forearm pivots about the tip: the elbow is up while the trunk is at the set-down
//! tilt and comes down onto the floor as the trunk turns to `A`'s.
//!
//! The constraints are solved on the 3-D model (Gauss-Newton on the side's shoulder pitch,
//! shoulder roll, elbow yaw, elbow roll and wrist yaw, forward-difference Jacobian), by
//! continuation from `A`'s own arm joints, so the solution is the continuous one.

use nalgebra::{DMatrix, DVector, IsometryMatrix3, Vector3};

use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::joint_against_limits;
use crate::kinematics::forward::{forward_kinematics, frame_placement};
use crate::model::Workspace;
use crate::{Error, Result};

/// An arm held on its hand tip (see the module documentation).
#[derive(Debug, Clone)]
pub(super) struct PlantedArm {
    side: usize,
    /// The side's arm joints: shoulder pitch, shoulder roll, elbow yaw, elbow roll[, wrist yaw].
    joints: Vec<usize>,
    /// Their values in the pose the arm stands as (`A`'s).
    start: Vec<f64>,
    tip: usize,
    elbow: usize,
    /// The hand tip's world point in that pose.
    target: Vector3<f64>,
    /// The tip frame's axis that is level and sideways in that pose (world y), in the frame's
    /// own coordinates.
    lateral: Vector3<f64>,
    /// The shoulder pitch joint's origin's distance from the tip in that pose (m).
    reach_m: f64,
}

/// `"; beyond its limits: J (x deg, limits a..b), ..."` for the arm joints of `q` beyond their
/// limits (the solver does not hold them), or `""`.
fn limits_note(model: &CrawlModel, joints: &[usize], q: &[f64]) -> String {
    let beyond: Vec<String> = joints
        .iter()
        .filter(|&&j| !model.robot.joints()[j].limits.contains(q[j], 1e-9))
        .map(|&j| joint_against_limits(&model.robot, j, q[j], ""))
        .collect();
    if beyond.is_empty() {
        String::new()
    } else {
        format!("; beyond its limits there: {}", beyond.join(", "))
    }
}

/// The residual norm a solution must reach (m and direction cosines).
const TOLERANCE: f64 = 1e-10;
/// How far (rad) the planted forearm's heading may turn from the direction of travel when the
/// arm cannot hold it with the tip's point and the hand's level (2 deg: the elbow then swings
/// sideways by 3.5 % of the tip's distance).
const MAX_HEADING_RAD: f64 = 2.0 * std::f64::consts::PI / 180.0;

impl PlantedArm {
    /// The arm of `side` as it stands in the configuration `q` with root `base`.
    pub(super) fn new(
        model: &CrawlModel,
        ws: &mut Workspace,
        side: usize,
        base: &IsometryMatrix3<f64>,
        q: &[f64],
    ) -> Self {
        let [roll, yaw, elbow_roll] = model.joints.arm[side];
        let mut joints = vec![model.joints.planar[3][side], roll, yaw, elbow_roll];
        if let Some(wrists) = model.arm_layout.wrists {
            joints.push(wrists[side]);
        }
        forward_kinematics(&model.robot, ws, base, q);
        let tip = model.frames.hand_tips[side];
        let placement = frame_placement(&model.robot, ws, tip);
        let shoulder = ws.joint_origins[model.joints.planar[3][side]].coords;
        Self {
            reach_m: (shoulder - placement.translation.vector).norm(),
            side,
            start: joints.iter().map(|&j| q[j]).collect(),
            joints,
            tip,
            elbow: model.frames.forearms[side][0],
            target: placement.translation.vector,
            lateral: placement.rotation.inverse() * Vector3::y(),
        }
    }

    /// The side (0 left, 1 right).
    pub(super) fn side(&self) -> usize {
        self.side
    }

    /// The side's arm joints (shoulder pitch first) and their values where the arm stands.
    pub(super) fn joints(&self) -> (&[usize], &[f64]) {
        (&self.joints, &self.start)
    }

    fn residual(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
        base: &IsometryMatrix3<f64>,
        q: &[f64],
    ) -> [f64; 5] {
        forward_kinematics(&model.robot, ws, base, q);
        let tip = frame_placement(&model.robot, ws, self.tip);
        let elbow = frame_placement(&model.robot, ws, self.elbow)
            .translation
            .vector;
        let p = tip.translation.vector;
        let axis = (p - elbow).normalize();
        let lateral = tip.rotation * self.lateral;
        let d = p - self.target;
        [d.x, d.y, d.z, axis.y, lateral.z]
    }

    /// The forward-difference Jacobian of the first `rows` residuals `r` (at `q`) over the
    /// side's arm joints.
    fn jacobian(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
        base: &IsometryMatrix3<f64>,
        q: &mut [f64],
        r: &[f64; 5],
        rows: usize,
    ) -> DMatrix<f64> {
        let mut jac = DMatrix::<f64>::zeros(rows, self.joints.len());
        for (c, &j) in self.joints.iter().enumerate() {
            let h = 1e-7;
            let keep = q[j];
            q[j] = keep + h;
            let rh = self.residual(model, ws, base, q);
            q[j] = keep;
            for k in 0..rows {
                jac[(k, c)] = (rh[k] - r[k]) / h;
            }
        }
        jac
    }

    /// Sets the side's arm joints in `q` so that the arm stands as it did with the root at
    /// `base` (every other joint as given), starting from `warm` (values of
    /// [`PlantedArm::joints`]), and leaves `ws` with that configuration's forward kinematics.
    /// Errors when the constraints cannot be met (the shoulder out of the arm's reach).
    pub(super) fn solve(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
        base: &IsometryMatrix3<f64>,
        warm: &[f64],
        q: &mut [f64],
    ) -> Result<()> {
        for (&j, &v) in self.joints.iter().zip(warm) {
            q[j] = v;
        }
        let n = self.joints.len();
        // Without a wrist the hand's sideways level is not the arm's to keep.
        let m = n.min(5);
        let mut r = self.residual(model, ws, base, q);
        let norm = |r: &[f64; 5]| r[..m].iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut iterations = 0;
        while norm(&r) > TOLERANCE {
            iterations += 1;
            if iterations > 40 {
                break;
            }
            let jac = self.jacobian(model, ws, base, q, &r, m);
            let rv = DVector::from_row_slice(&r[..m]);
            let Some(step) = (jac.transpose() * &jac).lu().solve(&(jac.transpose() * rv)) else {
                break;
            };
            // Halve the step until the residual falls.
            let mut scale = 1.0;
            let before: Vec<f64> = self.joints.iter().map(|&j| q[j]).collect();
            loop {
                for (c, &j) in self.joints.iter().enumerate() {
                    q[j] = before[c] - scale * step[c];
                }
                let trial = self.residual(model, ws, base, q);
                if norm(&trial) < norm(&r) || scale < 1e-3 {
                    r = trial;
                    break;
                }
                scale *= 0.5;
            }
        }
        let miss = norm(&r);
        // A NaN residual fails too.
        if miss.is_nan() || miss > 1e-7 {
            // The strict solution's joints, for the message if the relaxed one fails too.
            let strict: Vec<f64> = self.joints.iter().map(|&j| q[j]).collect();
            for (&j, &v) in self.joints.iter().zip(warm) {
                q[j] = v;
            }
            let relaxed = self.solve_heading_relaxed(model, ws, base, q);
            if relaxed.is_some_and(|heading| heading <= MAX_HEADING_RAD) {
                forward_kinematics(&model.robot, ws, base, q);
                return Ok(());
            }
            let relaxed = match relaxed {
                Some(heading) => format!(
                    "with the tip and level held, the heading stays {:.1} deg off (at most {:.1})",
                    heading.to_degrees(),
                    MAX_HEADING_RAD.to_degrees()
                ),
                None => "nor can the tip and level be held with the heading let go".into(),
            };
            for (&j, &v) in self.joints.iter().zip(&strict) {
                q[j] = v;
            }
            let r = self.residual(model, ws, base, q);
            return Err(Error::Solver {
                what: "the crawl cycle's planted arm".into(),
                message: format!(
                    "the {} arm cannot keep its hand tip on the floor where the raise pose puts \
                     it while the trunk turns (residual {miss:.3e}: the tip {:.1} mm from its \
                     point, the forearm's heading {:.2} deg off the direction of travel, the \
                     hand {:.2} deg off level; the shoulder pitch axis {:.1} mm from the tip, \
                     {:.1} mm in the raise pose; {relaxed}){}",
                    ["left", "right"][self.side],
                    1e3 * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt(),
                    r[3].clamp(-1.0, 1.0).asin().to_degrees().abs(),
                    r[4].clamp(-1.0, 1.0).asin().to_degrees().abs(),
                    1e3 * (ws.joint_origins[self.joints[0]].coords - self.target).norm(),
                    1e3 * self.reach_m,
                    limits_note(model, &self.joints, q),
                ),
            });
        }
        forward_kinematics(&model.robot, ws, base, q);
        Ok(())
    }

    /// The fallback of [`PlantedArm::solve`] for an arm that cannot keep all five constraints
    /// (Romeo's shoulder pitch, tilted 26.5 deg, turns the forearm's heading as the trunk turns):
    /// the tip's point and the hand's level held exactly, the heading's error made as small as
    /// the arm allows (Gauss-Newton with the heading in the null space of the held constraints).
    /// Sets the arm's joints in `q` and returns the heading's error (rad), `None` when the held
    /// constraints are not met.
    fn solve_heading_relaxed(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
        base: &IsometryMatrix3<f64>,
        q: &mut [f64],
    ) -> Option<f64> {
        let n = self.joints.len();
        let held: &[usize] = if n >= 5 { &[0, 1, 2, 4] } else { &[0, 1, 2] };
        let held_norm = |r: &[f64; 5]| held.iter().map(|&k| r[k] * r[k]).sum::<f64>().sqrt();
        // Held constraints weigh a thousand times the heading's.
        let merit = |r: &[f64; 5]| 1e3 * held_norm(r) + r[3].abs();
        let mut r = self.residual(model, ws, base, q);
        for _ in 0..60 {
            let jac = self.jacobian(model, ws, base, q, &r, 5);
            let jh = DMatrix::from_fn(held.len(), n, |i, c| jac[(held[i], c)]);
            let js = DMatrix::from_fn(1, n, |_, c| jac[(3, c)]);
            let rh = DVector::from_iterator(held.len(), held.iter().map(|&k| r[k]));
            let pinv = jh.clone().pseudo_inverse(1e-12).ok()?;
            let primary = -(&pinv * &rh);
            let null = DMatrix::<f64>::identity(n, n) - &pinv * &jh;
            let jsn = &js * &null;
            let mut step = primary.clone();
            let denom = jsn.norm_squared();
            if denom > 1e-18 {
                step += jsn.transpose() * (-(r[3] + (&js * &primary)[0]) / denom);
            }
            if step.norm() < 1e-13 {
                break;
            }
            let before: Vec<f64> = self.joints.iter().map(|&j| q[j]).collect();
            let mut scale = 1.0;
            loop {
                for (c, &j) in self.joints.iter().enumerate() {
                    q[j] = before[c] + scale * step[c];
                }
                let trial = self.residual(model, ws, base, q);
                if merit(&trial) < merit(&r) {
                    r = trial;
                    break;
                }
                scale *= 0.5;
                if scale < 1e-4 {
                    for (c, &j) in self.joints.iter().enumerate() {
                        q[j] = before[c];
                    }
                    break;
                }
            }
            if scale < 1e-4 {
                break;
            }
        }
        (held_norm(&r) <= 1e-9).then(|| r[3].clamp(-1.0, 1.0).asin().abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::crawl_pose::closed_chain_configuration;
    use nalgebra::{Rotation3, Translation3};

    /// The Nao's right arm standing as in a stroke pose, the trunk then moved (below): the
    /// strict solve holds all five constraints; the relaxed one, from the same start, holds the
    /// tip and the level to 1e-9 and finds the same heading (error below 1e-6 rad), so it only
    /// ever matters where the strict one fails.
    #[test]
    fn the_relaxed_solve_agrees_with_the_strict_one_where_both_hold() {
        let (model, _) = CrawlModel::nao().unwrap();
        let model = model.with_elbow_distance(0.41).unwrap();
        let mut ws = model.workspace();
        let mut q = vec![0.0; model.robot.nq()];
        let (_, base) = closed_chain_configuration(
            &model,
            &mut ws,
            [
                20f64.to_radians(),
                (-7.5f64).to_radians(),
                (-60f64).to_radians(),
            ],
            0.0,
            &mut q,
        )
        .unwrap();
        let arm = PlantedArm::new(&model, &mut ws, 1, &base, &q);
        // The trunk turned by 2 deg about the tip and moved 1 cm forward and down (a turn alone
        // about the tip keeps every constraint: the forearm pivots about the tip).
        let tip = arm.target;
        let turn = Translation3::new(0.01, 0.0, -0.01)
            * Translation3::from(tip)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), 2f64.to_radians())
            * Translation3::from(-tip);
        let turned = IsometryMatrix3::from_parts(
            Translation3::from((turn * base).translation.vector),
            (turn * base).rotation,
        );
        let (_, start) = arm.joints();
        let start = start.to_vec();
        let mut strict = q.clone();
        arm.solve(&model, &mut ws, &turned, &start, &mut strict)
            .unwrap();
        let mut relaxed = q.clone();
        let heading = arm
            .solve_heading_relaxed(&model, &mut ws, &turned, &mut relaxed)
            .expect("the held constraints are met");
        assert!(heading < 1e-6, "{heading}");
        let r = arm.residual(&model, &mut ws, &turned, &relaxed);
        for k in [0, 1, 2, 4] {
            assert!(r[k].abs() < 1e-9, "{r:?}");
        }
        for &j in &arm.joints {
            assert!(
                (strict[j] - relaxed[j]).abs() < 1e-5,
                "{}",
                model.robot.joints()[j].name
            );
        }
        // The turn moved the arm: the solve is not the start.
        assert!(arm.joints.iter().any(|&j| (strict[j] - q[j]).abs() > 1e-3));
    }
}

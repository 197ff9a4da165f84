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
}

/// The residual norm a solution must reach (m and direction cosines).
const TOLERANCE: f64 = 1e-10;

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
        Self {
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
            let mut jac = DMatrix::<f64>::zeros(m, n);
            for (c, &j) in self.joints.iter().enumerate() {
                let h = 1e-7;
                let keep = q[j];
                q[j] = keep + h;
                let rh = self.residual(model, ws, base, q);
                q[j] = keep;
                for k in 0..m {
                    jac[(k, c)] = (rh[k] - r[k]) / h;
                }
            }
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
            return Err(Error::Solver {
                what: "the crawl cycle's planted arm".into(),
                message: format!(
                    "the arm cannot keep its hand tip on the floor where the raise pose puts \
                     it while the trunk turns (residual {miss:.3e})"
                ),
            });
        }
        forward_kinematics(&model.robot, ws, base, q);
        Ok(())
    }
}

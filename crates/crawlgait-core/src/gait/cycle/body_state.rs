//! The sagittal body state the cycle's open-chain segments are built from.
//!
//! A [`BodyState`] is the planar projection of the whole robot in world coordinates: the trunk
//! angle and hip point place the root ([`CrawlModel::root_placement`]), the thigh angle places the
//! knee, the tibia-foot open chain about the knee (seed 4.1-4.7, [`OpenChain`]) reaches the toe
//! target, and the absolute humerus angle `alpha` sets the shoulder pitch (the humerus-forearm
//! chain about the shoulder: with the shoulder roll of the closed chain the elbow moves on the
//! circle of radius `l5` about the shoulder). The remaining arm joints (shoulder roll, elbow yaw,
//! elbow roll, wrist yaw) are carried as joint values.
//!
//! Link angles follow the closed chain's convention (counter-clockwise in x-z, along the chain
//! toe -> ankle -> knee -> hip -> shoulder -> elbow): foot `phi1`, tibia `phi2`, thigh `phi3`,
//! trunk `phi4`, humerus `alpha`; relative angles `theta_i = phi_i - phi_{i-1}`.

use std::f64::consts::PI;

use nalgebra::IsometryMatrix3;

use crate::Result;
use crate::kinematics::closed_chain::ClosedChainPose;
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::forward::forward_kinematics;
use crate::kinematics::open_chain::{OpenChain, OpenChainBranch};
use crate::kinematics::profile::ArmMethod;
use crate::model::Workspace;

/// The planar state of the whole body (see the module documentation). World x-z, metres, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BodyState {
    /// Trunk angle `phi4` (hip -> shoulder against the floor).
    pub trunk: f64,
    /// Hip midpoint `[x, z]`.
    pub hip: [f64; 2],
    /// Thigh angle `phi3` (knee -> hip).
    pub thigh: f64,
    /// Toe point `[x, z]` (the planar toe frame).
    pub toe: [f64; 2],
    /// Absolute humerus angle `alpha` (shoulder -> elbow).
    pub alpha: f64,
    /// Per side: shoulder roll, elbow yaw, elbow roll, wrist yaw (0 when there is no wrist).
    pub arm: [[f64; 4]; 2],
    /// Per side: the shoulder pitch joint's value beyond the one `alpha` gives (rad): what the
    /// numerical arm's 3-D solve adds to it (Romeo's shoulder pitch axis is tilted 26.5 deg, so
    /// its pitch is not the planar humerus angle's); exactly 0 for the closed-form arm.
    pub pitch_offset: [f64; 2],
    /// Planar leg angles `[theta2, theta3, theta4]` (ankle, knee, hip) that replace the leg
    /// the thigh angle and toe point give, when set.
    pub legs: Option<[f64; 3]>,
}

impl BodyState {
    /// The same state moved by `dx` along x.
    pub fn shifted(mut self, dx: f64) -> Self {
        self.hip[0] += dx;
        self.toe[0] += dx;
        self
    }

    /// Componentwise blend: body (trunk, hip, thigh) by `w_body`, toe by the given point, alpha by
    /// `w_alpha`, arm joints by `w_arm` (each weight 0 at `self`, 1 at `other`).
    pub fn blend(
        &self,
        other: &Self,
        w_body: f64,
        toe: [f64; 2],
        w_alpha: f64,
        w_arm: f64,
    ) -> Self {
        let lerp = |a: f64, b: f64, w: f64| a + (b - a) * w;
        let mut arm = self.arm;
        let mut pitch_offset = self.pitch_offset;
        for (side, joints) in arm.iter_mut().enumerate() {
            for (k, value) in joints.iter_mut().enumerate() {
                *value = lerp(self.arm[side][k], other.arm[side][k], w_arm);
            }
            pitch_offset[side] = lerp(self.pitch_offset[side], other.pitch_offset[side], w_arm);
        }
        Self {
            trunk: lerp(self.trunk, other.trunk, w_body),
            hip: [
                lerp(self.hip[0], other.hip[0], w_body),
                lerp(self.hip[1], other.hip[1], w_body),
            ],
            thigh: lerp(self.thigh, other.thigh, w_body),
            toe,
            alpha: lerp(self.alpha, other.alpha, w_alpha),
            arm,
            pitch_offset,
            legs: None,
        }
    }

    /// The knee point `[x, z]`.
    pub fn knee(&self, model: &CrawlModel) -> [f64; 2] {
        let l3 = model.geometry.lengths[2];
        [
            self.hip[0] - l3 * self.thigh.cos(),
            self.hip[1] - l3 * self.thigh.sin(),
        ]
    }

    /// The shoulder point `[x, z]`.
    pub fn shoulder(&self, model: &CrawlModel) -> [f64; 2] {
        let l4 = model.geometry.lengths[3];
        [
            self.hip[0] + l4 * self.trunk.cos(),
            self.hip[1] + l4 * self.trunk.sin(),
        ]
    }

    /// The state of a closed-chain pose whose toe is at world x = `toe_x`; `q` is the pose's
    /// configuration (for the arm joints).
    pub fn from_closed_chain(
        model: &CrawlModel,
        planar: &ClosedChainPose,
        alpha: f64,
        toe_x: f64,
        q: &[f64],
    ) -> Self {
        let t = planar.theta;
        let hip = planar.points[3];
        let trunk = t[0] + t[1] + t[2] + t[3];
        let mut pitch_offset = [0.0; 2];
        if model.profile.arm.method == ArmMethod::Numerical {
            let planar_pitch = model.planar_to_joint(3, alpha - trunk);
            for (side, offset) in pitch_offset.iter_mut().enumerate() {
                *offset = q[model.joints.planar[3][side]] - planar_pitch;
            }
        }
        let mut arm = [[0.0; 4]; 2];
        for (side, joints) in arm.iter_mut().enumerate() {
            let [roll, yaw, elbow_roll] = model.joints.arm[side];
            joints[0] = q[roll];
            joints[1] = q[yaw];
            joints[2] = q[elbow_roll];
            if let Some(wrists) = model.arm_layout.wrists {
                joints[3] = q[wrists[side]];
            }
        }
        Self {
            trunk,
            hip: [hip[0] + toe_x, hip[1]],
            thigh: t[0] + t[1] + t[2],
            toe: [toe_x, 0.0],
            alpha,
            arm,
            pitch_offset,
            legs: None,
        }
    }

    /// The leg branch (of the tibia-foot chain about the knee) whose ankle is the planar ankle of
    /// `planar` (the closed-chain pose this state was made from).
    pub fn leg_branch(
        &self,
        model: &CrawlModel,
        planar: &ClosedChainPose,
    ) -> Result<OpenChainBranch> {
        let solutions = self.leg_chain(model)?.inverse(self.toe)?;
        let ankle = planar.points[1];
        let distance = |s: &crate::kinematics::open_chain::OpenChainSolution| {
            (s.middle_joint[0] - (ankle[0] + self.toe[0] - planar.points[0][0]))
                .hypot(s.middle_joint[1] - ankle[1])
        };
        Ok(if distance(&solutions[0]) <= distance(&solutions[1]) {
            solutions[0].branch
        } else {
            solutions[1].branch
        })
    }

    fn leg_chain(&self, model: &CrawlModel) -> Result<OpenChain> {
        let [l1, l2, ..] = model.geometry.lengths;
        OpenChain::new(self.knee(model), l2, l1)
    }

    /// The planar leg angles `[theta2, theta3, theta4]` (ankle, knee, hip) of the thigh angle and
    /// the toe point (the tibia-foot chain about the knee on `branch`). Errors when the toe is out
    /// of the leg's reach.
    pub fn leg_angles(&self, model: &CrawlModel, branch: OpenChainBranch) -> Result<[f64; 3]> {
        let [up, down] = self.leg_chain(model)?.inverse(self.toe)?;
        let leg = if branch == OpenChainBranch::ElbowUp {
            up
        } else {
            down
        };
        let tibia = leg.theta1 + PI; // ankle -> knee
        let foot = leg.theta1 + leg.theta2 + PI; // toe -> ankle
        Ok([tibia - foot, self.thigh - tibia, self.trunk - self.thigh])
    }

    /// Fills `q` (model order, fixed joints from the template, mimic enforced), runs forward
    /// kinematics into `ws` and returns the root placement. Errors when the toe is out of the
    /// leg's reach or a value is not finite.
    pub fn configuration(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
        branch: OpenChainBranch,
        q: &mut [f64],
    ) -> Result<IsometryMatrix3<f64>> {
        let legs = match self.legs {
            Some(legs) => legs,
            None => self.leg_angles(model, branch)?,
        };
        let theta = [legs[0], legs[1], legs[2], self.alpha - self.trunk];
        q.copy_from_slice(&model.template);
        for (i, &value) in theta.iter().enumerate() {
            let joint_value = model.planar_to_joint(i, value);
            q[model.joints.planar[i][0]] = joint_value;
            q[model.joints.planar[i][1]] = joint_value;
        }
        for side in 0..2 {
            if self.pitch_offset[side] != 0.0 {
                q[model.joints.planar[3][side]] += self.pitch_offset[side];
            }
            let [roll, yaw, elbow_roll] = model.joints.arm[side];
            q[roll] = self.arm[side][0];
            q[yaw] = self.arm[side][1];
            q[elbow_roll] = self.arm[side][2];
            if let Some(wrists) = model.arm_layout.wrists {
                q[wrists[side]] = self.arm[side][3];
            }
        }
        model.robot.enforce_mimic(q);
        let base = model.root_placement(self.trunk, self.hip);
        for &value in q.iter() {
            crate::error::ensure_finite("cycle joint value", value)?;
        }
        forward_kinematics(&model.robot, ws, &base, q);
        Ok(base)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::crawl_model::ElbowDistance;
    use crate::kinematics::crawl_pose::closed_chain_configuration;
    use crate::kinematics::profile::RobotProfile;

    /// The test humanoid (numerical arm) with its shoulder pitch axes tilted 20 deg out of the
    /// sagittal plane's normal, as Romeo's are by 26.5 deg.
    fn tilted_humanoid() -> CrawlModel {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/");
        let text = std::fs::read_to_string(format!("{dir}test_humanoid.urdf")).unwrap();
        let (s, c) = 20f64.to_radians().sin_cos();
        let mut tilted = text;
        let level = "<axis xyz=\"0 1 0\"/>";
        // The left tilted (sin, cos, 0), the right mirrored.
        for (joint, x) in [("left_shoulder_pitch", s), ("right_shoulder_pitch", -s)] {
            let start = tilted.find(&format!("name=\"{joint}\"")).unwrap();
            let at = start + tilted[start..].find(level).unwrap();
            tilted.replace_range(at..at + level.len(), &format!("<axis xyz=\"{x} {c} 0\"/>"));
        }
        let robot = crate::model::urdf::from_urdf_str(&tilted, "tilted.urdf").unwrap();
        let profile_text = std::fs::read_to_string(format!("{dir}test_humanoid.toml")).unwrap();
        let profile = RobotProfile::from_toml_str(&profile_text, "test_humanoid.toml").unwrap();
        let d = |(a, b, c): (f64, f64, f64)| (a.to_radians(), b.to_radians(), c.to_radians());
        let grid = ElbowDistance::MiddleOfCommonInterval {
            theta3: d((-5.0, 45.0, 5.0)),
            theta4: d((-30.0, 15.0, 5.0)),
            alpha: d((-90.0, -30.0, 5.0)),
        };
        let (model, _) = CrawlModel::new(std::sync::Arc::new(robot), profile, grid).unwrap();
        model
    }

    /// A closed-chain pose's body state gives back the pose's own configuration, the shoulder
    /// pitch included: with a tilted shoulder pitch the numerical arm's pitch is not the planar
    /// humerus angle's, and the state carries the difference (before, the cycle's open-chain
    /// segments posed the arms from the planar angle and put Romeo's forearms 8.7 mm into the
    /// floor).
    #[test]
    fn a_body_state_poses_the_closed_chain_pose_it_was_made_from() {
        let model = tilted_humanoid();
        let mut ws = model.workspace();
        let mut q = vec![0.0; model.robot.nq()];
        let (mut offsets, mut solved) = (0, 0);
        for parameters in [
            [20.0, -10.0, -60.0],
            [10.0, 0.0, -75.0],
            [30.0, -20.0, -45.0],
        ] {
            let parameters = parameters.map(f64::to_radians);
            let Ok((planar, _)) =
                closed_chain_configuration(&model, &mut ws, parameters, 0.0, &mut q)
            else {
                continue;
            };
            solved += 1;
            let state = BodyState::from_closed_chain(&model, &planar, parameters[2], 0.0, &q);
            offsets += state.pitch_offset.iter().filter(|o| o.abs() > 1e-3).count();
            let branch = state.leg_branch(&model, &planar).unwrap();
            let mut again = vec![0.0; q.len()];
            state
                .configuration(&model, &mut ws, branch, &mut again)
                .unwrap();
            for (j, (a, b)) in q.iter().zip(&again).enumerate() {
                assert!(
                    (a - b).abs() < 1e-9,
                    "{}: {a} vs {b}",
                    model.robot.joints()[j].name
                );
            }
        }
        assert_eq!(solved, 3);
        assert!(offsets >= 2, "the tilt shows in the pitch: {offsets}");
    }
}

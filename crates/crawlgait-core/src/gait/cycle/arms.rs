//! The cycle's two arm segments: `right_arm_forward` (the trunk at `B`'s tilt, the left forearm
//! and hand flat on the floor, the right arm swung to its stand on its hand tip) and
//! `left_arm_forward` (the trunk turning from `B`'s tilt to `A`'s on the right hand tip, the
//! left forearm in the air). See the module documentation of `gait::cycle`.

use nalgebra::IsometryMatrix3;

use super::body_state::BodyState;
use super::paths::{arm_lift, humerus_angle};
use super::planted_arm::PlantedArm;
use super::{CycleSettings, Plan, smooth};
use crate::Result;
use crate::gait::frames::{ActiveContact, PhaseKind};
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::forward::forward_kinematics;
use crate::model::Workspace;

/// The steps of the planted arm's path over the trunk's turn ([`Plan::planted_path`]).
pub(super) const PLANTED_STEPS: usize = 40;

/// The share of the lift an arm's swing has at `s`, the quintic of its normalized time:
/// `4 s (1 - s)`, all of it at mid-swing.
pub(super) fn lift_profile(s: f64) -> f64 {
    4.0 * s * (1.0 - s)
}

type Frame = (IsometryMatrix3<f64>, PhaseKind, Vec<ActiveContact>);

impl Plan {
    /// Sets up the right arm's stand: where `A`'s flat right forearm puts its hand tip (the arm
    /// standing as at the end of the turn), its joints along the turn (by continuation from `A`
    /// back to `B`'s tilt), and the lift of its swing.
    pub(super) fn plant_right_arm(
        &mut self,
        model: &CrawlModel,
        ws: &mut Workspace,
        settings: &CycleSettings,
    ) -> Result<()> {
        let mut q = vec![0.0; model.robot.nq()];
        let (state, _) = self.turn_state(model, 1.0)?;
        let base = state.configuration(model, ws, self.branch, &mut q)?;
        self.planted = PlantedArm::new(model, ws, 1, &base, &q);
        let mut warm = self.planted.joints().1.to_vec();
        let mut path = vec![warm.clone()];
        for i in (0..PLANTED_STEPS).rev() {
            let (state, _) = self.turn_state(model, i as f64 / PLANTED_STEPS as f64)?;
            let base = state.configuration(model, ws, self.branch, &mut q)?;
            self.planted.solve(model, ws, &base, &warm, &mut q)?;
            warm = self.planted.joints().0.iter().map(|&j| q[j]).collect();
            path.push(warm.clone());
        }
        path.reverse();
        self.planted_path = path;
        // Each arm's lift, the right's first (the left's swing does not depend on it).
        let plan = &*self;
        for (side, cell) in [
            (plan.planted.side(), &plan.right_lift),
            (1 - plan.planted.side(), &plan.left_lift),
        ] {
            let lift = arm_lift(
                model,
                ws,
                |ws: &mut Workspace, q: &mut [f64], lift: f64, u: f64| {
                    cell.set(lift);
                    if side == plan.planted.side() {
                        plan.right_arm_forward(model, ws, u, q).map(|_| ())
                    } else {
                        plan.left_arm_forward(model, ws, u, q).map(|_| ())
                    }
                },
                side,
                settings.lift_clearance_m,
            )?;
            cell.set(lift);
        }
        Ok(())
    }

    /// The planted arm's warm start for the turn's weight `w`: the nearest step of its path.
    fn planted_warm(&self, w: f64) -> &[f64] {
        let at = w * PLANTED_STEPS as f64;
        &self.planted_path[(at.round().max(0.0) as usize).min(PLANTED_STEPS)]
    }

    /// The body state of the trunk's turn at weight `w` (0 at `B`'s tilt, 1 at `A`'s), the
    /// forearms on their path from `B`'s floor points to `A`'s (the arm segments set the arms'
    /// own joints), and whether the trunk rests on the hips (else on its edge).
    pub(super) fn turn_state(&self, model: &CrawlModel, w: f64) -> Result<(BodyState, bool)> {
        // The hip angle (thigh against trunk) of B, held while the trunk turns.
        let hip_angle = self.start.thigh - self.start.trunk;
        let trunk = self.start.trunk + (self.raised.trunk - self.start.trunk) * w;
        let (hip, on_hips) = self.rock.hip(&self.start, trunk);
        let mut state = self.start.blend(&self.raised, 0.0, self.start.toe, 0.0, w);
        state.trunk = trunk;
        state.hip = hip;
        state.thigh = state.trunk + hip_angle;
        let shoulder = state.shoulder(model);
        let [z_b, z_a] = self.elbow_heights;
        let elbow_z = z_b + (z_a - z_b) * w;
        let l5 = model.geometry.lengths[4];
        state.alpha = humerus_angle(
            (elbow_z - shoulder[1]) / l5,
            self.start.alpha + (self.raised.alpha - self.start.alpha) * w,
        )?;
        Ok((state, on_hips))
    }

    /// The trunk's support (the hip spheres or its edge), the toes and the standing arm's
    /// `arm` points.
    fn resting_supports(&self, on_hips: bool, arm: Vec<ActiveContact>) -> Vec<ActiveContact> {
        let c = &self.contacts;
        let trunk = if on_hips { &c.hips } else { &c.trunk_edge };
        [trunk.clone(), c.toes.clone(), arm].concat()
    }

    /// The frame of `right_arm_forward` at normalized time `u`: the right arm's joint-space swing
    /// from `B`'s floor point to its stand, lifted by its shoulder pitch, the trunk at `B`'s tilt.
    pub(super) fn right_arm_forward(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
        u: f64,
        q: &mut [f64],
    ) -> Result<Frame> {
        let c = &self.contacts;
        let s = smooth(u);
        let (state, on_hips) = self.turn_state(model, 0.0)?;
        let base = state.configuration(model, ws, self.branch, q)?;
        let (joints, _) = self.planted.joints();
        let (from, to) = (&self.right_b, &self.planted_path[0]);
        for (i, &j) in joints.iter().enumerate() {
            q[j] = from[i] + (to[i] - from[i]) * s;
        }
        q[joints[0]] += self.right_lift.get() * lift_profile(s);
        forward_kinematics(&model.robot, ws, &base, q);
        // The left forearm and hand lie flat on the floor.
        let other = 1 - self.planted.side();
        let mut standing: Vec<ActiveContact> = c
            .forearms
            .iter()
            .filter(|f| model.frames.forearms[other].contains(&f.frame))
            .cloned()
            .collect();
        if !model.frames.forearms[other].contains(&model.frames.hand_tips[other]) {
            standing.push(ActiveContact {
                frame: model.frames.hand_tips[other],
                radius_m: model.geometry.elbow_height,
            });
        }
        Ok((
            base,
            PhaseKind::OpenChain,
            self.resting_supports(on_hips, standing),
        ))
    }

    /// The frame of `left_arm_forward` at normalized time `u`: the trunk turns, the left
    /// humerus swings from `B`'s angle to `A`'s (the quintic of `u`, lifted by
    /// [`Plan::left_lift`]), the right arm on its hand tip. The swing is even in the humerus
    /// angle: following the forearm's height instead put most of it into the first tenth of
    /// the segment, where the humerus hangs nearly straight down and a millimetre of height
    /// is a large angle.
    pub(super) fn left_arm_forward(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
        u: f64,
        q: &mut [f64],
    ) -> Result<Frame> {
        let s = smooth(u);
        let (mut state, on_hips) = self.turn_state(model, s)?;
        state.alpha = self.start.alpha
            + (self.raised.alpha - self.start.alpha) * s
            + self.left_lift.get() * lift_profile(s);
        let base = state.configuration(model, ws, self.branch, q)?;
        self.planted
            .solve(model, ws, &base, self.planted_warm(s), q)?;
        let tip = ActiveContact {
            frame: model.frames.hand_tips[self.planted.side()],
            radius_m: model.geometry.elbow_height,
        };
        Ok((
            base,
            PhaseKind::OpenChain,
            self.resting_supports(on_hips, vec![tip]),
        ))
    }
}

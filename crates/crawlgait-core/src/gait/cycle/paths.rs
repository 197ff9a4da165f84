//! The paths between the cycle's poses: the bend of a closed-chain transition, the legs' lift
//! in their swing, the trunk's turn (rolling on the hip spheres, then about its edge) and the
//! humerus angle while the forearms are in the air.

use super::body_state::BodyState;
use super::contacts::{Contacts, support_point};
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::closed_chain_configuration;
use crate::kinematics::forward::frame_placement;
use crate::kinematics::open_chain::OpenChainBranch;
use crate::model::Workspace;
use crate::{Error, Result};

/// The bend added to the closed-chain transition from `from` to `to` (parameters, toes at 0) as
/// `bend * 4 s (1 - s)`: none if the straight path keeps every joint within its limits and the
/// body above the floor, else the smallest bend of theta3 or theta4 (2.5 deg steps) that does;
/// the least bad candidate when none does.
pub(super) fn transition_bend(
    model: &CrawlModel,
    ws: &mut Workspace,
    from: [f64; 3],
    to: [f64; 3],
) -> [f64; 3] {
    let mut q = vec![0.0; model.robot.nq()];
    let mut best: Option<(f64, [f64; 3])> = None;
    for k in 0..=24 {
        let size = crate::units::deg_to_rad(2.5 * f64::from((k + 1) / 2))
            * if k % 2 == 0 { 1.0 } else { -1.0 };
        for axis in [0, 1] {
            let mut bend = [0.0; 3];
            bend[axis] = size;
            let mut shortfall: f64 = 0.0;
            for i in 0..=20 {
                let s = f64::from(i) / 20.0;
                let p = bent(from, to, bend, s);
                if closed_chain_configuration(model, ws, p, 0.0, &mut q).is_err() {
                    shortfall = f64::INFINITY;
                    break;
                }
                let (low, _) =
                    crate::kinematics::crawl_pose::collision_height_range(&model.robot, ws);
                shortfall = shortfall.max(max_limit_excess(model, &q)).max(-low - 1e-9);
            }
            if shortfall <= 0.0 {
                return bend;
            }
            if best.is_none_or(|b| shortfall < b.0) {
                best = Some((shortfall, bend));
            }
            if k == 0 {
                break;
            }
        }
    }
    best.map_or([0.0; 3], |b| b.1)
}

/// The largest excess of any joint of `q` over its limits (rad).
pub(super) fn max_limit_excess(model: &CrawlModel, q: &[f64]) -> f64 {
    (0..q.len())
        .map(|j| crate::kinematics::crawl_pose::limit_excess(&model.robot, j, q[j]))
        .fold(0.0, f64::max)
}

/// The lift added to the legs' joint-space swing from `from` to `to` (planar leg angles) with the
/// body of `body`: the smallest bend of the knee (or else of the hip) that keeps every joint
/// within its limits, no shape in the floor and the toes at least half of `lift_clearance_m`
/// above the floor at mid-swing; the least bad candidate when none does.
pub(super) fn leg_lift(
    model: &CrawlModel,
    ws: &mut Workspace,
    body: &BodyState,
    branch: OpenChainBranch,
    from: [f64; 3],
    to: [f64; 3],
    lift_clearance_m: f64,
) -> Result<[f64; 3]> {
    let mut q = vec![0.0; model.robot.nq()];
    let toes: Vec<usize> = model.frames.toes.iter().flatten().copied().collect();
    let mut best: Option<(f64, [f64; 3])> = None;
    for k in 0..=24 {
        let size = 0.05 * f64::from((k + 1) / 2) * if k % 2 == 0 { 1.0 } else { -1.0 };
        for axis in [1, 2] {
            let mut lift = [0.0; 3];
            lift[axis] = size;
            // Shortfall: the worst of limit excess (rad), depth in the floor and toe height
            // below the target (m); 0 when the candidate is good.
            let mut shortfall: f64 = 0.0;
            for i in 0..=20 {
                let s = f64::from(i) / 20.0;
                let target = 0.5 * lift_clearance_m * 4.0 * s * (1.0 - s);
                let mut state = *body;
                state.legs = Some(bent(from, to, lift, s));
                state.configuration(model, ws, branch, &mut q)?;
                let (low, _) =
                    crate::kinematics::crawl_pose::collision_height_range(&model.robot, ws);
                let toe = toes
                    .iter()
                    .map(|&f| frame_placement(&model.robot, ws, f).translation.vector.z)
                    .fold(f64::INFINITY, f64::min);
                shortfall = shortfall
                    .max(max_limit_excess(model, &q))
                    .max(-low - 1e-9)
                    .max(target - toe);
            }
            if shortfall <= 0.0 {
                return Ok(lift);
            }
            if best.is_none_or(|b| shortfall < b.0) {
                best = Some((shortfall, lift));
            }
            if k == 0 {
                break;
            }
        }
    }
    Ok(best.map_or([0.0; 3], |b| b.1))
}

/// The lift added to an arm's joint-space swing, on its shoulder pitch as
/// `lift * lift_profile(s)` (rad, `s` the quintic of the swing's normalized time `u`): the smallest (0.05 rad steps, either sign) that keeps every
/// joint within its limits, no shape in the floor and the arm's forearm points and hand tip at
/// least half of `lift_clearance_m * lift_profile(s)` above the floor; the least bad candidate when none
/// does.
/// `pose(ws, q, lift, u)` fills `q` and `ws` with the swing's frame at normalized time `u`.
pub(super) fn arm_lift(
    model: &CrawlModel,
    ws: &mut Workspace,
    mut pose: impl FnMut(&mut Workspace, &mut [f64], f64, f64) -> Result<()>,
    side: usize,
    lift_clearance_m: f64,
) -> Result<f64> {
    let mut q = vec![0.0; model.robot.nq()];
    let points: Vec<usize> = model.frames.forearms[side]
        .iter()
        .copied()
        .chain([model.frames.hand_tips[side]])
        .collect();
    let radius = model.geometry.elbow_height;
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=24 {
        let lift = 0.05 * f64::from((k + 1) / 2) * if k % 2 == 0 { 1.0 } else { -1.0 };
        let mut shortfall: f64 = 0.0;
        for i in 0..=20 {
            let u = f64::from(i) / 20.0;
            let target = 0.5 * lift_clearance_m * super::arms::lift_profile(super::smooth(u));
            pose(ws, &mut q, lift, u)?;
            let (low, _) = crate::kinematics::crawl_pose::collision_height_range(&model.robot, ws);
            let height = points
                .iter()
                .map(|&f| frame_placement(&model.robot, ws, f).translation.vector.z - radius)
                .fold(f64::INFINITY, f64::min);
            shortfall = shortfall
                .max(max_limit_excess(model, &q))
                .max(-low - 1e-6)
                .max(target - height - 1e-6);
        }
        if shortfall <= 0.0 {
            return Ok(lift);
        }
        if best.is_none_or(|b| shortfall < b.0) {
            best = Some((shortfall, lift));
        }
    }
    Ok(best.map_or(0.0, |b| b.1))
}

/// The trunk's turn from the set-down pose `B` to the raise pose's tilt, resting on the floor
/// without slipping: rolling on the hip spheres (when `B` rests on them) until the trunk's edge
/// touches, then turning about that edge. Sagittal plane, world coordinates, toes at 0.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rock {
    /// The trunk angle at which the edge touches (`B`'s own when `B` rests on the edge).
    pub(super) trunk_at_edge: f64,
    /// `B`'s hip sphere centre and radius (unused when `B` rests on the edge).
    pub(super) sphere_center: [f64; 2],
    pub(super) sphere_radius: f64,
    /// The hip point when the edge touches.
    pub(super) hip_at_edge: [f64; 2],
    /// The edge point, fixed from then on.
    pub(super) pivot: [f64; 2],
}

/// `p` turned by `angle` about `center`.
pub(super) fn turn_about(p: [f64; 2], center: [f64; 2], angle: f64) -> [f64; 2] {
    let (sin, cos) = angle.sin_cos();
    let r = [p[0] - center[0], p[1] - center[1]];
    [
        center[0] + cos * r[0] - sin * r[1],
        center[1] + sin * r[0] + cos * r[1],
    ]
}

impl Rock {
    /// The turn from `B` (`rest_b`, resting on the hip spheres when `on_spheres`, else on the
    /// edge; `start` its body state) to the tilt `trunk_a`. Errors when, rolling on the spheres,
    /// the edge would not reach the floor before that tilt.
    pub(super) fn new(
        model: &CrawlModel,
        ws: &mut Workspace,
        contacts: &Contacts,
        (rest_b, start, on_spheres): ([f64; 3], &BodyState, bool),
        trunk_a: f64,
    ) -> Result<Self> {
        let mut q = vec![0.0; model.robot.nq()];
        closed_chain_configuration(model, ws, rest_b, 0.0, &mut q)?;
        let edge = support_point(model, ws, &contacts.trunk_edge);
        let on_edge = Self {
            trunk_at_edge: start.trunk,
            sphere_center: [0.0; 2],
            sphere_radius: 0.0,
            hip_at_edge: start.hip,
            pivot: edge,
        };
        if !on_spheres {
            return Ok(on_edge);
        }
        let center = support_point(model, ws, &contacts.hips);
        let radius = contacts.hips[0].radius_m;
        let rolled = |trunk: f64, p: [f64; 2]| {
            let angle = trunk - start.trunk;
            let moved = [center[0] - radius * angle, center[1]];
            let q = turn_about(p, center, angle);
            [q[0] + moved[0] - center[0], q[1]]
        };
        // Bisection on the trunk angle for the edge's height 0 (above at B, below at A's tilt).
        let (mut hi, mut lo) = (start.trunk, trunk_a);
        if rolled(lo, edge)[1] > 0.0 {
            return Err(Error::Solver {
                what: "the crawl cycle's left_arm_forward turn".into(),
                message: format!(
                    "rolling on the hip spheres from the set-down tilt {:.2} deg to the raise \
                     tilt {:.2} deg, the trunk's edge does not reach the floor",
                    crate::units::rad_to_deg(start.trunk),
                    crate::units::rad_to_deg(trunk_a)
                ),
            });
        }
        for _ in 0..100 {
            let mid = 0.5 * (hi + lo);
            if rolled(mid, edge)[1] > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let trunk_at_edge = 0.5 * (hi + lo);
        Ok(Self {
            trunk_at_edge,
            sphere_center: center,
            sphere_radius: radius,
            hip_at_edge: rolled(trunk_at_edge, start.hip),
            pivot: rolled(trunk_at_edge, edge),
        })
    }

    /// The hip point for the trunk angle `trunk` between `B`'s and `A`'s, and whether the
    /// trunk rests on the hips (else on the edge).
    pub(super) fn hip(&self, start: &BodyState, trunk: f64) -> ([f64; 2], bool) {
        let rolling = self.sphere_radius > 0.0
            && (trunk - self.trunk_at_edge) * (start.trunk - self.trunk_at_edge) > 0.0;
        if rolling {
            let angle = trunk - start.trunk;
            let q = turn_about(start.hip, self.sphere_center, angle);
            ([q[0] - self.sphere_radius * angle, q[1]], true)
        } else {
            let hip = turn_about(self.hip_at_edge, self.pivot, trunk - self.trunk_at_edge);
            (hip, false)
        }
    }
}

/// `a + (b - a) w + bend 4 w (1 - w)`, componentwise.
pub(super) fn bent(a: [f64; 3], b: [f64; 3], bend: [f64; 3], w: f64) -> [f64; 3] {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * w + bend[i] * 4.0 * w * (1.0 - w))
}

/// The absolute humerus angle whose sine is `sine`, on the side (cosine sign) of `near`.
/// Errors when |sine| > 1: the elbow cannot be that far above or below the shoulder.
pub(super) fn humerus_angle(sine: f64, near: f64) -> Result<f64> {
    if sine.is_nan() || sine.abs() > 1.0 + 1e-9 {
        return Err(Error::Solver {
            what: "the crawl cycle's arm swing".into(),
            message: format!(
                "the elbow would have to be {sine} humerus lengths above the shoulder"
            ),
        });
    }
    let principal = sine.clamp(-1.0, 1.0).asin();
    Ok(if near.cos() >= 0.0 {
        principal
    } else {
        // The other solution, on the same turn as `near`.
        let other = std::f64::consts::PI - principal;
        other - std::f64::consts::TAU * ((other - near) / std::f64::consts::TAU).round()
    })
}

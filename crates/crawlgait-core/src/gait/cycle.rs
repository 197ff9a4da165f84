//! The whole crawl cycle of the seed (section 4.2, Fig. 14) as full-body motion.
//!
//! # Segments
//!
//! A cycle starts and ends in the set-down resting pose `B` (toes and forearms on the floor, the
//! trunk resting on it: on the hip spheres or the torso's lower front edge, see the private
//! module `resting`), toes at world x = 0:
//!
//! 1. `arms_forward` (open chain, carried by the trunk and the toes): the forearms are lifted
//!    and carried forward to the floor points of the raise pose `A` while the trunk turns from
//!    `B`'s tilt to `A`'s without slipping: rolling on the hip spheres (when `B` rests on them)
//!    until the torso's edge touches, then turning about that edge.
//! 2. `legs_forward` (open chain, carried by the trunk's edge and the forearms): the toes are
//!    lifted (a joint-space swing of ankle, knee and hip with a knee or hip bend, the toes at
//!    least half of `lift_clearance_m` up at mid-swing) and carried forward by `D`.
//! 3. `raise` (transition, toes and forearms fixed): a closed-chain motion
//!    ([`closed_chain_configuration`]) from `A` to the extension pose.
//! 4. `stroke` (closed chain, toes and forearms fixed): the optimized splines
//!    `[theta3(t), theta4(t), alpha(t)]` from extension (`alpha_start`) to compression
//!    (`alpha_end`), carrying the body forward.
//! 5. `set_down` (transition, toes and forearms fixed): closed chain from compression to `B`,
//!    the trunk lowered onto the floor.
//!
//! `D` = [`Cycle::forward_distance_m`] is how far ahead of `A`'s torso edge (toes at the same
//! place) the edge lands at the end of the turn in `arms_forward`; the last frame is the first
//! moved by `D` in x, with equal joints (to rounding), so cycles chain. Raise and set down bend
//! their straight path in (theta3, theta4) where it would leave a joint limit.
//!
//! Why the trunk turns while the forearms are in the air: with a forearm flat on the floor, the
//! elbow lies on the circle of radius `l5` about the shoulder at the forearm's height, so a body
//! at rest has a single floor point per forearm, and forearms put down again without the body
//! having moved would land where they were. The trunk's tilt sets the shoulder height and with it
//! that point. On the Nao at the Table 1 elbow distance, every resting pose within the joint
//! limits has the centre of mass 1.7 to 2.6 cm ahead of the trunk's resting edge, so
//! `arms_forward`, carried by that edge and the toes alone, is not statically stable: the checks
//! report it (the minimum stability margin). It is the one part of the cycle that leans on the
//! robot's dynamics (the trunk tipping forward onto its edge by its own weight, less than 15 deg);
//! every other segment is carried by toes and forearms or by the trunk and forearms.
//!
//! # Timing
//!
//! Every segment is rest-to-rest: it starts and ends with all joint velocities zero, so every
//! transition is continuous in position and velocity. The stroke is time-warped by the quintic
//! `s(u) = 10u^3 - 15u^4 + 6u^5` (`t = T s(u)`): the statics are quasi-static, so the warp keeps
//! the poses and their torques. The cycle duration defaults to `D / target_speed_m_s`; the
//! segments other than the stroke share what remains (legs forward 20 %, arms forward 25 %,
//! raise 30 %, set down 25 %, at least `min_segment_s` each). A segment in which a joint would exceed its URDF velocity limit
//! is slowed to the slowest necessary duration (reported in [`Cycle::segments`]).

mod body_state;
mod resting;

use serde::{Deserialize, Serialize};

use super::frames::{ActiveContact, MotionFrame, PhaseKind};
use super::spline::{GaitParameterization, Parameterization};
use crate::export::{PhaseSpan, Trajectory};
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::closed_chain_configuration;
use crate::kinematics::forward::frame_placement;
use crate::kinematics::open_chain::OpenChainBranch;
use crate::model::{RobotModel, Workspace};
use crate::{Error, Result};
use body_state::BodyState;
use resting::{RestingChoice, resting_pose};

/// The number of segments of a cycle.
const SEGMENTS: usize = 5;

/// The segment names, in cycle order.
pub const SEGMENT_NAMES: [&str; SEGMENTS] = [
    "arms_forward",
    "legs_forward",
    "raise",
    "stroke",
    "set_down",
];

/// Shares of the cycle time besides the stroke, per segment (the stroke's entry unused).
const SHARES: [f64; SEGMENTS] = [0.25, 0.2, 0.3, 0.0, 0.25];

/// Settings of [`build_cycle`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CycleSettings {
    /// Duration of the closed-chain stroke (s). Default: the parameterization's T, shortened
    /// (to at least `min_segment_s`) when the target speed leaves less after the other segments'
    /// `min_segment_s` each; with `cycle_duration_s` given, T.
    pub stroke_duration_s: Option<f64>,
    /// Duration of the whole cycle (s); default `forward distance / target_speed_m_s`.
    pub cycle_duration_s: Option<f64>,
    /// Speed the default cycle duration aims at (m/s): default 0.0435, the seed's 1 ft per 7 s
    /// (the middle of its 1 ft per 6-8 s).
    pub target_speed_m_s: f64,
    /// Sampling rate (Hz): default 50, NAOqi's motion loop.
    pub rate_hz: f64,
    /// How high the forearms are lifted off the floor when they move (m; the toes at least half
    /// of it): default 0.02.
    pub lift_clearance_m: f64,
    /// The shortest segment besides the stroke (s): default 0.3.
    pub min_segment_s: f64,
    /// Whether to slow a segment whose joints would exceed their velocity limits (default true).
    pub respect_velocity_limits: bool,
}

impl Default for CycleSettings {
    fn default() -> Self {
        Self {
            stroke_duration_s: None,
            cycle_duration_s: None,
            target_speed_m_s: 0.0435,
            rate_hz: 50.0,
            lift_clearance_m: 0.02,
            min_segment_s: 0.3,
            respect_velocity_limits: true,
        }
    }
}

fn positive(name: &str, value: f64) -> Result<()> {
    crate::error::ensure_finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid_parameter(name, value, "must be positive"))
    }
}

impl CycleSettings {
    /// Checks every value: durations, speed, rate and clearance positive and finite.
    pub fn validate(&self) -> Result<()> {
        if let Some(d) = self.stroke_duration_s {
            positive("stroke_duration_s", d)?;
        }
        if let Some(d) = self.cycle_duration_s {
            positive("cycle_duration_s", d)?;
        }
        positive("target_speed_m_s", self.target_speed_m_s)?;
        positive("rate_hz", self.rate_hz)?;
        positive("lift_clearance_m", self.lift_clearance_m)?;
        positive("min_segment_s", self.min_segment_s)?;
        Ok(())
    }
}

/// One segment of the cycle: its name, kind and time span.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentSpan {
    /// One of [`SEGMENT_NAMES`].
    pub name: String,
    /// Its phase.
    pub phase: PhaseKind,
    /// Start (s).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// How much it was slowed to respect the joint velocity limits (1 = not slowed).
    pub velocity_slowdown: f64,
    /// The largest joint speed over the segment as a fraction of the joint's limit (finite
    /// differences between frames).
    pub peak_velocity_fraction: f64,
}

/// The sampled crawl cycle.
#[derive(Debug, Clone)]
pub struct Cycle {
    /// Frames at the fixed rate, from t = 0 to `duration_s` inclusive.
    pub frames: Vec<MotionFrame>,
    /// How far the robot advances per cycle (m), from the kinematics.
    pub forward_distance_m: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Mean speed (m/s): forward distance over duration.
    pub speed_m_s: f64,
    /// The segments, in order (repeated per cycle after [`Cycle::repeat`]).
    pub segments: Vec<SegmentSpan>,
    /// The number of cycles the frames hold (1, or as given to [`Cycle::repeat`]).
    pub cycles: usize,
    /// Joints outside their URDF limits, as `(segment, joint, largest excess in rad)`.
    pub limit_violations: Vec<(String, String, f64)>,
    /// The lowest point of the collision shapes over the cycle (m; below 0 is in the floor).
    pub lowest_point_m: f64,
}

/// The rest-to-rest quintic `10u^3 - 15u^4 + 6u^5` on `u` clamped to [0, 1].
fn smooth(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// Everything the segments are built from.
struct Plan {
    parameterization: GaitParameterization,
    params: Vec<f64>,
    /// The raise pose `A` (resting, before the raise).
    rest_a: [f64; 3],
    /// The set-down pose `B` (resting, after the set down).
    rest_b: [f64; 3],
    /// Extension parameters.
    extension: [f64; 3],
    /// Compression parameters.
    compression: [f64; 3],
    /// `B` with the toes at 0: the first frame.
    start: BodyState,
    /// `A` with the toes at `D`: the end of `legs_forward`.
    raised: BodyState,
    /// How the trunk turns from `B`'s tilt to `A`'s while the arms move forward.
    rock: Rock,
    /// Planar elbow heights of `B` and `A` (m).
    elbow_heights: [f64; 2],
    branch: OpenChainBranch,
    /// The bends of the raise and of the set down (see [`transition_bend`]).
    bends: [[f64; 3]; 2],
    /// The legs' swing in `legs_forward`: planar leg angles at its start and end, and the lift
    /// added as `lift * 4 s (1 - s)`.
    leg_swing: [[f64; 3]; 3],
    step: f64,
    contacts: Contacts,
}

struct Contacts {
    toes: Vec<ActiveContact>,
    forearms: Vec<ActiveContact>,
    trunk_edge: Vec<ActiveContact>,
    /// The hip spheres' centres with their radii (none when the robot lacks the frames).
    hips: Vec<ActiveContact>,
}

impl Contacts {
    fn closed_chain(&self) -> Vec<ActiveContact> {
        [self.toes.clone(), self.forearms.clone()].concat()
    }
}

fn contacts(model: &CrawlModel) -> Result<Contacts> {
    let point = |frame: usize, radius_m: f64| ActiveContact { frame, radius_m };
    let f = &model.frames;
    let toes = f.toes.iter().flatten().map(|&id| point(id, 0.0)).collect();
    let forearms = f
        .forearms
        .iter()
        .flatten()
        .map(|&id| point(id, model.geometry.elbow_height))
        .collect();
    let trunk_edge = f.trunk_edge.iter().map(|&id| point(id, 0.0)).collect();
    let mut hips = Vec::new();
    for &id in &f.trunk_spheres {
        let radius = sphere_radius_at(&model.robot, id).ok_or_else(|| {
            Error::invalid_parameter(
                "contacts.trunk_spheres",
                &model.robot.frame(id).name,
                "names a frame that is not the centre of a sphere collision shape",
            )
        })?;
        hips.push(point(id, radius));
    }
    if f.trunk_edge.is_empty() {
        return Err(Error::invalid_parameter(
            "contacts.trunk_edge",
            "[]",
            format!(
                "the crawl cycle rests the prone trunk on frames on its lower front edge; the \
                 profile of {} names none (the Nao's: the torso box's two lower front corners)",
                model.robot.name()
            ),
        ));
    }
    Ok(Contacts {
        toes,
        forearms,
        trunk_edge,
        hips,
    })
}

/// The radius of the sphere collision shape centred on frame `id`, if there is one.
fn sphere_radius_at(robot: &RobotModel, id: usize) -> Option<f64> {
    let frame = robot.frame(id);
    robot.collisions().iter().find_map(|c| match c.shape {
        crate::model::Shape::Sphere { radius }
            if c.body == frame.body
                && (c.placement.translation.vector - frame.placement.translation.vector).norm()
                    < 1e-9 =>
        {
            Some(radius)
        }
        _ => None,
    })
}

/// The sagittal point `[x, z]` (world) of a support set: the mean of its frames' origins.
fn support_point(model: &CrawlModel, ws: &Workspace, set: &[ActiveContact]) -> [f64; 2] {
    let mut sum = [0.0; 2];
    for c in set {
        let p = frame_placement(&model.robot, ws, c.frame)
            .translation
            .vector;
        sum[0] += p.x;
        sum[1] += p.z;
    }
    let n = set.len().max(1) as f64;
    [sum[0] / n, sum[1] / n]
}

/// The bend added to the closed-chain transition from `from` to `to` (parameters, toes at 0) as
/// `bend * 4 s (1 - s)`: none if the straight path keeps every joint within its limits and the
/// body above the floor, else the smallest bend of theta3 or theta4 (2.5 deg steps) that does;
/// the least bad candidate when none does.
fn transition_bend(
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
fn max_limit_excess(model: &CrawlModel, q: &[f64]) -> f64 {
    (0..q.len())
        .map(|j| crate::kinematics::crawl_pose::limit_excess(&model.robot, j, q[j]))
        .fold(0.0, f64::max)
}

/// The lift added to the legs' joint-space swing from `from` to `to` (planar leg angles) with the
/// body of `body`: the smallest bend of the knee (or else of the hip) that keeps every joint
/// within its limits, no shape in the floor and the toes at least half of `lift_clearance_m`
/// above the floor at mid-swing; the least bad candidate when none does.
fn leg_lift(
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

/// The trunk's turn from the set-down pose `B` to the raise pose's tilt, resting on the floor
/// without slipping: rolling on the hip spheres (when `B` rests on them) until the trunk's edge
/// touches, then turning about that edge. Sagittal plane, world coordinates, toes at 0.
#[derive(Debug, Clone, Copy)]
struct Rock {
    /// The trunk angle at which the edge touches (`B`'s own when `B` rests on the edge).
    trunk_at_edge: f64,
    /// `B`'s hip sphere centre and radius (unused when `B` rests on the edge).
    sphere_center: [f64; 2],
    sphere_radius: f64,
    /// The hip point when the edge touches.
    hip_at_edge: [f64; 2],
    /// The edge point, fixed from then on.
    pivot: [f64; 2],
}

/// `p` turned by `angle` about `center`.
fn turn_about(p: [f64; 2], center: [f64; 2], angle: f64) -> [f64; 2] {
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
    fn new(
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
                what: "the crawl cycle's arms_forward turn".into(),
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
    fn hip(&self, start: &BodyState, trunk: f64) -> ([f64; 2], bool) {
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

/// How far from the extension's alpha (toward compression) the raise pose may lie (rad, 10 deg).
const RAISE_ALPHA_SPAN_RAD: f64 = 0.174_532_925_199_432_95;
/// How far from the compression's alpha (toward extension) the set-down pose may lie (rad,
/// 30 deg).
const SET_DOWN_ALPHA_SPAN_RAD: f64 = 0.523_598_775_598_298_8;

fn plan(
    model: &CrawlModel,
    ws: &mut Workspace,
    parameterization: &GaitParameterization,
    params: &[f64],
    settings: &CycleSettings,
) -> Result<Plan> {
    let nq = model.robot.nq();
    let mut q = vec![0.0; nq];
    let duration = parameterization.duration_s();
    let (extension, _) = parameterization.evaluate(params, 0.0)?;
    let (compression, _) = parameterization.evaluate(params, duration)?;
    let contacts = contacts(model)?;
    // A near the extension's alpha (searched toward compression) resting on the trunk's edge,
    // B near the compression's (searched toward extension) on the edge or the hips.
    let as_points = |set: &[ActiveContact]| -> Vec<(usize, f64)> {
        set.iter().map(|c| (c.frame, c.radius_m)).collect()
    };
    let mut supports = vec![as_points(&contacts.trunk_edge)];
    if !contacts.hips.is_empty() {
        supports.push(as_points(&contacts.hips));
    }
    let toward_compression = (compression[2] - extension[2]).signum();
    let rest_a = resting_pose(
        model,
        &supports,
        &[0],
        extension[2],
        toward_compression * RAISE_ALPHA_SPAN_RAD,
        RestingChoice::Rearmost,
    )?
    .parameters;
    let rest_b = resting_pose(
        model,
        &supports,
        &[0, 1],
        compression[2],
        -toward_compression * SET_DOWN_ALPHA_SPAN_RAD,
        RestingChoice::Foremost,
    )?;
    let (rest_b, rest_b_support) = (rest_b.parameters, rest_b.support);
    let (planar_a, _) = closed_chain_configuration(model, ws, rest_a, 0.0, &mut q)?;
    let edge_a = support_point(model, ws, &contacts.trunk_edge);
    let state_a = BodyState::from_closed_chain(model, &planar_a, rest_a[2], 0.0, &q);
    let branch = state_a.leg_branch(model, &planar_a)?;
    let (planar_b, _) = closed_chain_configuration(model, ws, rest_b, 0.0, &mut q)?;
    let start = BodyState::from_closed_chain(model, &planar_b, rest_b[2], 0.0, &q);
    if start.leg_branch(model, &planar_b)? != branch {
        return Err(Error::Solver {
            what: "the crawl cycle".into(),
            message: "the legs of the raise and set-down poses lie on different branches of \
                      the tibia-foot chain"
                .into(),
        });
    }
    let rock = Rock::new(
        model,
        ws,
        &contacts,
        (rest_b, &start, rest_b_support == 1),
        state_a.trunk,
    )?;
    let step = rock.pivot[0] - edge_a[0];
    if step <= 0.0 {
        return Err(Error::Solver {
            what: "the crawl cycle".into(),
            message: format!(
                "the set-down pose's trunk edge is not ahead of the raise pose's (by {step} m): \
                 the gait would not advance"
            ),
        });
    }
    let raised = state_a.shifted(step);
    let mut swing_start = raised;
    swing_start.thigh = raised.trunk + (start.thigh - start.trunk);
    swing_start.toe = [0.0, 0.0];
    let from = swing_start.leg_angles(model, branch)?;
    // The end angles taken within half a turn of the start's, so the swing never wraps.
    let to_raw = raised.leg_angles(model, branch)?;
    let to: [f64; 3] = std::array::from_fn(|i| {
        from[i] + crate::kinematics::crawl_model::wrap_angle(to_raw[i] - from[i])
    });
    let lift = leg_lift(
        model,
        ws,
        &raised,
        branch,
        from,
        to,
        settings.lift_clearance_m,
    )?;
    Ok(Plan {
        parameterization: *parameterization,
        params: params.to_vec(),
        rest_a,
        rest_b,
        extension,
        compression,
        start,
        raised,
        rock,
        elbow_heights: [planar_b.points[5][1], planar_a.points[5][1]],
        branch,
        leg_swing: [from, to, lift],
        bends: [
            transition_bend(model, ws, rest_a, extension),
            transition_bend(model, ws, compression, rest_b),
        ],
        step,
        contacts,
    })
}

/// `a + (b - a) w + bend 4 w (1 - w)`, componentwise.
fn bent(a: [f64; 3], b: [f64; 3], bend: [f64; 3], w: f64) -> [f64; 3] {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * w + bend[i] * 4.0 * w * (1.0 - w))
}

impl Plan {
    /// The frame of segment `k` at normalized time `u` in [0, 1].
    fn pose(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
        settings: &CycleSettings,
        k: usize,
        u: f64,
        q: &mut [f64],
    ) -> Result<(
        nalgebra::IsometryMatrix3<f64>,
        PhaseKind,
        Vec<ActiveContact>,
    )> {
        let c = &self.contacts;
        let s = smooth(u);
        let lift = settings.lift_clearance_m * 4.0 * s * (1.0 - s);
        // The hip angle (thigh against trunk) of B, held while the trunk turns.
        let hip_angle = self.start.thigh - self.start.trunk;
        match k {
            0 => {
                let trunk = self.start.trunk + (self.raised.trunk - self.start.trunk) * s;
                let (hip, on_hips) = self.rock.hip(&self.start, trunk);
                let mut state = self.start.blend(&self.raised, 0.0, self.start.toe, 0.0, s);
                state.trunk = trunk;
                state.hip = hip;
                state.thigh = state.trunk + hip_angle;
                let shoulder = state.shoulder(model);
                let [z_b, z_a] = self.elbow_heights;
                let elbow_z = z_b + (z_a - z_b) * s + lift;
                let l5 = model.geometry.lengths[4];
                state.alpha = humerus_angle(
                    (elbow_z - shoulder[1]) / l5,
                    self.start.alpha + (self.raised.alpha - self.start.alpha) * s,
                )?;
                let base = state.configuration(model, ws, self.branch, q)?;
                let trunk_support = if on_hips { &c.hips } else { &c.trunk_edge };
                let edge = [trunk_support.clone(), c.toes.clone()].concat();
                Ok((base, PhaseKind::OpenChain, edge))
            }
            1 => {
                let mut state = self.raised;
                let [from, to, leg_lift] = self.leg_swing;
                state.legs = Some(bent(from, to, leg_lift, s));
                let base = state.configuration(model, ws, self.branch, q)?;
                let edge = [c.trunk_edge.clone(), c.forearms.clone()].concat();
                Ok((base, PhaseKind::OpenChain, edge))
            }
            2 => {
                let p = bent(self.rest_a, self.extension, self.bends[0], s);
                let (_, base) = closed_chain_configuration(model, ws, p, self.step, q)?;
                Ok((base, PhaseKind::Transition, c.closed_chain()))
            }
            3 => {
                let t = self.parameterization.duration_s() * s;
                let (p, _) = self.parameterization.evaluate(&self.params, t)?;
                let (_, base) = closed_chain_configuration(model, ws, p, self.step, q)?;
                Ok((base, PhaseKind::ClosedChain, c.closed_chain()))
            }
            _ => {
                let p = bent(self.compression, self.rest_b, self.bends[1], s);
                let (_, base) = closed_chain_configuration(model, ws, p, self.step, q)?;
                Ok((base, PhaseKind::Transition, c.closed_chain()))
            }
        }
    }
}

/// Frames per segment for `durations` at `rate` (at least 2 each).
/// The most frames a cycle may have (10 minutes at 50 Hz, or a second at 30 kHz).
const MAX_FRAMES: f64 = 30_000.0;

/// Frames per segment for `durations` at `rate` (at least 2 each). Errors beyond
/// [`MAX_FRAMES`] in all.
fn frame_counts(durations: &[f64; SEGMENTS], rate: f64) -> Result<[usize; SEGMENTS]> {
    let total: f64 = durations.iter().map(|d| d * rate).sum();
    if total.is_nan() || total > MAX_FRAMES {
        return Err(Error::invalid_parameter(
            "rate_hz",
            rate,
            format!(
                "{:.0} s at this rate would be {total:.0} frames, more than {MAX_FRAMES} \
                 (check cycle_duration_s, stroke_duration_s and rate_hz)",
                durations.iter().sum::<f64>()
            ),
        ));
    }
    let mut n = [0; SEGMENTS];
    for (k, d) in durations.iter().enumerate() {
        n[k] = ((d * rate - 1e-9).ceil() as usize).max(2);
    }
    Ok(n)
}

/// The absolute humerus angle whose sine is `sine`, on the side (cosine sign) of `near`.
/// Errors when |sine| > 1: the elbow cannot be that far above or below the shoulder.
fn humerus_angle(sine: f64, near: f64) -> Result<f64> {
    if sine.is_nan() || sine.abs() > 1.0 + 1e-9 {
        return Err(Error::Solver {
            what: "the crawl cycle's arms_forward".into(),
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

fn sample(
    model: &CrawlModel,
    ws: &mut Workspace,
    plan: &Plan,
    settings: &CycleSettings,
    counts: [usize; SEGMENTS],
) -> Result<Vec<MotionFrame>> {
    let dt = 1.0 / settings.rate_hz;
    let total: usize = counts.iter().sum();
    let mut frames = Vec::with_capacity(total + 1);
    let mut q = vec![0.0; model.robot.nq()];
    let mut index = 0usize;
    for (k, &n) in counts.iter().enumerate() {
        let last = k == SEGMENTS - 1;
        for i in 0..(n + usize::from(last)) {
            let u = i as f64 / n as f64;
            let (base, phase, contacts) =
                plan.pose(model, ws, settings, k, u, &mut q)
                    .map_err(|e| Error::Solver {
                        what: format!(
                            "the crawl cycle's {} segment at {:.0} % of it",
                            SEGMENT_NAMES[k],
                            100.0 * u
                        ),
                        message: e.to_string(),
                    })?;
            frames.push(MotionFrame {
                time_s: index as f64 * dt,
                q: q.clone(),
                base,
                phase,
                segment: SEGMENT_NAMES[k].to_string(),
                contacts,
            });
            index += 1;
        }
    }
    Ok(frames)
}

/// Per segment, the largest finite-difference joint speed over its velocity limit.
fn peak_velocity_fractions(
    robot: &RobotModel,
    frames: &[MotionFrame],
    counts: [usize; SEGMENTS],
) -> [f64; SEGMENTS] {
    let mut peaks = [0.0f64; SEGMENTS];
    let mut start = 0;
    for (k, &n) in counts.iter().enumerate() {
        for i in start..start + n {
            let (a, b) = (&frames[i], &frames[i + 1]);
            let dt = b.time_s - a.time_s;
            for (j, joint) in robot.joints().iter().enumerate() {
                let limit = joint.limits.velocity;
                if limit.is_finite() && limit > 0.0 {
                    peaks[k] = peaks[k].max((b.q[j] - a.q[j]).abs() / dt / limit);
                }
            }
        }
        start += n;
    }
    peaks
}

/// Builds the whole crawl cycle for the closed-chain gait `params` of `parameterization` (see
/// the module documentation for the segments and the timing).
///
/// Errors: invalid settings or parameters, and any pose of the cycle the kinematics cannot
/// reach (closed chain not closing, toe out of the leg's reach, no resting pose).
pub fn build_cycle(
    model: &CrawlModel,
    parameterization: &GaitParameterization,
    params: &[f64],
    settings: &CycleSettings,
) -> Result<Cycle> {
    settings.validate()?;
    parameterization.validate()?;
    if params.len() != parameterization.dimension() {
        return Err(Error::Dimension {
            what: "gait parameters".into(),
            expected: parameterization.dimension(),
            actual: params.len(),
        });
    }
    for &p in params {
        crate::error::ensure_finite("gait parameter", p)?;
    }
    let others = (SEGMENTS - 1) as f64 * settings.min_segment_s;
    if let Some(cycle) = settings.cycle_duration_s {
        // Checked before the (slower) plan: it does not need it.
        let stroke = settings
            .stroke_duration_s
            .unwrap_or(parameterization.duration_s());
        let rest = cycle - stroke;
        if rest < others {
            return Err(Error::invalid_parameter(
                "cycle_duration_s",
                cycle,
                format!(
                    "leaves {rest:.3} s besides the {stroke:.3} s stroke; the four other \
                     segments need at least {} s each (min_segment_s)",
                    settings.min_segment_s
                ),
            ));
        }
    }
    let mut ws = model.workspace();
    let plan = plan(model, &mut ws, parameterization, params, settings)?;
    let cycle = settings
        .cycle_duration_s
        .unwrap_or(plan.step / settings.target_speed_m_s);
    let stroke = match (settings.stroke_duration_s, settings.cycle_duration_s) {
        (Some(d), _) => d,
        // Aiming at the target speed: what the other segments' minimum leaves, at most T.
        (None, None) => (cycle - others)
            .min(parameterization.duration_s())
            .max(settings.min_segment_s),
        (None, Some(_)) => parameterization.duration_s(),
    };
    let rest = cycle - stroke;
    let share = |w: f64| (w * rest).max(settings.min_segment_s);
    let mut durations: [f64; SEGMENTS] = std::array::from_fn(|k| share(SHARES[k]));
    durations[3] = stroke;
    let mut slowdown = [1.0; SEGMENTS];
    let mut counts = frame_counts(&durations, settings.rate_hz)?;
    let mut frames = sample(model, &mut ws, &plan, settings, counts)?;
    let mut peaks = peak_velocity_fractions(&model.robot, &frames, counts);
    if settings.respect_velocity_limits {
        for _ in 0..4 {
            let mut changed = false;
            let before = peaks;
            for k in 0..SEGMENTS {
                if peaks[k] > 1.0 {
                    // Rest-to-rest: speeds scale with 1 / duration. Margin for the sampling.
                    let factor = peaks[k] * 1.02;
                    durations[k] *= factor;
                    slowdown[k] *= factor;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
            counts = frame_counts(&durations, settings.rate_hz)?;
            frames = sample(model, &mut ws, &plan, settings, counts)?;
            peaks = peak_velocity_fractions(&model.robot, &frames, counts);
            // A speed that slowing does not lower is not a matter of timing: stop.
            if (0..SEGMENTS).any(|k| before[k] > 1.0 && peaks[k] >= before[k]) {
                break;
            }
        }
    }
    let dt = 1.0 / settings.rate_hz;
    let mut segments = Vec::with_capacity(SEGMENTS);
    let mut start = 0usize;
    for k in 0..SEGMENTS {
        segments.push(SegmentSpan {
            name: SEGMENT_NAMES[k].to_string(),
            phase: frames[start].phase,
            start_s: start as f64 * dt,
            end_s: (start + counts[k]) as f64 * dt,
            velocity_slowdown: slowdown[k],
            peak_velocity_fraction: peaks[k],
        });
        start += counts[k];
    }
    let mut limit_violations: Vec<(String, String, f64)> = Vec::new();
    let mut lowest = f64::INFINITY;
    for frame in &frames {
        crate::kinematics::forward::forward_kinematics(
            &model.robot,
            &mut ws,
            &frame.base,
            &frame.q,
        );
        let (low, _) = crate::kinematics::crawl_pose::collision_height_range(&model.robot, &ws);
        lowest = lowest.min(low);
        for (j, joint) in model.robot.joints().iter().enumerate() {
            let excess = crate::kinematics::crawl_pose::limit_excess(&model.robot, j, frame.q[j]);
            if excess > crate::kinematics::crawl_pose::LIMIT_TOLERANCE {
                match limit_violations
                    .iter_mut()
                    .find(|(s, n, _)| *s == frame.segment && *n == joint.name)
                {
                    Some(entry) => entry.2 = entry.2.max(excess),
                    None => {
                        limit_violations.push((frame.segment.clone(), joint.name.clone(), excess))
                    }
                }
            }
        }
    }
    let duration = frames.last().map_or(0.0, |f| f.time_s);
    Ok(Cycle {
        frames,
        forward_distance_m: plan.step,
        duration_s: duration,
        speed_m_s: plan.step / duration,
        segments,
        cycles: 1,
        limit_violations,
        lowest_point_m: lowest,
    })
}

impl Cycle {
    /// The cycle played `cycles` times: each further cycle shifted by `duration_s` in time and
    /// `forward_distance_m` in x, dropping its first frame (the previous cycle's last).
    pub fn repeat(&self, cycles: usize) -> Result<Cycle> {
        if cycles == 0 || self.frames.len() < 2 {
            return Err(Error::invalid_parameter(
                "cycles",
                cycles,
                "must be at least 1, on a cycle of at least two frames",
            ));
        }
        let mut out = self.clone();
        out.frames = Vec::with_capacity(self.frames.len() * cycles);
        out.segments = Vec::with_capacity(self.segments.len() * cycles);
        for c in 0..cycles {
            let (dt, dx) = (
                c as f64 * self.duration_s,
                c as f64 * self.forward_distance_m,
            );
            let shift = nalgebra::Translation3::new(dx, 0.0, 0.0);
            for frame in self.frames.iter().skip(usize::from(c > 0)) {
                let mut f = frame.clone();
                f.time_s += dt;
                f.base = shift * f.base;
                out.frames.push(f);
            }
            for s in &self.segments {
                let mut s = s.clone();
                s.start_s += dt;
                s.end_s += dt;
                out.segments.push(s);
            }
        }
        out.duration_s = self.duration_s * cycles as f64;
        out.cycles = self.cycles * cycles;
        Ok(out)
    }

    /// The joint trajectory: every joint of `robot` by name, the frame times, angles and the
    /// segments as phases. Errors when `robot` is not the model the cycle was built on.
    pub fn trajectory(&self, robot: &RobotModel) -> Result<Trajectory> {
        if let Some(frame) = self.frames.first() {
            if frame.q.len() != robot.nq() {
                return Err(Error::Dimension {
                    what: "cycle frame joints against the robot's".into(),
                    expected: robot.nq(),
                    actual: frame.q.len(),
                });
            }
        }
        let mut metadata = serde_json::Map::new();
        metadata.insert("robot".into(), robot.name().into());
        metadata.insert("forward_distance_m".into(), self.forward_distance_m.into());
        metadata.insert("speed_m_s".into(), self.speed_m_s.into());
        metadata.insert("cycles".into(), self.cycles.into());
        Ok(Trajectory {
            names: robot.joints().iter().map(|j| j.name.clone()).collect(),
            times_s: self.frames.iter().map(|f| f.time_s).collect(),
            angles_rad: self.frames.iter().map(|f| f.q.clone()).collect(),
            phases: self
                .segments
                .iter()
                .map(|s| PhaseSpan {
                    name: s.name.clone(),
                    start_s: s.start_s,
                    end_s: s.end_s,
                })
                .collect(),
            metadata,
        })
    }
}

//! The whole crawl cycle of the seed (section 4.2, Fig. 14) as full-body motion.
//!
//! # Segments
//!
//! A cycle starts and ends in the set-down resting pose `B` (toes and forearms on the floor, the
//! trunk resting on it: on the hip spheres or the torso's lower front edge, see the private
//! module `resting`), toes at world x = 0:
//!
//! 1. `right_arm_forward` (open chain, carried by the trunk, the toes and the left forearm and
//!    hand flat on the floor): the trunk holds `B`'s tilt while the right arm is lifted and
//!    carried forward, by a joint-space swing with a lift of its shoulder pitch, to its stand:
//!    its hand tip (`contacts.hand_tips`) on the floor where `A`'s flat right forearm puts it,
//!    the elbow up.
//! 2. `left_arm_forward` (open chain, carried by the trunk, the toes and the right hand tip):
//!    the left forearm is lifted and carried forward to `A`'s floor point while the trunk turns
//!    from `B`'s tilt to `A`'s without slipping (rolling on the hip spheres when `B` rests on
//!    them until the torso's edge touches, then turning about that edge); the right arm keeps its
//!    hand tip where it is (`planted_arm`, solved on the 3-D arm) and its forearm comes down flat
//!    onto the floor as the shoulder lowers.
//! 3. `legs_forward` (open chain, carried by the trunk's edge and the forearms): the toes are
//!    lifted (a joint-space swing of ankle, knee and hip with a knee or hip bend, the toes at
//!    least half of `lift_clearance_m` up at mid-swing) and carried forward by `D`.
//! 4. `raise` (transition, toes and forearms fixed): a closed-chain motion
//!    ([`closed_chain_configuration`]) from `A` to the extension pose.
//! 5. `stroke` (closed chain, toes and forearms fixed): the optimized splines
//!    `[theta3(t), theta4(t), alpha(t)]` from extension (`alpha_start`) to compression
//!    (`alpha_end`), carrying the body forward.
//! 6. `set_down` (transition, toes and forearms fixed): closed chain from compression to `B`,
//!    the trunk lowered onto the floor.
//!
//! `D` = [`Cycle::forward_distance_m`] is how far ahead of `A`'s torso edge (toes at the same
//! place) the edge lands at the end of the turn in `left_arm_forward`; the last frame is the first
//! moved by `D` in x, with equal joints (to rounding), so cycles chain. Raise and set down bend
//! their straight path in (theta3, theta4) where it would leave a joint limit.
//!
//! Why the trunk turns while a forearm is in the air: with a forearm flat on the floor, the
//! elbow lies on the circle of radius `l5` about the shoulder at the forearm's height, so a body
//! at rest has a single floor point per forearm, and forearms put down again without the body
//! having moved would land where they were. The trunk's tilt sets the shoulder height and with it
//! that point. Why one arm at a time: on the Nao every resting pose within the joint limits has
//! the centre of mass 1.7 to 2.6 cm ahead of the trunk's resting edge, so the trunk and the toes
//! alone do not hold it, and a cycle that lifted both forearms at once (the earlier one) leaned on
//! them while they were meant to be in the air; in physics the loaded forearms stuck and the
//! shoulders saturated. With one arm standing, every segment of the cycle is statically stable
//! and carried by its planned contacts (the checks find every frame so on the Nao).
//!
//! # Timing
//!
//! Every segment is rest-to-rest: it starts and ends with all joint velocities zero, so every
//! transition is continuous in position and velocity. The stroke is time-warped by the quintic
//! `s(u) = 10u^3 - 15u^4 + 6u^5` (`t = T s(u)`): the statics are quasi-static, so the warp keeps
//! the poses and their torques. The cycle duration defaults to `D / target_speed_m_s`; the
//! segments other than the stroke share what remains (each arm forward 12.5 %, legs forward
//! 20 %, raise 30 %, set down 25 %, at least `min_segment_s` each). A segment in which a joint would
//! exceed its URDF velocity limit is slowed to the slowest necessary duration, and then one whose
//! torques with inertia would exceed the effort limits (both reported in [`Cycle::segments`]).

mod arms;
mod body_state;
mod contacts;
mod paths;
mod planned;
mod planted_arm;
mod resting;
mod settings;
mod torque_timing;

use serde::{Deserialize, Serialize};

use super::frames::{ActiveContact, MotionFrame, PhaseKind};
use super::spline::{GaitParameterization, Parameterization};
use crate::export::{PhaseSpan, Trajectory};
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::closed_chain_configuration;
use crate::kinematics::open_chain::OpenChainBranch;
use crate::model::{RobotModel, Workspace};
use crate::{Error, Result};
use body_state::BodyState;
use contacts::{Contacts, contacts, support_point};
use paths::{Rock, bent, leg_lift, transition_bend};
use planted_arm::PlantedArm;
use resting::{RestingChoice, resting_pose};
pub use settings::CycleSettings;
use torque_timing::torque_slowdowns;

/// The number of segments of a cycle.
const SEGMENTS: usize = 6;

/// The segment names, in cycle order.
pub const SEGMENT_NAMES: [&str; SEGMENTS] = [
    "right_arm_forward",
    "left_arm_forward",
    "legs_forward",
    "raise",
    "stroke",
    "set_down",
];

/// Shares of the cycle time besides the stroke, per segment (the stroke's entry unused).
const SHARES: [f64; SEGMENTS] = [0.125, 0.125, 0.2, 0.3, 0.0, 0.25];

/// The index of the stroke in [`SEGMENT_NAMES`].
const STROKE: usize = 4;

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
    /// How much it was slowed, besides, to keep its torques with inertia within the effort
    /// limits (1 = not slowed; see [`CycleSettings::respect_torque_limits`]).
    #[serde(default = "one")]
    pub torque_slowdown: f64,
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
    /// The joint targets sent to the servos instead of the frames' angles, and the servo gain
    /// per effort they were made for ([`crate::gait::servo_targets`]); `None`: the angles.
    pub servo_targets: Option<(Vec<Vec<f64>>, f64)>,
}

fn one() -> f64 {
    1.0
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
    /// The right arm, standing on its hand tip at `A`'s point while the left moves forward
    /// (`arms.rs`).
    planted: PlantedArm,
    /// The right arm's joints (as [`PlantedArm::joints`]) along the trunk's turn, at
    /// `arms::PLANTED_STEPS` + 1 even steps of the turn's weight from 0 (`B`'s tilt) to 1 (`A`'s):
    /// the warm starts.
    planted_path: Vec<Vec<f64>>,

    /// The right arm's joints in `B`.
    right_b: Vec<f64>,
    /// The lift of the right arm's swing in `right_arm_forward`: added to its shoulder pitch as
    /// `lift * lift_profile(s)` (rad).
    right_lift: std::cell::Cell<f64>,
    /// The lift of the left arm's swing in `left_arm_forward`: added to its humerus angle as
    /// `lift * lift_profile(s)` (rad).
    left_lift: std::cell::Cell<f64>,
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
        settings.max_height_m,
    )?
    .parameters;
    let rest_b = resting_pose(
        model,
        &supports,
        &[0, 1],
        compression[2],
        -toward_compression * SET_DOWN_ALPHA_SPAN_RAD,
        RestingChoice::Foremost,
        settings.max_height_m,
    )?;
    let (rest_b, rest_b_support) = (rest_b.parameters, rest_b.support);
    let (planar_a, _) = closed_chain_configuration(model, ws, rest_a, 0.0, &mut q)?;
    let edge_a = support_point(model, ws, &contacts.trunk_edge);
    let state_a = BodyState::from_closed_chain(model, &planar_a, rest_a[2], 0.0, &q);
    let branch = state_a.leg_branch(model, &planar_a)?;
    let (planar_b, base_b) = closed_chain_configuration(model, ws, rest_b, 0.0, &mut q)?;
    let start = BodyState::from_closed_chain(model, &planar_b, rest_b[2], 0.0, &q);
    // Replaced below by the arm standing as in the end of the turn.
    let planted = PlantedArm::new(model, ws, 1, &base_b, &q);
    let right_b: Vec<f64> = planted.joints().0.iter().map(|&j| q[j]).collect();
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
    let mut plan = Plan {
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
        planted,
        planted_path: Vec::new(),
        right_b,
        right_lift: std::cell::Cell::new(0.0),
        left_lift: std::cell::Cell::new(0.0),
    };
    plan.plant_right_arm(model, ws, settings)?;
    Ok(plan)
}

impl Plan {
    /// The frame of segment `k` at normalized time `u` in [0, 1].
    fn pose(
        &self,
        model: &CrawlModel,
        ws: &mut Workspace,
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
        match k {
            0 => self.right_arm_forward(model, ws, u, q),
            1 => self.left_arm_forward(model, ws, u, q),
            2 => {
                let mut state = self.raised;
                let [from, to, leg_lift] = self.leg_swing;
                state.legs = Some(bent(from, to, leg_lift, s));
                let base = state.configuration(model, ws, self.branch, q)?;
                let edge = [c.trunk_edge.clone(), c.forearms.clone()].concat();
                Ok((base, PhaseKind::OpenChain, edge))
            }
            3 => {
                let p = bent(self.rest_a, self.extension, self.bends[0], s);
                let (_, base) = closed_chain_configuration(model, ws, p, self.step, q)?;
                Ok((base, PhaseKind::Transition, c.closed_chain()))
            }
            4 => {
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
                plan.pose(model, ws, k, u, &mut q)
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
    durations[STROKE] = stroke;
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
    let mut torque_slowdown = [1.0; SEGMENTS];
    if settings.respect_torque_limits {
        for _ in 0..4 {
            let factors = torque_slowdowns(model, &frames)?;
            if factors.iter().all(|&f| f <= 1.0) {
                break;
            }
            for k in 0..SEGMENTS {
                durations[k] *= factors[k];
                torque_slowdown[k] *= factors[k];
            }
            counts = frame_counts(&durations, settings.rate_hz)?;
            frames = sample(model, &mut ws, &plan, settings, counts)?;
            peaks = peak_velocity_fractions(&model.robot, &frames, counts);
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
            torque_slowdown: torque_slowdown[k],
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
        servo_targets: None,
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
        // Targets are made for the frames they go with (set them on the repeated cycle).
        out.servo_targets = None;
        Ok(out)
    }

    /// Sends `targets` (one per frame, every joint, rad) to the servos instead of the frames'
    /// angles, made for servo gain `gain_per_effort` ([`crate::gait::servo_targets`]).
    pub fn set_servo_targets(
        &mut self,
        targets: Vec<Vec<f64>>,
        gain_per_effort: f64,
    ) -> Result<()> {
        let nq = self.frames.first().map_or(0, |f| f.q.len());
        if targets.len() != self.frames.len() || targets.iter().any(|t| t.len() != nq) {
            return Err(Error::Dimension {
                what: "servo targets against the cycle's frames".into(),
                expected: self.frames.len(),
                actual: targets.len(),
            });
        }
        self.servo_targets = Some((targets, gain_per_effort));
        Ok(())
    }

    /// The joint trajectory: every joint of `robot` by name, the frame times, the angles the
    /// servos are sent (the servo targets when set, else the frames' angles; the plan's own in
    /// `metadata.planned`) and the segments as phases. Errors when `robot` is not the model the
    /// cycle was built on.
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
        metadata.insert("planned".into(), self.planned_metadata(robot));
        let angles_rad = match &self.servo_targets {
            Some((targets, gain)) => {
                let largest = targets
                    .iter()
                    .zip(&self.frames)
                    .flat_map(|(t, f)| t.iter().zip(&f.q).map(|(a, b)| (a - b).abs()))
                    .fold(0.0, f64::max);
                metadata.insert(
                    "servo_targets".into(),
                    serde_json::json!({
                        "position_gain_per_effort_per_rad": gain,
                        "largest_offset_from_plan_rad": largest,
                    }),
                );
                targets.clone()
            }
            None => self.frames.iter().map(|f| f.q.clone()).collect(),
        };
        Ok(Trajectory {
            names: robot.joints().iter().map(|j| j.name.clone()).collect(),
            times_s: self.frames.iter().map(|f| f.time_s).collect(),
            angles_rad,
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

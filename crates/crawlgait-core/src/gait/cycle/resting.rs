//! The resting poses the cycle passes through: closed-chain poses (toes and forearms on the floor,
//! the model's elbow distance) whose trunk also rests on the floor.
//!
//! Why not the seed's "chest and knees" pose: on the Nao, with toes, forearms, chest and knee caps
//! all on the floor at the Table 1 elbow distance, the toes sit so close to the knees that
//! AnklePitch is 0.23 to 0.45 rad beyond its -1.189 rad limit, whatever the hip angle (measured
//! over hip angles -60..30 deg). Lifting the knees frees the legs: with the trunk resting on the
//! lower front edge of the torso (the trunk tilted head up by 13 to 27 deg) there are poses
//! within every joint limit for alpha from about -40 to -85 deg.
//!
//! A resting pose is found at a given alpha by scanning theta3 in 2.5 deg and theta4 in 1.25 deg
//! steps over the ranges the knee's and hip's joint limits allow, then
//! solving theta3 (regula falsi) so that the lowest point of the trunk's collision shapes is
//! exactly on the floor. Of the candidates within the joint limits whose other shapes clear the
//! floor, with a [`RestingPose::score`] of at least [`MIN_SCORE`] and resting on an allowed
//! support, the rearmost or foremost is kept ([`RestingChoice`]).

use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::{
    LIMIT_TOLERANCE, arm_failure_depends_on_pose, closed_chain_configuration,
    collision_height_range_of, planar_base, shape_half_height,
};
use crate::kinematics::forward::{forward_kinematics_of, frame_placement};
use nalgebra::IsometryMatrix3;
use rayon::prelude::*;

use crate::model::{Shape, Workspace};
use crate::units::{deg_to_rad, rad_to_deg};
use crate::{Error, Result};

mod diagnosis;
use diagnosis::{Diagnosis, lowest_other_body};

/// The theta3 step (deg). The scanned theta3 and theta4 ranges are the knee's and hip's planar
/// ranges that their joint limits allow ([`scan_ranges_deg`]).
const SCAN_STEP_DEG: f64 = 2.5;
/// The theta4 step (deg): finer, since the resting poses crowd against the hip's limit.
const THETA4_STEP_DEG: f64 = 1.25;
/// How close to the floor (m) the points of a support set must be: a tenth of the checks'
/// contact tolerance.
const EDGE_CONTACT_TOLERANCE_M: f64 = 1e-5;
/// Scales of the score: 1 cm of clearance counts as much as 0.05 rad of joint-limit margin.
/// The least score a resting pose must have: 2 mm of clearance and 0.01 rad of limit margin.
const MIN_SCORE: f64 = 0.2;
const CLEARANCE_SCALE_M: f64 = 0.01;
const MARGIN_SCALE_RAD: f64 = 0.05;

/// A resting pose: its parameters and how well it clears the floor and the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RestingPose {
    /// `[theta3, theta4, alpha]` (rad).
    pub parameters: [f64; 3],
    /// Lowest point of the shapes other than the trunk's and the contact links' (m).
    pub clearance_m: f64,
    /// The smaller of the clearance over 1 cm and the joints' limit margin over 0.05 rad: the
    /// candidate with the largest is kept.
    pub score: f64,
    /// The smallest distance of a moving joint from its limits (rad).
    pub margin_rad: f64,
    /// Which of the support sets touches the floor (the first when several do).
    pub support: usize,
    /// The mean x of that set's points, toes at x = 0 (m).
    pub contact_x_m: f64,
    /// The highest point of the collision shapes (m).
    pub highest_m: f64,
}

/// What a candidate pose scores: trunk height, other shapes' lowest point, limit excess.
struct Heights {
    trunk: f64,
    /// The highest point of every shape.
    highest: f64,
    /// Per support set: the height of its highest point (m) and the mean x of its points.
    supports: Vec<(f64, f64)>,
    others: f64,
    excess: f64,
    /// The smallest distance of a moving joint from its limits (rad).
    margin: f64,
}

struct Evaluator<'a> {
    model: &'a CrawlModel,
    ws: Workspace,
    q: Vec<f64>,
    trunk_bodies: Vec<usize>,
    contact_bodies: Vec<usize>,
    /// The sets of points the trunk may rest on: `(frame, radius below it)`; in a resting pose
    /// every point of one set touches the floor.
    supports: Vec<Vec<(usize, f64)>>,
    moving: Vec<usize>,
    /// The scanned theta3 and theta4 ranges (deg): [`scan_ranges_deg`].
    ranges_deg: [(f64, f64); 2],
    /// The trunk's collision shapes placed relative to the root body, when the trunk's height
    /// can be had from the planar pose alone (see [`trunk_shapes`]); `None`: from the whole
    /// configuration.
    trunk_shapes: Option<Vec<(IsometryMatrix3<f64>, Shape)>>,
}

/// The joints whose child is a trunk body, in joint order, when every one of them is a joint
/// the crawl does not move (then the trunk's placement follows from the root's, and the root's
/// from the planar pose) and the arms cannot fail pose by pose (the Nao method: then a planar
/// pose that solves is a configuration that solves, as [`Evaluator::heights`] needs). The
/// root must be a trunk body. The template's joint values are those of every configuration for
/// such joints.
fn trunk_chain(model: &CrawlModel, trunk_bodies: &[usize]) -> Option<Vec<usize>> {
    let robot = &model.robot;
    if !trunk_bodies.contains(&0) {
        return None;
    }
    if !matches!(arm_failure_depends_on_pose(model), Ok(false)) {
        return None;
    }
    let moving = model.moving_joints();
    let joints: Vec<usize> = (0..robot.joints().len())
        .filter(|&j| trunk_bodies.contains(&robot.joints()[j].child_body))
        .collect();
    // Not moved, not following a moved joint (its value is then the template's, mimic
    // enforced, as in every configuration), and hanging from the trunk.
    let rigid = joints.iter().all(|&j| {
        let joint = &robot.joints()[j];
        !moving.contains(&j)
            && joint.mimic.is_none_or(|m| !moving.contains(&m.leader))
            && (joint.parent_body == 0 || trunk_bodies.contains(&joint.parent_body))
    });
    rigid.then_some(joints)
}

/// The trunk's collision shapes placed relative to the root body, when [`trunk_chain`] says
/// the trunk is rigid with the root in every configuration (the template's joint values).
fn trunk_shapes(
    model: &CrawlModel,
    trunk_bodies: &[usize],
) -> Option<Vec<(IsometryMatrix3<f64>, Shape)>> {
    let joints = trunk_chain(model, trunk_bodies)?;
    let robot = &model.robot;
    let mut ws = model.workspace();
    forward_kinematics_of(
        robot,
        &mut ws,
        &IsometryMatrix3::identity(),
        &model.template,
        &joints,
    );
    Some(
        robot
            .collisions()
            .iter()
            .filter(|c| trunk_bodies.contains(&c.body))
            .map(|c| (ws.body_placements[c.body] * c.placement, c.shape))
            .collect(),
    )
}

impl Evaluator<'_> {
    /// The lowest point of the trunk's shapes (m) at `parameters`, `None` where the pose does not
    /// solve: the value [`Evaluator::heights`] gives (to rounding: the shapes are placed from
    /// the root in one step, not joint by joint), but from the planar pose and the trunk's
    /// shapes alone when [`trunk_chain`] allows (far cheaper than the whole configuration, whose
    /// arms need three passes of forward kinematics; the scan's bulk).
    fn trunk_height(&mut self, parameters: [f64; 3]) -> Option<f64> {
        let Some(shapes) = &self.trunk_shapes else {
            return self.heights(parameters).map(|h| h.trunk);
        };
        let [theta3, theta4, alpha] = parameters;
        let planar = self.model.chain.try_solve(theta3, theta4, alpha)?;
        let base = planar_base(self.model, &planar, 0.0);
        let mut low = f64::INFINITY;
        for (relative, shape) in shapes {
            let placement = base * relative;
            let half = shape_half_height(*shape, placement.rotation.matrix());
            low = low.min(placement.translation.vector.z - half);
        }
        Some(low)
    }

    fn heights(&mut self, parameters: [f64; 3]) -> Option<Heights> {
        closed_chain_configuration(self.model, &mut self.ws, parameters, 0.0, &mut self.q).ok()?;
        let robot = &self.model.robot;
        let (trunk, _) =
            collision_height_range_of(robot, &self.ws, |b| self.trunk_bodies.contains(&b));
        let (others, _) = collision_height_range_of(robot, &self.ws, |b| {
            !self.trunk_bodies.contains(&b) && !self.contact_bodies.contains(&b)
        });
        let supports = self
            .supports
            .iter()
            .map(|set| {
                let mut high = f64::NEG_INFINITY;
                let mut x = 0.0;
                for &(f, radius) in set {
                    let p = frame_placement(robot, &self.ws, f).translation.vector;
                    high = high.max(p.z - radius);
                    x += p.x / set.len() as f64;
                }
                (high, x)
            })
            .collect();
        let (_, highest) = collision_height_range_of(robot, &self.ws, |_| true);
        let excess = super::paths::max_limit_excess(self.model, &self.q);
        let margin = self
            .moving
            .iter()
            .map(|&j| {
                let l = robot.joints()[j].limits;
                (self.q[j] - l.lower).min(l.upper - self.q[j])
            })
            .fold(f64::INFINITY, f64::min);
        Some(Heights {
            trunk,
            highest,
            supports,
            others,
            excess,
            margin,
        })
    }
}

/// The bodies rigid with the trunk in the crawl: the chest frame's body and every body joined to
/// it, up or down the tree, only by joints the crawl does not move (the head, the pelvis and hip
/// blocks of the Nao; Romeo's pelvis, the root above its torso's fixed trunk yaw).
pub(crate) fn trunk_bodies(model: &CrawlModel) -> Vec<usize> {
    let robot = &model.robot;
    let moving = model.moving_joints();
    let chest = robot.frame(model.frames.chest).body;
    let mut rigid = vec![false; robot.bodies().len()];
    rigid[chest] = true;
    let held = |j: usize| !moving.contains(&j);
    // Parents come before children: one pass up the tree from the chest's body, then one down
    // from every body reached.
    for (b, body) in robot.bodies().iter().enumerate().rev() {
        if let Some(j) = body.parent_joint
            && rigid[b]
            && held(j)
        {
            rigid[robot.joints()[j].parent_body] = true;
        }
    }
    for (b, body) in robot.bodies().iter().enumerate() {
        if let Some(j) = body.parent_joint
            && rigid[robot.joints()[j].parent_body]
            && held(j)
        {
            rigid[b] = true;
        }
    }
    (0..rigid.len()).filter(|&b| rigid[b]).collect()
}

/// The bodies that carry the toe and forearm contacts (their shapes touch the floor by design).
fn contact_bodies(model: &CrawlModel) -> Vec<usize> {
    let robot = &model.robot;
    let f = &model.frames;
    let mut bodies: Vec<usize> = f
        .toes
        .iter()
        .flatten()
        .chain(f.forearms.iter().flatten())
        .map(|&id| robot.frame(id).body)
        .collect();
    // The hands beyond the forearms lie on the floor with them.
    let forearm_bodies = bodies.clone();
    for (b, body) in robot.bodies().iter().enumerate() {
        let parent = body.parent_joint.map(|j| robot.joints()[j].parent_body);
        if parent.is_some_and(|p| forearm_bodies.contains(&p)) {
            bodies.push(b);
        }
    }
    bodies.sort_unstable();
    bodies.dedup();
    bodies
}

/// The theta3 and theta4 ranges (deg) of the scan: the planar ranges the knee's and the hip's
/// joint limits allow (both sides), widened to the scan's steps (multiples of them, so the
/// points are exact in binary: the crossings just outside a limit are scanned too).
fn scan_ranges_deg(model: &CrawlModel) -> [(f64, f64); 2] {
    let range = |i: usize, step: f64| {
        let (lo, hi) = crate::kinematics::feasibility::planar_range(model, i);
        (
            (rad_to_deg(lo) / step).floor() * step,
            (rad_to_deg(hi) / step).ceil() * step,
        )
    };
    [range(1, SCAN_STEP_DEG), range(2, THETA4_STEP_DEG)]
}

/// Every resting pose at `alpha` (one per theta4 of the scan and crossing).
fn resting_poses_at(eval: &mut Evaluator<'_>, alpha: f64, out: &mut Vec<RestingPose>) {
    resting_poses_diagnosed(eval, alpha, out, None);
}

/// [`resting_poses_at`], counting into `diagnosis` why each crossing is or is not a pose.
fn resting_poses_diagnosed(
    eval: &mut Evaluator<'_>,
    alpha: f64,
    out: &mut Vec<RestingPose>,
    mut diagnosis: Option<&mut Diagnosis>,
) {
    let d = deg_to_rad;
    let [range3, range4] = eval.ranges_deg;
    let n3 = ((range3.1 - range3.0) / SCAN_STEP_DEG).round() as usize;
    let n4 = ((range4.1 - range4.0) / THETA4_STEP_DEG).round() as usize;
    for i4 in 0..=n4 {
        let theta4 = d(range4.0 + THETA4_STEP_DEG * i4 as f64);
        let mut previous: Option<(f64, f64)> = None;
        for i3 in 0..=n3 {
            let theta3 = d(range3.0 + SCAN_STEP_DEG * i3 as f64);
            let Some(trunk) = eval.trunk_height([theta3, theta4, alpha]) else {
                previous = None;
                continue;
            };
            if let Some(d) = diagnosis.as_deref_mut() {
                d.solved += 1;
                d.lowest_trunk_m = Some(d.lowest_trunk_m.map_or(trunk, |l: f64| l.min(trunk)));
            }
            if let Some((t_prev, z_prev)) = previous {
                if (z_prev > 0.0) != (trunk > 0.0) {
                    match refine(eval, theta4, alpha, (t_prev, z_prev), (theta3, trunk)) {
                        Ok(pose) => out.push(pose),
                        Err(why) => {
                            if let Some(d) = diagnosis.as_deref_mut() {
                                d.count(why, eval);
                            }
                        }
                    }
                    if let Some(d) = diagnosis.as_deref_mut() {
                        d.crossings += 1;
                    }
                }
            }
            previous = Some((theta3, trunk));
        }
    }
}

/// Why a crossing is no resting pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Rejection {
    /// The pose does not solve there.
    Unsolved,
    /// No support set touches the floor (the trunk rests on another of its points).
    NoSupport,
    /// A joint is beyond its limits (the configuration stays in the evaluator's `q`).
    Limits,
    /// Another body is in the floor, or the trunk is.
    OthersInFloor,
}

/// The resting pose at the crossing of the trunk's lowest point with the floor between two scan
/// points ([`refine_root`]), if it is within the limits and the other shapes clear the floor.
fn refine(
    eval: &mut Evaluator<'_>,
    theta4: f64,
    alpha: f64,
    lower: (f64, f64),
    upper: (f64, f64),
) -> std::result::Result<RestingPose, Rejection> {
    let theta3 = refine_root(eval, theta4, alpha, lower, upper).ok_or(Rejection::Unsolved)?;
    let h = eval
        .heights([theta3, theta4, alpha])
        .ok_or(Rejection::Unsolved)?;
    let support = h
        .supports
        .iter()
        .position(|&(high, _)| high < EDGE_CONTACT_TOLERANCE_M)
        .ok_or(Rejection::NoSupport)?;
    if h.excess > LIMIT_TOLERANCE {
        return Err(Rejection::Limits);
    }
    if !(h.others > 0.0 && h.trunk > -1e-9) {
        return Err(Rejection::OthersInFloor);
    }
    Ok(RestingPose {
        parameters: [theta3, theta4, alpha],
        clearance_m: h.others,
        score: (h.others / CLEARANCE_SCALE_M).min(h.margin / MARGIN_SCALE_RAD),
        margin_rad: h.margin,
        support,
        contact_x_m: h.supports[support].1,
        highest_m: h.highest,
    })
}

/// The theta3 in `[a, b]` (`(theta3, trunk height)` at each end, heights of opposite signs) where
/// the trunk's lowest point is on the floor: the end of the final bracket on the side above it.
/// The Illinois variant of regula falsi keeps the bracket and converges superlinearly: a few
/// evaluations where a bisection to the same 1e-13 rad took 45 (it cost a seventh of
/// `crawlgait run`'s CPU time).
fn refine_root(
    eval: &mut Evaluator<'_>,
    theta4: f64,
    alpha: f64,
    (mut a, mut z_a): (f64, f64),
    (mut b, mut z_b): (f64, f64),
) -> Option<f64> {
    let sign_a = z_a > 0.0;
    // Which end moved last (-1 a, +1 b): when the same end is kept twice, its value is halved.
    let mut side = 0;
    for _ in 0..100 {
        if (b - a).abs() < 1e-13 {
            break;
        }
        let secant = (a * z_b - b * z_a) / (z_b - z_a);
        // Stay strictly inside the bracket (rounding, or a flat function).
        let m = if secant.is_finite() && (secant - a) * (secant - b) < 0.0 {
            secant
        } else {
            0.5 * (a + b)
        };
        let z_m = eval.trunk_height([m, theta4, alpha])?;
        if (z_m > 0.0) == sign_a {
            a = m;
            z_a = z_m;
            if side == -1 {
                z_b *= 0.5;
            }
            side = -1;
        } else {
            b = m;
            z_b = z_m;
            if side == 1 {
                z_a *= 0.5;
            }
            side = 1;
        }
        // Just above the floor to a picometre: that end is the one kept below.
        if z_m > 0.0 && z_m < 1e-12 {
            break;
        }
    }
    // The end whose trunk point is on or just above the floor.
    Some(if sign_a { a } else { b })
}

/// Which resting pose [`resting_pose`] keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RestingChoice {
    /// The trunk edge furthest back (the raise pose: the most room for the stroke).
    Rearmost,
    /// The trunk edge furthest forward (the set-down pose).
    Foremost,
}

/// The resting pose for alphas from `alpha` to `alpha + span` (rad; either sign), in 1 deg
/// steps: of the poses whose [`RestingPose::score`] is at least [`MIN_SCORE`], the rearmost or
/// foremost of those whose highest point is at most `max_height_m`, or of all when none is.
/// Errors when there is none: the message says where it looked.
pub(crate) fn resting_pose(
    model: &CrawlModel,
    supports: &[Vec<(usize, f64)>],
    allowed_supports: &[usize],
    alpha: f64,
    span: f64,
    choice: RestingChoice,
    max_height_m: f64,
) -> Result<RestingPose> {
    let trunk_bodies = trunk_bodies(model);
    let contact_bodies = contact_bodies(model);
    let moving = model.moving_joints();
    let trunk_shapes = trunk_shapes(model, &trunk_bodies);
    let ranges_deg = scan_ranges_deg(model);
    let evaluator = || Evaluator {
        model,
        ws: model.workspace(),
        q: vec![0.0; model.robot.nq()],
        trunk_bodies: trunk_bodies.clone(),
        contact_bodies: contact_bodies.clone(),
        supports: supports.to_vec(),
        moving: moving.clone(),
        ranges_deg,
        trunk_shapes: trunk_shapes.clone(),
    };
    let step = deg_to_rad(1.0) * span.signum();
    let count = (span.abs() / step.abs() + 1e-9).floor() as usize;
    // One evaluator per thread; the alphas' poses collected in alpha order (deterministic).
    let poses: Vec<RestingPose> = (0..=count)
        .into_par_iter()
        .map_init(evaluator, |eval, k| {
            let mut out = Vec::new();
            resting_poses_at(eval, alpha + step * k as f64, &mut out);
            out
        })
        .flatten()
        .collect();
    let key = |p: &RestingPose| match choice {
        RestingChoice::Rearmost => -p.contact_x_m,
        RestingChoice::Foremost => p.contact_x_m,
    };
    let admissible: Vec<&RestingPose> = poses
        .iter()
        .filter(|p| p.score >= MIN_SCORE && allowed_supports.contains(&p.support))
        .collect();
    let low_enough = admissible.iter().any(|p| p.highest_m <= max_height_m);
    let best = admissible
        .into_iter()
        .filter(|p| !low_enough || p.highest_m <= max_height_m)
        .max_by(|a, b| key(a).total_cmp(&key(b)));
    if let Some(pose) = best {
        return Ok(*pose);
    }
    // Why: the scan again, counting (the error path only).
    let mut diagnosis = (0..=count)
        .into_par_iter()
        .map_init(evaluator, |eval, k| {
            let mut d = Diagnosis::default();
            resting_poses_diagnosed(eval, alpha + step * k as f64, &mut Vec::new(), Some(&mut d));
            d
        })
        .reduce(Diagnosis::default, Diagnosis::merge);
    diagnosis.low_score = poses.iter().filter(|p| p.score < MIN_SCORE).count();
    if let Some(best) = poses.iter().max_by(|a, b| a.score.total_cmp(&b.score)) {
        // Which body and which joint set its score.
        let mut eval = evaluator();
        if eval.heights(best.parameters).is_some() {
            let body = lowest_other_body(&eval);
            let robot = &model.robot;
            let joint = moving
                .iter()
                .copied()
                .min_by(|&a, &b| {
                    let m = |j: usize| {
                        let l = robot.joints()[j].limits;
                        (eval.q[j] - l.lower).min(l.upper - eval.q[j])
                    };
                    m(a).total_cmp(&m(b))
                })
                .unwrap_or(0);
            diagnosis.best = Some((best.clearance_m, body, best.margin_rad, joint));
        }
    }
    diagnosis.other_support = poses
        .iter()
        .filter(|p| p.score >= MIN_SCORE && !allowed_supports.contains(&p.support))
        .count();
    Err(Error::Solver {
        what: "a resting pose (toes and forearms on the floor, the trunk resting on it, every \
               joint within its limits)"
            .into(),
        message: format!(
            "none for alpha from {:.1} to {:.1} deg (theta3 {:.0}..{:.0}, theta4 {:.0}..{:.0} deg \
             scanned): {}",
            rad_to_deg(alpha),
            rad_to_deg(alpha + step * count as f64),
            ranges_deg[0].0,
            ranges_deg[0].1,
            ranges_deg[1].0,
            ranges_deg[1].1,
            diagnosis.text(model)
        ),
    })
}

#[cfg(test)]
mod tests;

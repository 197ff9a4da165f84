//! The arm constraints of the closed-chain phase solved numerically on the 3-D model, for arms
//! that are not built like the Nao's.
//!
//! Unknowns per arm: shoulder pitch, shoulder roll, elbow yaw, elbow roll. Residuals (6): the
//! elbow point minus its target (the planar position (x, z) at the lateral offset d_f / 2), and
//! the forearm direction (elbow to the next forearm frame, unit) minus +x. All three direction
//! components count, so a forearm along -x is not a solution.
//!
//! Damped least squares (Levenberg-Marquardt) with an analytic Jacobian, evaluated on the arm's
//! own kinematic chain only (the rest of the robot is placed once). Every start of a fixed set is
//! run: the centre of the limits, the straight elbow broken at the middle of either half of its
//! range, and the elbow yaw at four quarter turns. Revolute results are wrapped into (-pi, pi]
//! (or shifted by 2 pi where the limits prefer it); among the converged solutions the one with
//! the smallest joint-limit excess wins, then the one closest to the first start; it is then
//! refined. Deterministic: the result depends only on the input.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{IsometryMatrix3, Matrix4, SMatrix, SVector, Vector3, Vector4};

use super::crawl_model::{CrawlModel, wrap_angle};
use super::crawl_pose::{joint_against_limits, limit_excess};
use super::forward::{forward_kinematics, joint_motion};
use crate::model::{JointKind, RobotModel, Workspace};
use crate::{Error, Result};

/// Residual norm (m) below which the Levenberg-Marquardt iteration stops.
pub const ARM_TOLERANCE: f64 = 1e-10;

/// Residual norm below which a start counts as converged (a solution of the arm).
const CONVERGED: f64 = 1e-8;

/// Residual norm the chosen solution is refined to (or as close as the iteration gets).
const REFINED: f64 = 1e-14;

/// Limit excesses (rad) and start distances closer than this count as equal.
const TIE: f64 = 1e-9;

type Residual = SVector<f64, 6>;
type Jacobian = SMatrix<f64, 6, 4>;

/// A joint placed in the world: origin, unit axis, kind.
type PlacedJoint = (Vector3<f64>, Vector3<f64>, JointKind);

/// The joints from a fixed body down to a frame, top first, and the frame.
#[derive(Debug, Clone)]
struct ChainToFrame {
    joints: Vec<usize>,
    frame: usize,
}

/// One arm as a small kinematic chain: the body above it (placed once), the paths to the elbow
/// frame and (if any) to the next forearm frame, and the four unknown joints.
#[derive(Debug, Clone)]
struct ArmChain {
    top_placement: IsometryMatrix3<f64>,
    elbow: ChainToFrame,
    wrist: Option<ChainToFrame>,
    unknowns: [usize; 4],
}

/// Joints from the frame's body up to `top` (or the root), returned top first, and the body where
/// the walk stopped.
fn path_to_frame(robot: &RobotModel, frame: usize, top: usize) -> (usize, Vec<usize>) {
    let mut joints = Vec::new();
    let mut body = robot.frame(frame).body;
    while body != top {
        let Some(j) = robot.bodies()[body].parent_joint else {
            break;
        };
        joints.push(j);
        body = robot.joints()[j].parent_body;
    }
    joints.reverse();
    (body, joints)
}

/// Where the unknown joints sit in the world and where the frame is, for the joint values `q`.
struct ChainPlacement {
    /// The placement of the frame's body.
    body: IsometryMatrix3<f64>,
    frame: IsometryMatrix3<f64>,
    /// Per unknown: world origin and world axis of the joint, if it is on the path.
    joints: [Option<PlacedJoint>; 4],
}

impl ArmChain {
    fn new(
        robot: &RobotModel,
        ws: &Workspace,
        frames: &[usize],
        unknowns: [usize; 4],
    ) -> Option<Self> {
        let top = robot.joints()[unknowns[0]].parent_body;
        let &elbow_frame = frames.first()?;
        let (stop, elbow) = path_to_frame(robot, elbow_frame, top);
        let wrist = match frames.get(1) {
            Some(&w) => {
                let (wrist_stop, joints) = path_to_frame(robot, w, top);
                // Both paths must start from the same placed body.
                if wrist_stop != stop {
                    return None;
                }
                Some(ChainToFrame { joints, frame: w })
            }
            None => None,
        };
        Some(Self {
            top_placement: ws.body_placements[stop],
            elbow: ChainToFrame {
                joints: elbow,
                frame: elbow_frame,
            },
            wrist,
            unknowns,
        })
    }

    fn place(&self, robot: &RobotModel, path: &ChainToFrame, q: &[f64]) -> ChainPlacement {
        let mut placement = self.top_placement;
        let mut joints = [None; 4];
        for &j in &path.joints {
            let joint = &robot.joints()[j];
            let joint_to_world = placement * joint.origin;
            if let Some(k) = self.unknowns.iter().position(|&u| u == j) {
                joints[k] = Some((
                    joint_to_world.translation.vector,
                    joint_to_world.rotation * joint.axis.into_inner(),
                    joint.kind,
                ));
            }
            placement = joint_to_world * joint_motion(joint.kind, &joint.axis, q[j]);
        }
        ChainPlacement {
            body: placement,
            frame: placement * robot.frame(path.frame).placement,
            joints,
        }
    }

    /// Residual and its Jacobian with respect to the unknowns, for the joint values `q` (the
    /// unknowns already written into it).
    #[cfg(test)]
    fn evaluate(
        &self,
        robot: &RobotModel,
        target: &Vector3<f64>,
        q: &[f64],
    ) -> (Residual, Jacobian) {
        self.evaluate_along(robot, target, None, q)
    }

    /// [`ArmChain::evaluate`] with the elbow free to slide along the unit direction `free` (its
    /// position residual and Jacobian rows projected off it), when given.
    fn evaluate_along(
        &self,
        robot: &RobotModel,
        target: &Vector3<f64>,
        free: Option<&Vector3<f64>>,
        q: &[f64],
    ) -> (Residual, Jacobian) {
        let elbow = self.place(robot, &self.elbow, q);
        let e = elbow.frame.translation.vector;
        // Velocity of a world point `p` for a unit rate of the joint at (origin, axis, kind).
        let point_rate = |(origin, axis, kind): PlacedJoint, p: &Vector3<f64>| match kind {
            JointKind::Prismatic => axis,
            JointKind::Revolute | JointKind::Continuous => axis.cross(&(p - origin)),
        };
        let mut jacobian = Jacobian::zeros();
        let direction = match &self.wrist {
            Some(path) => {
                let wrist = if path.joints == self.elbow.joints {
                    // Both frames on the same body: only the frame offset differs.
                    ChainPlacement {
                        body: elbow.body,
                        frame: elbow.body * robot.frame(path.frame).placement,
                        joints: elbow.joints,
                    }
                } else {
                    self.place(robot, path, q)
                };
                let w = wrist.frame.translation.vector;
                let chord = w - e;
                let length = chord.norm().max(f64::MIN_POSITIVE);
                let d = chord / length;
                for k in 0..4 {
                    let de = elbow.joints[k].map_or(Vector3::zeros(), |jk| point_rate(jk, &e));
                    let dw = wrist.joints[k].map_or(Vector3::zeros(), |jk| point_rate(jk, &w));
                    let dc = dw - de;
                    let dd = (dc - d * d.dot(&dc)) / length;
                    jacobian.fixed_view_mut::<3, 1>(0, k).copy_from(&de);
                    jacobian.fixed_view_mut::<3, 1>(3, k).copy_from(&dd);
                }
                d
            }
            None => {
                let d = elbow.frame.rotation * Vector3::x();
                for k in 0..4 {
                    if let Some(jk) = elbow.joints[k] {
                        jacobian
                            .fixed_view_mut::<3, 1>(0, k)
                            .copy_from(&point_rate(jk, &e));
                        if jk.2 != JointKind::Prismatic {
                            jacobian
                                .fixed_view_mut::<3, 1>(3, k)
                                .copy_from(&jk.1.cross(&d));
                        }
                    }
                }
                d
            }
        };
        let mut p = e - target;
        if let Some(u) = free {
            p -= u * u.dot(&p);
            for k in 0..4 {
                let column: Vector3<f64> = jacobian.fixed_view::<3, 1>(0, k).into_owned();
                let projected = column - u * u.dot(&column);
                jacobian.fixed_view_mut::<3, 1>(0, k).copy_from(&projected);
            }
        }
        let r = direction - Vector3::x();
        (Residual::new(p.x, p.y, p.z, r.x, r.y, r.z), jacobian)
    }
}

/// Damped least squares from `x` until the residual norm is below `tolerance`, the step stops
/// helping, or `iterations` run out. Returns the final unknowns and residual norm.
fn levenberg_marquardt(
    robot: &RobotModel,
    chain: &ArmChain,
    target: &Vector3<f64>,
    q: &mut [f64],
    x: Vector4<f64>,
    tolerance: f64,
    iterations: usize,
) -> (Vector4<f64>, f64) {
    levenberg_marquardt_along(robot, chain, target, None, q, x, tolerance, iterations)
}

/// [`levenberg_marquardt`] on [`ArmChain::evaluate_along`]'s residual.
#[allow(clippy::too_many_arguments)]
fn levenberg_marquardt_along(
    robot: &RobotModel,
    chain: &ArmChain,
    target: &Vector3<f64>,
    free: Option<&Vector3<f64>>,
    q: &mut [f64],
    mut x: Vector4<f64>,
    tolerance: f64,
    iterations: usize,
) -> (Vector4<f64>, f64) {
    let ids = chain.unknowns;
    let set = |q: &mut [f64], x: &Vector4<f64>| {
        for (k, &j) in ids.iter().enumerate() {
            q[j] = x[k];
        }
    };
    set(q, &x);
    let (mut r, mut jac) = chain.evaluate_along(robot, target, free, q);
    let mut lambda = 1e-3;
    for _ in 0..iterations {
        if r.norm() < tolerance {
            break;
        }
        let jt = jac.transpose();
        let normal = jt * jac;
        let gradient = jt * r;
        let damped = normal
            + Matrix4::from_diagonal(&normal.diagonal()) * lambda
            + Matrix4::identity() * 1e-12;
        let Some(step) = damped.lu().solve(&(-gradient)) else {
            break;
        };
        let candidate = x + step;
        set(q, &candidate);
        let (rc, jc) = chain.evaluate_along(robot, target, free, q);
        if rc.norm() < r.norm() {
            x = candidate;
            r = rc;
            jac = jc;
            lambda = (lambda * 0.3).max(1e-12);
        } else {
            lambda *= 10.0;
            if lambda > 1e8 {
                break;
            }
        }
    }
    set(q, &x);
    (x, r.norm())
}

/// `value` of joint `j` wrapped into (-pi, pi] for rotations, then shifted by a full turn when
/// that brings it nearer the limits (limits wider than a half turn either way).
fn wrapped_joint_value(robot: &RobotModel, j: usize, value: f64) -> f64 {
    if robot.joints()[j].kind == JointKind::Prismatic {
        return value;
    }
    let mut best = wrap_angle(value);
    let mut best_excess = limit_excess(robot, j, best);
    for shifted in [best - TAU, best + TAU] {
        let excess = limit_excess(robot, j, shifted);
        if excess < best_excess - TIE {
            best = shifted;
            best_excess = excess;
        }
    }
    best
}

/// Squared distance of `x` from `guess`, rotations compared modulo a full turn.
fn distance_squared(
    robot: &RobotModel,
    ids: &[usize; 4],
    x: &Vector4<f64>,
    guess: &[f64; 4],
) -> f64 {
    (0..4)
        .map(|k| {
            let difference = x[k] - guess[k];
            let difference = if robot.joints()[ids[k]].kind == JointKind::Prismatic {
                difference
            } else {
                wrap_angle(difference)
            };
            difference * difference
        })
        .sum()
}

/// The fixed starts for one arm: the first is the starting guess (pitch from the planar chain,
/// the others at the centres of their limits clamped to +-2 rad).
fn starts(robot: &RobotModel, ids: &[usize; 4], pitch_guess: f64) -> Vec<[f64; 4]> {
    let range = |j: usize| {
        let l = robot.joints()[j].limits;
        (l.lower.max(-2.0), l.upper.min(2.0))
    };
    let mid = |j: usize| {
        let (lower, upper) = range(j);
        0.5 * (lower + upper)
    };
    let (elbow_lower, elbow_upper) = range(ids[3]);
    let quarter = 0.25 * (elbow_upper - elbow_lower);
    let elbows = [mid(ids[3]), mid(ids[3]) - quarter, mid(ids[3]) + quarter];
    let yaw = mid(ids[2]);
    let yaws = [yaw, yaw + FRAC_PI_2, yaw - FRAC_PI_2, yaw + PI];
    let rolls = [mid(ids[1]), 0.0];
    let mut out = Vec::with_capacity(elbows.len() * yaws.len() * rolls.len());
    for &elbow in &elbows {
        for &yaw in &yaws {
            for &roll in &rolls {
                out.push([pitch_guess, roll, yaw, elbow]);
            }
        }
    }
    out
}

/// One arm's starts run: the chosen solution among those that converged (wrapped), and the
/// closest start (residual norm and unknowns, unwrapped) for the failure report.
struct SideSolve {
    chosen: Option<Vector4<f64>>,
    closest: (f64, Vector4<f64>),
}

/// Runs every start of `all_starts` and keeps, among those whose residual falls below `accept`,
/// the one with the smallest joint-limit excess, then the one closest to the first start.
#[allow(clippy::too_many_arguments)]
fn solve_side(
    robot: &RobotModel,
    chain: &ArmChain,
    target: &Vector3<f64>,
    free: Option<&Vector3<f64>>,
    all_starts: &[[f64; 4]],
    accept: f64,
    q: &mut [f64],
) -> SideSolve {
    let ids = chain.unknowns;
    let guess = all_starts[0];
    // (limit excess, squared distance from the guess, unknowns)
    let mut best: Option<(f64, f64, Vector4<f64>)> = None;
    let mut closest = (f64::INFINITY, Vector4::from(guess));
    for start in all_starts {
        let (x, norm) = levenberg_marquardt_along(
            robot,
            chain,
            target,
            free,
            q,
            Vector4::from(*start),
            ARM_TOLERANCE,
            100,
        );
        if norm < closest.0 {
            closest = (norm, x);
        }
        if norm >= accept {
            continue;
        }
        let x = Vector4::from_fn(|k, _| wrapped_joint_value(robot, ids[k], x[k]));
        let excess: f64 = (0..4).map(|k| limit_excess(robot, ids[k], x[k])).sum();
        let distance = distance_squared(robot, &ids, &x, &guess);
        let better = best
            .as_ref()
            .is_none_or(|&(e, d, _)| excess < e - TIE || (excess <= e + TIE && distance < d - TIE));
        if better {
            best = Some((excess, distance, x));
        }
    }
    SideSolve {
        chosen: best.map(|(_, _, x)| x),
        closest,
    }
}

/// Residual norm a side's solve must reach: [`CONVERGED`] for the left arm, whose geometry the
/// planar chain is; the right arm may miss by what its joints and forearm frames are off the
/// left's mirror image in the zero pose (twice: its shoulder and its own points).
fn accepted_residual(model: &CrawlModel, side: usize) -> f64 {
    if side == 0 {
        CONVERGED
    } else {
        CONVERGED + 2.0 * model.geometry.arm_mirror_gap
    }
}

/// The arm's world target of `side`: the elbows' planar position `elbow` (world x, z) at the
/// forearm spacing's lateral place.
fn elbow_target(model: &CrawlModel, side: usize, elbow: [f64; 2]) -> Vector3<f64> {
    let half = model.geometry.shoulder_half_spacing + model.geometry.lateral_offset;
    Vector3::new(elbow[0], if side == 0 { half } else { -half }, elbow[1])
}

/// The unknowns of `side`'s arm: shoulder pitch, shoulder roll, elbow yaw, elbow roll.
fn arm_unknowns(model: &CrawlModel, side: usize) -> [usize; 4] {
    let [roll, yaw, elbow_roll] = model.joints.arm[side];
    [model.joints.planar[3][side], roll, yaw, elbow_roll]
}

const SIDE_NAMES: [&str; 2] = ["left", "right"];

/// The [`Error::ArmUnreachable`] of an arm none of whose starts converged: the closest start's
/// elbow gap (by component) and forearm direction error, and its joints against their limits.
#[allow(clippy::too_many_arguments)]
fn unreachable_arm(
    model: &CrawlModel,
    chain: &ArmChain,
    side: usize,
    target: &Vector3<f64>,
    free: Option<&Vector3<f64>>,
    closest: (f64, Vector4<f64>),
    accept: f64,
    q: &mut [f64],
) -> Error {
    let robot = &model.robot;
    let ids = chain.unknowns;
    for (k, &j) in ids.iter().enumerate() {
        q[j] = closest.1[k];
    }
    let (r, _) = chain.evaluate_along(robot, target, free, q);
    let gap = Vector3::new(r[0], r[1], r[2]);
    let direction = Vector3::new(r[3], r[4], r[5]) + Vector3::x();
    let off_axis = direction.x.clamp(-1.0, 1.0).acos().to_degrees();
    let joints: Vec<String> = (0..4)
        .map(|k| {
            let j = ids[k];
            let value = wrapped_joint_value(robot, j, closest.1[k]);
            let beyond = if limit_excess(robot, j, value) > 0.0 {
                ", beyond"
            } else {
                ""
            };
            joint_against_limits(robot, j, value, beyond)
        })
        .collect();
    let elbow_name = &robot.frame(chain.elbow.frame).name;
    let place = match free {
        None => format!(
            "its elbow point {elbow_name} at ({:.4}, {:.4}, {:.4}) m",
            target.x, target.y, target.z
        ),
        Some(u) => format!(
            "its elbow point {elbow_name} anywhere on the humerus line through ({:.4}, {:.4}, \
             {:.4}) m at {:.1} deg to the floor",
            target.x,
            target.y,
            target.z,
            u.z.atan2(u.x).to_degrees()
        ),
    };
    Error::ArmUnreachable {
        side: SIDE_NAMES[side],
        reason: format!(
            "no configuration of its shoulder pitch, shoulder roll, elbow yaw and elbow roll puts \
             {place} (the forearm spacing's lateral place) with the forearm along +x: the closest (joint limits not enforced, residual {:.3e}, {:.1e} \
             needed) leaves the elbow {:.1} mm away (x {:+.1}, y {:+.1}, z {:+.1} mm) with the \
             forearm {:.2} deg off +x; there {}",
            closest.0,
            accept,
            gap.norm() * 1e3,
            gap.x * 1e3,
            gap.y * 1e3,
            gap.z * 1e3,
            off_axis,
            joints.join(", ")
        ),
    }
}

/// Solves both arms in place in `q` (the shoulder pitch included), with the elbows' planar
/// position `elbow` (world x, z). Err([`Error::ArmUnreachable`]) when no start converges, naming
/// the constraint the closest start misses and its joints.
pub fn numerical_arms(
    model: &CrawlModel,
    ws: &mut Workspace,
    base: &IsometryMatrix3<f64>,
    elbow: [f64; 2],
    q: &mut [f64],
) -> Result<()> {
    let robot = &model.robot;
    // Places the bodies above the arms (they do not depend on the arm joints).
    forward_kinematics(robot, ws, base, q);
    for (side, &side_name) in SIDE_NAMES.iter().enumerate() {
        let target = elbow_target(model, side, elbow);
        let ids = arm_unknowns(model, side);
        let Some(chain) = ArmChain::new(robot, ws, &model.frames.forearms[side], ids) else {
            return Err(Error::ArmUnreachable {
                side: side_name,
                reason: format!(
                    "its forearm frames do not hang from the same body below {}",
                    robot.joints()[ids[0]].name
                ),
            });
        };
        let all_starts = starts(robot, &ids, q[ids[0]]);
        let accept = accepted_residual(model, side);
        let solved = solve_side(robot, &chain, &target, None, &all_starts, accept, q);
        let Some(x) = solved.chosen else {
            return Err(unreachable_arm(
                model,
                &chain,
                side,
                &target,
                None,
                solved.closest,
                accept,
                q,
            ));
        };
        let (x, _) = levenberg_marquardt(robot, &chain, &target, q, x, REFINED, 20);
        for (k, &j) in ids.iter().enumerate() {
            q[j] = wrapped_joint_value(robot, j, x[k]);
        }
    }
    Ok(())
}

/// How far the left arm's elbow lies beyond the planar elbow `elbow` (world x, z) along the
/// planar humerus line from `shoulder` (world x, z) when it lays its forearm flat along +x at the
/// forearm spacing with the elbow free to slide along that line: the arm's own projected humerus
/// length at this trunk pose minus the chain's (m). The arm's pitch axis may be tilted, its roll
/// axis offset from the pitch axis and its elbow point off the elbow yaw axis, so that length is
/// not a constant of the robot. `warm`: the unknowns to start from (then that start alone, all
/// starts when it does not converge), set to the solution. Err([`Error::ArmUnreachable`]) when
/// no start converges.
pub(crate) fn humerus_mismatch(
    model: &CrawlModel,
    ws: &mut Workspace,
    base: &IsometryMatrix3<f64>,
    shoulder: [f64; 2],
    elbow: [f64; 2],
    q: &mut [f64],
    warm: &mut Option<Vector4<f64>>,
) -> Result<f64> {
    let robot = &model.robot;
    forward_kinematics(robot, ws, base, q);
    let side = 0;
    let target = elbow_target(model, side, elbow);
    let along = Vector3::new(elbow[0] - shoulder[0], 0.0, elbow[1] - shoulder[1]);
    let length = along.norm();
    if length.is_nan() || length <= 0.0 {
        return Err(Error::ArmUnreachable {
            side: SIDE_NAMES[side],
            reason: format!("the planar humerus has no length ({length} m)"),
        });
    }
    let u = along / length;
    let ids = arm_unknowns(model, side);
    let Some(chain) = ArmChain::new(robot, ws, &model.frames.forearms[side], ids) else {
        return Err(Error::ArmUnreachable {
            side: SIDE_NAMES[side],
            reason: format!(
                "its forearm frames do not hang from the same body below {}",
                robot.joints()[ids[0]].name
            ),
        });
    };
    let mut solved = None;
    if let Some(x) = *warm {
        let (x, norm) =
            levenberg_marquardt_along(robot, &chain, &target, Some(&u), q, x, ARM_TOLERANCE, 100);
        if norm < CONVERGED {
            solved = Some(x);
        }
    }
    let x = match solved {
        Some(x) => x,
        None => {
            let all_starts = starts(robot, &ids, q[ids[0]]);
            let side_solve =
                solve_side(robot, &chain, &target, Some(&u), &all_starts, CONVERGED, q);
            match side_solve.chosen {
                Some(x) => x,
                None => {
                    return Err(unreachable_arm(
                        model,
                        &chain,
                        side,
                        &target,
                        Some(&u),
                        side_solve.closest,
                        CONVERGED,
                        q,
                    ));
                }
            }
        }
    };
    let x = Vector4::from_fn(|k, _| wrapped_joint_value(robot, ids[k], x[k]));
    for (k, &j) in ids.iter().enumerate() {
        q[j] = x[k];
    }
    *warm = Some(x);
    let e = chain.place(robot, &chain.elbow, q).frame.translation.vector;
    Ok(u.dot(&(e - target)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::crawl_model::ElbowDistance;
    use crate::kinematics::profile::RobotProfile;

    /// The analytic Jacobian against central differences of the residual, on the Nao with the
    /// numerical arm, at a few joint values away from any singularity.
    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        let text = crate::kinematics::profile::NAO_PROFILE
            .replace("method = \"nao\"", "method = \"numerical\"");
        let profile = RobotProfile::from_toml_str(&text, "nao numerical").expect("profile");
        let (model, _) = CrawlModel::new(crate::model::nao(), profile, ElbowDistance::Given(0.3))
            .expect("model");
        let robot = &model.robot;
        let mut ws = model.workspace();
        let base = IsometryMatrix3::translation(0.1, -0.02, 0.2);
        let mut q = model.template.clone();
        forward_kinematics(robot, &mut ws, &base, &q);
        let target = Vector3::new(0.3, 0.1, 0.05);
        for side in 0..2 {
            let [roll, yaw, elbow_roll] = model.joints.arm[side];
            let ids = [model.joints.planar[3][side], roll, yaw, elbow_roll];
            let chain =
                ArmChain::new(robot, &ws, &model.frames.forearms[side], ids).expect("chain");
            for x in [[0.3, 0.2, -0.7, -0.9], [-1.1, -0.1, 1.2, -0.4]] {
                for (k, &j) in ids.iter().enumerate() {
                    q[j] = x[k];
                }
                let (_, jacobian) = chain.evaluate(robot, &target, &q);
                let h = 1e-6;
                for k in 0..4 {
                    q[ids[k]] = x[k] + h;
                    let (plus, _) = chain.evaluate(robot, &target, &q);
                    q[ids[k]] = x[k] - h;
                    let (minus, _) = chain.evaluate(robot, &target, &q);
                    q[ids[k]] = x[k];
                    let numerical = (plus - minus) / (2.0 * h);
                    let error = (numerical - jacobian.column(k)).amax();
                    assert!(error < 1e-8, "side {side}, column {k}: error {error:e}");
                }
            }
        }
    }

    #[test]
    fn wrapping_prefers_the_value_inside_the_limits() {
        let robot = crate::model::nao();
        let j = robot.joint_id("LElbowYaw").expect("joint");
        let value = wrapped_joint_value(&robot, j, -22_451.39);
        assert!(value > -PI && value <= PI, "{value}");
        assert!((value - wrap_angle(-22_451.39)).abs() < 1e-12);
    }
}

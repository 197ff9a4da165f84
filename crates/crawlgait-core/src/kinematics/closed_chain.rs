//! The closed-chain configuration of the projected profile (seed section 4.2.2, eqs 4.8-4.20).
//!
//! Toes and elbows rest on the floor. The sagittal projection is a five-link planar chain from the
//! toe (the origin, on the floor) to the elbow: toe->ankle (foot, `l1`), ankle->knee (tibia, `l2`),
//! knee->hip (thigh, `l3`), hip->shoulder (trunk, `l4`), shoulder->elbow (projected humerus,
//! `l5`). `theta1` is the foot link's angle to the ground, `theta2..theta5` the relative angles at
//! ankle, knee, hip and shoulder, all counter-clockwise in the `x`-`z` plane (`x` forward, `z` up);
//! `alpha = theta1 + .. + theta5` (4.10) is the humerus angle to the ground.
//!
//! The seed neglects the elbow's thickness (the elbow point on the floor). Here the elbow end point
//! is `(d_e, h_e)`, `h_e >= 0` the elbow axis height (the forearm radius; the seed's `h_e = 0`), so
//! (4.11)-(4.12) read
//!
//! ```text
//! sum_{i<=4} l_i cos(theta_1 + .. + theta_i) = d_e - l5 cos(alpha)        (4.11)
//! sum_{i<=4} l_i sin(theta_1 + .. + theta_i) = h_e - l5 sin(alpha)        (4.12)
//! ```
//!
//! Their right side is the shoulder `T`. With `theta3`, `theta4`, `alpha` prescribed, the rigid
//! ankle->shoulder sub-chain has, in the tibia's frame, the vector `(K1, -K2)` of (4.14)-(4.15),
//! length `K`. Squaring and adding gives (4.13), `a cos(theta2) + b sin(theta2) = c` with
//! `a = 2 l1 K1`, `b = 2 l1 K2`, `c = |T|^2 - l1^2 - K^2`, solved as
//! `theta2 = atan2(b, a) ± acos(c / sqrt(a^2 + b^2))`: two roots when `|l1 - K| < |T| < l1 + K`,
//! one on the boundary, none outside. `theta1` follows from (4.16)-(4.20) with `atan2` (the common
//! positive denominator `K3^2 + K4^2` of (4.17)-(4.18) cancels), `theta5` from (4.10).

use rayon::prelude::*;

use super::open_chain::wrap_angle;
use crate::error::ensure_finite;
use crate::{Error, Result};

/// Relative tolerance (times `l1 + K`) by which the shoulder may lie outside the reach interval
/// and still be treated as on its boundary.
const REACH_TOLERANCE: f64 = 1e-13;

/// Samples per reach interval in [`elbow_distance_interval`]'s scan.
const INTERVAL_SCAN_SAMPLES: usize = 256;

/// Samples of `d_e` over the common reach range in [`common_elbow_distance_interval`]'s scan.
pub const COMMON_SCAN_SAMPLES: usize = 32;

/// Binding poses below which [`common_elbow_distance_interval`] stops narrowing them down.
const BINDING_POSES: usize = 16;

/// Sub-scan intervals per narrowing round in [`common_elbow_distance_interval`].
const BINDING_SUB_SAMPLES: usize = 16;

/// Narrowing rounds at most in [`common_elbow_distance_interval`].
const BINDING_ROUNDS: usize = 4;

/// Width in metres at which [`elbow_distance_interval`]'s bisection stops.
const INTERVAL_BISECTION_WIDTH: f64 = 1e-12;

/// Names of the six points of a [`ClosedChainPose`], in order.
pub const CLOSED_CHAIN_POINT_NAMES: [&str; 6] =
    ["toe", "ankle", "knee", "hip", "shoulder", "elbow"];

/// The sagittally projected closed chain, toe at the origin, elbow at `(d_e, h_e)` (seed Figure 16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedChain {
    /// `[foot, tibia, thigh, hip->shoulder, projected humerus]` lengths `l1..l5`, metres.
    pub lengths: [f64; 5],
    /// `d_e`: horizontal toe-to-elbow distance, metres.
    pub elbow_distance: f64,
    /// `h_e`: height of the elbow end point above the floor, metres (the seed's 0).
    pub elbow_height: f64,
}

/// One solution of the closed chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedChainPose {
    /// `theta1..theta5`, radians: `theta1`, `theta2` and `theta5` in `(-pi, pi]`, `theta3` and
    /// `theta4` as prescribed.
    pub theta: [f64; 5],
    /// Toe, ankle, knee, hip, shoulder, elbow `[x, z]` in metres (forward kinematics of `theta`).
    pub points: [[f64; 2]; 6],
}

impl ClosedChainPose {
    /// The lowest of ankle, knee, hip and shoulder: `(name, height in metres)`.
    pub fn lowest_joint(&self) -> (&'static str, f64) {
        (1..=4)
            .map(|i| (CLOSED_CHAIN_POINT_NAMES[i], self.points[i][1]))
            .fold(("ankle", f64::INFINITY), |low, joint| {
                if joint.1 < low.1 { joint } else { low }
            })
    }

    /// Whether ankle, knee, hip and shoulder are all strictly above the floor `z = 0`. (The links
    /// are straight segments between the points, so then the whole body between toe and elbow is
    /// above the floor too.)
    pub fn is_above_floor(&self) -> bool {
        self.lowest_joint().1 > 0.0
    }
}

impl ClosedChain {
    /// A closed chain; lengths finite and `> 0`, `elbow_distance` finite and `> 0`,
    /// `elbow_height` finite and `>= 0` (metres).
    pub fn new(lengths: [f64; 5], elbow_distance: f64, elbow_height: f64) -> Result<Self> {
        validate_lengths(lengths)?;
        ensure_finite("closed chain elbow_distance", elbow_distance)?;
        if elbow_distance <= 0.0 {
            return Err(Error::invalid_parameter(
                "closed chain elbow_distance",
                elbow_distance,
                "the toe-to-elbow distance must be positive",
            ));
        }
        ensure_finite("closed chain elbow_height", elbow_height)?;
        if elbow_height < 0.0 {
            return Err(Error::invalid_parameter(
                "closed chain elbow_height",
                elbow_height,
                "the elbow axis cannot be below the floor",
            ));
        }
        Ok(Self {
            lengths,
            elbow_distance,
            elbow_height,
        })
    }

    /// Forward kinematics (4.8)-(4.9) from the toe at the origin: the six points toe..elbow.
    pub fn forward(&self, theta: [f64; 5]) -> [[f64; 2]; 6] {
        let mut points = [[0.0; 2]; 6];
        let mut angle = 0.0;
        for i in 0..5 {
            angle += theta[i];
            points[i + 1] = [
                points[i][0] + self.lengths[i] * angle.cos(),
                points[i][1] + self.lengths[i] * angle.sin(),
            ];
        }
        points
    }

    /// The shoulder position `T` the first four links must reach for humerus angle `alpha`: the
    /// right sides of (4.11)-(4.12), metres.
    pub fn shoulder_target(&self, alpha: f64) -> [f64; 2] {
        let l5 = self.lengths[4];
        [
            self.elbow_distance - l5 * alpha.cos(),
            self.elbow_height - l5 * alpha.sin(),
        ]
    }

    /// Distance in metres between the forward-kinematics end point of `pose.theta` and the elbow
    /// point `(d_e, h_e)`.
    pub fn closure_error(&self, pose: &ClosedChainPose) -> f64 {
        let end = self.forward(pose.theta)[5];
        (end[0] - self.elbow_distance).hypot(end[1] - self.elbow_height)
    }

    /// All roots (0, 1 or 2) of (4.11)-(4.12) for prescribed `theta3`, `theta4`, `alpha`
    /// (radians), the one with the higher ankle first. No root (empty) when the shoulder is out of
    /// the reach `[|l1 - K|, l1 + K]`; the floor is not checked here.
    ///
    /// Errors: [`Error::NonFinite`] for a non-finite angle; [`Error::InvalidParameter`] when the
    /// ankle->shoulder sub-chain folds back onto the ankle (`K = 0`, `theta2` undetermined).
    pub fn solve_all(&self, theta3: f64, theta4: f64, alpha: f64) -> Result<Vec<ClosedChainPose>> {
        Ok(self.solve_roots(theta3, theta4, alpha)?.poses().to_vec())
    }

    /// Whether [`ClosedChain::solve`] succeeds, without building its answer or error.
    pub fn solves(&self, theta3: f64, theta4: f64, alpha: f64) -> bool {
        self.solve_roots(theta3, theta4, alpha)
            .is_ok_and(|roots| roots.poses().iter().any(ClosedChainPose::is_above_floor))
    }

    /// [`ClosedChain::solve`]'s pose, `None` where it errs, without building the error (for
    /// scans over many poses, where a failure is an answer, not a problem to report).
    pub fn try_solve(&self, theta3: f64, theta4: f64, alpha: f64) -> Option<ClosedChainPose> {
        let roots = self.solve_roots(theta3, theta4, alpha).ok()?;
        roots.poses().iter().find(|p| p.is_above_floor()).copied()
    }

    /// The root that keeps ankle, knee, hip and shoulder strictly above the floor (`z > 0`). If
    /// both roots do, the one whose ankle is higher (for the same toe, the larger `sin(theta1)`;
    /// with the Nao's proportions this is the root with `theta1` in `(0, pi)` and the knee bent
    /// forward, `theta2 < 0`, the posture of the seed's Figure 17).
    ///
    /// Errors: [`Error::NonFinite`]; [`Error::Unreachable`] with the toe->shoulder distance and
    /// the reach interval `[|l1 - K|, l1 + K]` when the chain cannot close;
    /// [`Error::BelowFloor`] naming the lowest joint (and its height) of the better root when every
    /// root puts a joint at or below the floor.
    pub fn solve(&self, theta3: f64, theta4: f64, alpha: f64) -> Result<ClosedChainPose> {
        let roots = self.solve_roots(theta3, theta4, alpha)?;
        if roots.count == 0 {
            return Err(Error::Unreachable {
                what: format!(
                    "closed chain toe->shoulder (d_e {} m, h_e {} m, theta3 {theta3} rad, \
                     theta4 {theta4} rad, alpha {alpha} rad)",
                    self.elbow_distance, self.elbow_height
                ),
                distance: roots.distance,
                reach_min: roots.reach_min,
                reach_max: roots.reach_max,
            });
        }
        // Sorted by ankle height, so the first root above the floor is the preferred one.
        if let Some(pose) = roots.poses().iter().find(|p| p.is_above_floor()) {
            return Ok(*pose);
        }
        let (joint, height) = roots
            .poses()
            .iter()
            .map(ClosedChainPose::lowest_joint)
            .fold(("ankle", f64::NEG_INFINITY), |best, low| {
                if low.1 > best.1 { low } else { best }
            });
        Err(Error::BelowFloor {
            what: format!(
                "closed chain (d_e {} m, h_e {} m, theta3 {theta3} rad, theta4 {theta4} rad, \
                 alpha {alpha} rad)",
                self.elbow_distance, self.elbow_height
            ),
            joint: joint.to_string(),
            height,
            floor: 0.0,
        })
    }

    fn solve_roots(&self, theta3: f64, theta4: f64, alpha: f64) -> Result<Roots> {
        ensure_finite("closed chain theta3", theta3)?;
        ensure_finite("closed chain theta4", theta4)?;
        ensure_finite("closed chain alpha", alpha)?;
        let l1 = self.lengths[0];
        let (k1, k2) = sub_chain_vector(self.lengths, theta3, theta4); // (4.14)-(4.15)
        let k = k1.hypot(k2);
        let [tx, ty] = self.shoulder_target(alpha);
        let distance = tx.hypot(ty);
        let (reach_min, reach_max) = ((l1 - k).abs(), l1 + k);
        let scale = reach_max;
        if k <= 1e-12 * scale {
            return Err(Error::invalid_parameter(
                "closed chain theta3, theta4",
                format!("{theta3}, {theta4}"),
                "the ankle->shoulder sub-chain folds back onto the ankle (K = 0): theta2 is undetermined",
            ));
        }
        let unset = ClosedChainPose {
            theta: [0.0; 5],
            points: [[0.0; 2]; 6],
        };
        let mut roots = Roots {
            roots: [unset; 2],
            count: 0,
            distance,
            reach_min,
            reach_max,
        };
        let slack = REACH_TOLERANCE * scale;
        if !(distance >= reach_min - slack && distance <= reach_max + slack) {
            return Ok(roots);
        }
        // (4.13): a cos(theta2) + b sin(theta2) = c.
        let a = 2.0 * l1 * k1;
        let b = 2.0 * l1 * k2;
        let c = tx * tx + ty * ty - l1 * l1 - k1 * k1 - k2 * k2;
        let ratio = c / a.hypot(b);
        let phase = b.atan2(a);
        let spread = ratio.clamp(-1.0, 1.0).acos();
        let theta2_roots: &[f64] = if ratio.abs() >= 1.0 {
            &[phase + spread]
        } else {
            &[phase + spread, phase - spread]
        };
        for &theta2 in theta2_roots {
            let theta2 = wrap_angle(theta2);
            let (s2, c2) = theta2.sin_cos();
            let k3 = l1 + k1 * c2 + k2 * s2; // (4.19)
            let k4 = k2 * c2 - k1 * s2; // (4.20)
            // (4.16)-(4.18) with the positive denominator K3^2 + K4^2 cancelled.
            let theta1 = (k4 * tx + k3 * ty).atan2(k3 * tx - k4 * ty);
            let theta5 = wrap_angle(alpha - theta1 - theta2 - theta3 - theta4); // (4.10)
            let theta = [theta1, theta2, theta3, theta4, theta5];
            roots.roots[roots.count] = ClosedChainPose {
                theta,
                points: self.forward(theta),
            };
            roots.count += 1;
        }
        roots
            .poses_mut()
            .sort_by(|p, q| q.points[1][1].total_cmp(&p.points[1][1]));
        Ok(roots)
    }
}

struct Roots {
    /// The first `count` entries are the roots.
    roots: [ClosedChainPose; 2],
    count: usize,
    distance: f64,
    reach_min: f64,
    reach_max: f64,
}

impl Roots {
    fn poses(&self) -> &[ClosedChainPose] {
        &self.roots[..self.count]
    }

    fn poses_mut(&mut self) -> &mut [ClosedChainPose] {
        &mut self.roots[..self.count]
    }
}

/// `(K1, K2)` of (4.14)-(4.15): the ankle->shoulder vector of the rigid tibia-thigh-trunk
/// sub-chain in the tibia's frame is `(K1, -K2)`, its length `K = hypot(K1, K2)`.
pub fn sub_chain_vector(lengths: [f64; 5], theta3: f64, theta4: f64) -> (f64, f64) {
    let [_, l2, l3, l4, _] = lengths;
    (
        l2 + l3 * theta3.cos() + l4 * (theta3 + theta4).cos(),
        -l3 * theta3.sin() - l4 * (theta3 + theta4).sin(),
    )
}

/// The interval `[min, max]` of `d_e` (metres) for which [`ClosedChain::solve`] succeeds (chain
/// closes and body above the floor) for this pose, or `None` if there is none or an input is
/// invalid (non-finite, non-positive length, negative `elbow_height`).
///
/// Method: the reach condition `|l1 - K| <= |T| <= l1 + K` with
/// `T = (d_e - l5 cos(alpha), h_e - l5 sin(alpha))` is solved analytically for `d_e`: one or two
/// intervals (the shoulder in front of or behind the toe), clipped to `d_e > 0`. Within each, the
/// above-floor condition (of the root `solve` picks) is refined numerically: 256 evenly spaced
/// samples of `d_e`, then bisection to 1e-12 m of every switch between success and failure, the
/// returned ends always being values at which `solve` succeeds. If the success set has several
/// pieces (not seen over the Table 1 range with the Nao's lengths), the longest is returned; a
/// piece narrower than the sample spacing (interval / 256) can be missed.
pub fn elbow_distance_interval(
    lengths: [f64; 5],
    elbow_height: f64,
    theta3: f64,
    theta4: f64,
    alpha: f64,
) -> Option<(f64, f64)> {
    elbow_distance_pieces(lengths, elbow_height, theta3, theta4, alpha)
        .into_iter()
        .max_by(|p, q| (p.1 - p.0).total_cmp(&(q.1 - q.0)))
}

/// The intersection over many `(theta3, theta4, alpha)` poses (radians) of
/// [`elbow_distance_interval`]: the `d_e` range for which every pose can be solved above the
/// floor, or `None` if it is empty, a pose has no interval, or `poses` is empty. Poses are
/// evaluated in parallel; the result does not depend on their order.
///
/// Method (fast enough to run at every start over the 9,975-pose Table 1 grid): the analytic
/// reach hulls of the poses are intersected, that range is scanned at
/// [`COMMON_SCAN_SAMPLES`] values of `d_e` with "every pose solves", and each end of the longest
/// run of successes that is not the range's own end is refined with [`elbow_distance_interval`]
/// of only the poses that fail at the neighbouring failed sample (the poses that bind there). With
/// one-piece success sets (checked for the Nao over Table 1) this equals the intersection of the
/// per-pose intervals exactly; a common interval narrower than the sample spacing can be missed.
pub fn common_elbow_distance_interval(
    lengths: [f64; 5],
    elbow_height: f64,
    poses: impl Iterator<Item = (f64, f64, f64)>,
) -> Option<(f64, f64)> {
    let poses: Vec<_> = poses.collect();
    if poses.is_empty() {
        return None;
    }
    let (low, high) = common_reach_hull(lengths, elbow_height, &poses)?;
    let sample = scan_sample(low, high, COMMON_SCAN_SAMPLES);
    let flags: Vec<bool> = (0..=COMMON_SCAN_SAMPLES)
        .map(|i| all_solve(lengths, elbow_height, &poses, sample(i)))
        .collect();
    // The longest run of successes (first of equal length).
    let best =
        success_runs(&flags)
            .into_iter()
            .fold(None::<(usize, usize)>, |best, (start, end)| {
                if best.is_none_or(|(s, e)| end - start > e - s) {
                    Some((start, end))
                } else {
                    best
                }
            });
    let (start, end) = best?;
    let binding_end = |bad: f64, good: f64, pick_low: bool| -> Option<f64> {
        let failing = fails_at(lengths, elbow_height, bad, &poses);
        binding_end(lengths, elbow_height, failing, bad, good, pick_low)
    };
    let common_low = if start == 0 {
        low
    } else {
        binding_end(sample(start - 1), sample(start), true)?
    };
    let common_high = if end == COMMON_SCAN_SAMPLES {
        high
    } else {
        binding_end(sample(end + 1), sample(end), false)?
    };
    (common_low <= common_high).then_some((common_low, common_high))
}

/// [`common_elbow_distance_interval`] of `poses`, found from the own intervals of a few
/// `candidates` (poses expected to bind, such as the grid's corners) instead of a scan of the
/// whole range: their intersection `[a, b]` is checked with every pose solved at its middle and
/// ends, and an end at which some poses fail is refined from the failing poses as the full scan
/// refines it. With one-piece success sets (the full scan's assumption too) this is the
/// intersection of the per-pose intervals, the full scan's value to the bit; if the middle of
/// `[a, b]` does not solve every pose, the full scan runs.
pub fn common_elbow_distance_interval_from(
    lengths: [f64; 5],
    elbow_height: f64,
    poses: &[(f64, f64, f64)],
    candidates: &[(f64, f64, f64)],
) -> Option<(f64, f64)> {
    let full = || common_elbow_distance_interval(lengths, elbow_height, poses.iter().copied());
    if poses.is_empty() || candidates.is_empty() {
        return full();
    }
    let (low, high) = common_reach_hull(lengths, elbow_height, poses)?;
    let own: Option<Vec<(f64, f64)>> = candidates
        .par_iter()
        .map(|&(t3, t4, a)| elbow_distance_interval(lengths, elbow_height, t3, t4, a))
        .collect();
    let Some((a, b)) = own.map(|own| {
        own.into_iter()
            .fold((low, high), |acc, iv| (acc.0.max(iv.0), acc.1.min(iv.1)))
    }) else {
        return full();
    };
    let middle = 0.5 * (a + b);
    if a > b || !all_solve(lengths, elbow_height, poses, middle) {
        return full();
    }
    // A candidate end inside the hull fails that candidate at the hull's end (one piece), so the
    // hull's end is checked only when the candidates reach it.
    let end = |candidate_end: f64, range_end: f64, pick_low: bool| -> Option<f64> {
        if candidate_end.to_bits() == range_end.to_bits()
            && all_solve(lengths, elbow_height, poses, range_end)
        {
            return Some(range_end);
        }
        let failing = fails_at(lengths, elbow_height, candidate_end, poses);
        if failing.is_empty() {
            return Some(candidate_end);
        }
        binding_end(
            lengths,
            elbow_height,
            failing,
            candidate_end,
            middle,
            pick_low,
        )
    };
    let common = (end(a, low, true)?, end(b, high, false)?);
    (common.0 <= common.1).then_some(common)
}

/// The intersection of the poses' reach hulls, or `None` when it is empty or a pose has none.
fn common_reach_hull(
    lengths: [f64; 5],
    elbow_height: f64,
    poses: &[(f64, f64, f64)],
) -> Option<(f64, f64)> {
    let hulls: Option<Vec<(f64, f64)>> = poses
        .par_iter()
        .map(|&(t3, t4, a)| reach_hull(lengths, elbow_height, t3, t4, a))
        .collect();
    let (low, high) = hulls?
        .into_iter()
        .fold((f64::NEG_INFINITY, f64::INFINITY), |acc, iv| {
            (acc.0.max(iv.0), acc.1.min(iv.1))
        });
    (low <= high).then_some((low, high))
}

/// Whether every pose of `poses` solves (above the floor) at elbow distance `d_e`.
fn all_solve(lengths: [f64; 5], elbow_height: f64, poses: &[(f64, f64, f64)], d_e: f64) -> bool {
    ClosedChain::new(lengths, d_e, elbow_height)
        .is_ok_and(|chain| poses.par_iter().all(|&(t3, t4, a)| chain.solves(t3, t4, a)))
}

/// The poses of `poses` that do not solve (above the floor) at elbow distance `d_e`.
fn fails_at(
    lengths: [f64; 5],
    elbow_height: f64,
    d_e: f64,
    poses: &[(f64, f64, f64)],
) -> Vec<(f64, f64, f64)> {
    let chain = ClosedChain::new(lengths, d_e, elbow_height).ok();
    poses
        .par_iter()
        .filter(|&&(t3, t4, a)| chain.as_ref().is_none_or(|c| !c.solves(t3, t4, a)))
        .copied()
        .collect()
}

/// The common interval's end between `bad` (where the poses `binding` fail) and `good` (where
/// every pose solves): the poses failing at `bad` bind that end. Narrowed by sub-scans towards
/// `good` (the pose with the extreme end keeps failing closest to `good`), then the end is that
/// of the remaining poses' own intervals (the largest low end when `pick_low`, else the smallest
/// high end).
fn binding_end(
    lengths: [f64; 5],
    elbow_height: f64,
    mut binding: Vec<(f64, f64, f64)>,
    mut bad: f64,
    mut good: f64,
    pick_low: bool,
) -> Option<f64> {
    for _ in 0..BINDING_ROUNDS {
        if binding.len() <= BINDING_POSES {
            break;
        }
        let sub = |k: usize| bad + (good - bad) * k as f64 / BINDING_SUB_SAMPLES as f64;
        match (1..BINDING_SUB_SAMPLES)
            .rev()
            .map(|k| (k, fails_at(lengths, elbow_height, sub(k), &binding)))
            .find(|(_, failing)| !failing.is_empty())
        {
            Some((k, failing)) => (bad, good, binding) = (sub(k), sub(k + 1), failing),
            // Every binding end lies between `bad` and the first sub-sample.
            None => good = sub(1),
        }
    }
    let ends: Option<Vec<f64>> = binding
        .par_iter()
        .map(|&(t3, t4, a)| {
            elbow_distance_interval(lengths, elbow_height, t3, t4, a)
                .map(|iv| if pick_low { iv.0 } else { iv.1 })
        })
        .collect();
    let ends = ends?;
    if pick_low {
        ends.into_iter().reduce(f64::max)
    } else {
        ends.into_iter().reduce(f64::min)
    }
}

/// The hull `[min, max]` of the `d_e` (metres, `> 0`) at which the chain of this pose can close
/// (the reach condition of [`elbow_distance_interval`] only), or `None` if there is none.
fn reach_hull(
    lengths: [f64; 5],
    elbow_height: f64,
    theta3: f64,
    theta4: f64,
    alpha: f64,
) -> Option<(f64, f64)> {
    let [l1, .., l5] = lengths;
    let (k1, k2) = sub_chain_vector(lengths, theta3, theta4);
    let k = k1.hypot(k2);
    let ty = elbow_height - l5 * alpha.sin();
    let offset = l5 * alpha.cos();
    let outer = (l1 + k).powi(2) - ty * ty;
    if !outer.is_finite() || outer < 0.0 {
        return None;
    }
    let x_outer = outer.sqrt();
    let (low, high) = ((offset - x_outer).max(f64::MIN_POSITIVE), offset + x_outer);
    (low <= high).then_some((low, high))
}

/// Every piece of the success set of `d_e` that the scan finds (see [`elbow_distance_interval`]).
pub(crate) fn elbow_distance_pieces(
    lengths: [f64; 5],
    elbow_height: f64,
    theta3: f64,
    theta4: f64,
    alpha: f64,
) -> Vec<(f64, f64)> {
    let finite = [elbow_height, theta3, theta4, alpha]
        .iter()
        .all(|v| v.is_finite());
    if !finite || elbow_height < 0.0 || validate_lengths(lengths).is_err() {
        return Vec::new();
    }
    let [l1, .., l5] = lengths;
    let (k1, k2) = sub_chain_vector(lengths, theta3, theta4);
    let k = k1.hypot(k2);
    let ty = elbow_height - l5 * alpha.sin();
    let offset = l5 * alpha.cos();
    let outer = (l1 + k).powi(2) - ty * ty;
    if outer < 0.0 {
        return Vec::new();
    }
    let x_outer = outer.sqrt();
    let inner = (l1 - k).powi(2) - ty * ty;
    let tx_ranges = if inner <= 0.0 {
        vec![(-x_outer, x_outer)]
    } else {
        let x_inner = inner.sqrt();
        vec![(-x_outer, -x_inner), (x_inner, x_outer)]
    };
    let succeeds = |d_e: f64| {
        ClosedChain::new(lengths, d_e, elbow_height)
            .is_ok_and(|chain| chain.solves(theta3, theta4, alpha))
    };
    let mut pieces = Vec::new();
    for (tx_low, tx_high) in tx_ranges {
        let low = (tx_low + offset).max(f64::MIN_POSITIVE);
        let high = tx_high + offset;
        if high <= low {
            continue;
        }
        let sample = scan_sample(low, high, INTERVAL_SCAN_SAMPLES);
        let flags: Vec<bool> = (0..=INTERVAL_SCAN_SAMPLES)
            .map(|i| succeeds(sample(i)))
            .collect();
        for (start, end) in success_runs(&flags) {
            let piece_low = if start == 0 {
                low
            } else {
                bisect(&succeeds, sample(start), sample(start - 1))
            };
            let piece_high = if end == INTERVAL_SCAN_SAMPLES {
                high
            } else {
                bisect(&succeeds, sample(end), sample(end + 1))
            };
            pieces.push((piece_low, piece_high));
        }
    }
    pieces
}

/// Sample `i` of `n + 1` evenly spaced from `low` to `high` (the last exactly `high`).
fn scan_sample(low: f64, high: f64, n: usize) -> impl Fn(usize) -> f64 {
    let step = (high - low) / n as f64;
    move |i| if i == n { high } else { low + step * i as f64 }
}

/// The runs of consecutive `true` in `flags`, as inclusive `(start, end)` indices, in order.
fn success_runs(flags: &[bool]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut i = 0;
    while i < flags.len() {
        if !flags[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < flags.len() && flags[i + 1] {
            i += 1;
        }
        runs.push((start, i));
        i += 1;
    }
    runs
}

/// Bisection between `good` (where `succeeds` holds) and `bad`; returns the last good value.
fn bisect(succeeds: &impl Fn(f64) -> bool, mut good: f64, mut bad: f64) -> f64 {
    for _ in 0..200 {
        if (good - bad).abs() <= INTERVAL_BISECTION_WIDTH {
            break;
        }
        let middle = 0.5 * (good + bad);
        if succeeds(middle) {
            good = middle;
        } else {
            bad = middle;
        }
    }
    good
}

fn validate_lengths(lengths: [f64; 5]) -> Result<()> {
    const NAMES: [&str; 5] = [
        "closed chain l1 (foot)",
        "closed chain l2 (tibia)",
        "closed chain l3 (thigh)",
        "closed chain l4 (hip->shoulder)",
        "closed chain l5 (projected humerus)",
    ];
    for (name, value) in NAMES.into_iter().zip(lengths) {
        ensure_finite(name, value)?;
        if value <= 0.0 {
            return Err(Error::invalid_parameter(
                name,
                value,
                "a link length must be positive",
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
#[path = "closed_chain_tests.rs"]
mod tests;

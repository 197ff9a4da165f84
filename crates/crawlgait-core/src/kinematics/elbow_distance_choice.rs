//! The default elbow distance `d_e` for a grid of closed-chain poses, chosen for the whole body.
//!
//! [`super::reachable_elbow_distance_interval`] gives the joint interval: the `d_e` at which every
//! grid pose solves with ankle, knee, hip and shoulder above the floor. The collision shapes
//! (torso box, head, hips, thighs, tibias, feet, ...) reach further than the joint points, so some
//! of them can still be in the floor there. Here the clearance `f(d_e)` is the lowest point of
//! any collision shape over the grid (the contacts, forearms and toes, sit on the floor at 0, so
//! `f <= 0` up to rounding). If `f >= -BODY_FLOOR_TOLERANCE` over a sub-interval (the body
//! interval), `d_e` is its middle, the value farthest from both ends, as for the joints;
//! otherwise no `d_e` keeps the body out of the floor, and `d_e` is the middle of the joint
//! interval. The `d_e` that maximizes `f` (the least penetration of the worst pose) is found and
//! reported beside it, but not chosen: on the Nao it gains 3 mm at the worst pose (17.1 against
//! 20.0 mm) while putting 549 grid poses in the floor instead of 310, and its feet go into the
//! floor in the crawl cycle's set-down, which the middle's do not. The cost model marks the poses
//! in the floor as violations either way, so the optimizer keeps out of them.
//!
//! Full search ([`choose_elbow_distance`], 0.4 s on the Nao's 9,975 poses): the full grid is
//! evaluated at the joint interval's ends and middle, and the poses lowest there are the
//! candidates. `f` restricted to the candidates is scanned and refined by golden-section search;
//! then the full grid is evaluated at the result. If no other pose is lower there, the result
//! maximizes `f` itself (`f` is at most the candidates' minimum everywhere and equal to it there);
//! otherwise the lowest poses join the candidates and the search repeats.
//!
//! At every start ([`choose_elbow_distance_fast`], a few milliseconds): the same search on the
//! grid's corners and centre alone. Their clearance bounds `f` from above at every `d_e`, so if
//! its maximum is below the floor tolerance no body interval exists and the choice is the joint
//! interval's middle, exactly the full search's; only otherwise does the full search run. The
//! clearance figures (worst pose, poses in the floor, the highest-clearance `d_e`) need the full
//! grid and are computed on demand ([`body_clearance`]; the CLI caches them on disk).

use rayon::prelude::*;

use super::CrawlModel;
use crate::kinematics::closed_chain::ClosedChain;
use crate::kinematics::crawl_pose::{closed_chain_configuration, collision_height_range};
use crate::model::Workspace;
use crate::{Error, Result};

/// Tolerance (m) below the floor within which a collision shape counts as on the floor (the
/// contact shapes sit at `z = 0` up to rounding).
pub const BODY_FLOOR_TOLERANCE: f64 = 1e-6;

/// Lowest poses of each full-grid evaluation that join the candidates.
const CANDIDATES_PER_EVALUATION: usize = 8;

/// Samples of the candidates' clearance over the joint interval before the golden-section search.
const CANDIDATE_SCAN_SAMPLES: usize = 32;

/// Width (m) at which the golden-section search stops.
const GOLDEN_WIDTH: f64 = 1e-9;

/// Width (m) at which the body interval's bisection stops.
const BODY_INTERVAL_WIDTH: f64 = 1e-7;

/// Width (m) at which the fast choice's golden-section search stops.
const CERTIFICATE_WIDTH: f64 = 1e-7;

/// Margin (m) below `-BODY_FLOOR_TOLERANCE` the candidates' best clearance must keep for the fast
/// choice to rule out a body interval.
const CERTIFICATE_MARGIN: f64 = 1e-6;

/// Rounds of candidate search before giving up on the certificate.
const MAX_ROUNDS: usize = 8;

/// How the default elbow distance was chosen over a grid, with its intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct ElbowDistanceChoice {
    /// `d_e` range (m) over which every grid pose solves with its joints above the floor.
    pub joint_interval: (f64, f64),
    /// `d_e` range (m) over which, in addition, every collision shape of every grid pose is at or
    /// above `-BODY_FLOOR_TOLERANCE`; `None` when no `d_e` of the joint interval achieves it.
    pub body_interval: Option<(f64, f64)>,
    /// The chosen `d_e` (m): the middle of `body_interval`, or else the middle of the joint
    /// interval.
    pub elbow_distance: f64,
}

/// The body's clearance over the grid: what [`body_clearance`] reports about a choice (a scan
/// of the whole grid, several times: computed on demand, not at every start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyClearance {
    /// The `d_e` of the joint interval with the highest clearance (m) and that clearance (m).
    pub max_clearance: (f64, f64),
    /// Lowest collision-shape point over the grid at the chosen `d_e` (m); negative: in the floor.
    pub clearance: f64,
    /// The grid pose `(theta3, theta4, alpha)` (rad) with that lowest point.
    pub lowest_pose: [f64; 3],
    /// Number of grid poses with a collision shape below `-BODY_FLOOR_TOLERANCE` at the chosen
    /// `d_e`.
    pub poses_in_floor: usize,
}

/// Lowest collision-shape point (m) of the closed-chain pose `parameters` (rad) of `model`.
/// `q` has the model's `nq` entries; both it and `ws` are scratch.
pub fn lowest_body_point(
    model: &CrawlModel,
    ws: &mut Workspace,
    q: &mut [f64],
    parameters: [f64; 3],
) -> Result<f64> {
    closed_chain_configuration(model, ws, parameters, 0.0, q)?;
    Ok(collision_height_range(&model.robot, ws).0)
}

/// Lowest collision-shape point (m) of every pose (rad) of `poses` at elbow distance `d_e`.
pub fn grid_lowest_body_points(
    model: &CrawlModel,
    elbow_distance: f64,
    poses: &[[f64; 3]],
) -> Result<Vec<f64>> {
    let model = model.with_elbow_distance(elbow_distance)?;
    let nq = model.robot.nq();
    poses
        .par_iter()
        .map_init(
            || (model.workspace(), vec![0.0; nq]),
            |(ws, q), &p| lowest_body_point(&model, ws, q, p),
        )
        .collect()
}

/// Index and value of the lowest entry (the first of equal ones).
fn lowest(values: &[f64]) -> (usize, f64) {
    values
        .iter()
        .copied()
        .enumerate()
        .fold(
            (0, f64::INFINITY),
            |best, (i, v)| {
                if v < best.1 { (i, v) } else { best }
            },
        )
}

/// Adds the indices of the `CANDIDATES_PER_EVALUATION` lowest entries of `values`.
fn add_lowest(values: &[f64], candidates: &mut Vec<usize>) {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    candidates.extend(order.into_iter().take(CANDIDATES_PER_EVALUATION));
    candidates.sort_unstable();
    candidates.dedup();
}

/// Chooses the elbow distance for `poses` (rad) within `joint_interval` by the full search of
/// the module doc, with the body's clearance over the grid.
///
/// Errors: [`Error::InvalidParameter`] for an empty grid; the solver's error if a pose does not
/// solve inside the joint interval.
pub fn choose_elbow_distance(
    model: &CrawlModel,
    poses: &[[f64; 3]],
    joint_interval: (f64, f64),
) -> Result<(ElbowDistanceChoice, BodyClearance)> {
    if poses.is_empty() {
        return Err(Error::invalid_parameter(
            "elbow distance grid",
            0,
            "the grid has no poses",
        ));
    }
    let (low, high) = joint_interval;
    let mut candidates = Vec::new();
    for d_e in [low, 0.5 * (low + high), high] {
        add_lowest(
            &grid_lowest_body_points(model, d_e, poses)?,
            &mut candidates,
        );
    }
    let mut clearance_of = CandidateClearance::new(model);
    let mut candidate_clearance = |d_e: f64, candidates: &[usize]| -> Result<f64> {
        clearance_of.lowest(d_e, candidates.iter().map(|&i| poses[i]))
    };
    let mut best: Option<(f64, f64)> = None;
    for _ in 0..MAX_ROUNDS {
        let d_star = maximize(low, high, GOLDEN_WIDTH, |d| {
            candidate_clearance(d, &candidates)
        })?;
        let on_candidates = candidate_clearance(d_star, &candidates)?;
        let full = grid_lowest_body_points(model, d_star, poses)?;
        let (_, clearance) = lowest(&full);
        let certified = clearance >= on_candidates - 1e-12;
        if !certified {
            add_lowest(&full, &mut candidates);
        }
        if best.as_ref().is_none_or(|b| clearance > b.1) {
            best = Some((d_star, clearance));
        }
        if certified {
            break;
        }
    }
    let Some((best_distance, best_clearance)) = best else {
        return Err(Error::invalid_parameter(
            "elbow distance grid",
            0,
            "no search round ran",
        ));
    };
    let max_clearance = (best_distance, best_clearance);
    let (elbow_distance, body_interval) = if best_clearance < -BODY_FLOOR_TOLERANCE {
        (0.5 * (low + high), None)
    } else {
        let clear = |d: f64| -> Result<bool> {
            Ok(lowest(&grid_lowest_body_points(model, d, poses)?).1 >= -BODY_FLOOR_TOLERANCE)
        };
        let ends = (
            clear_end(best_distance, low, &clear)?,
            clear_end(best_distance, high, &clear)?,
        );
        (0.5 * (ends.0 + ends.1), Some(ends))
    };
    let full = grid_lowest_body_points(model, elbow_distance, poses)?;
    let (index, clearance) = lowest(&full);
    Ok((
        ElbowDistanceChoice {
            joint_interval,
            body_interval,
            elbow_distance,
        },
        BodyClearance {
            max_clearance,
            clearance,
            lowest_pose: poses[index],
            poses_in_floor: full.iter().filter(|&&v| v < -BODY_FLOOR_TOLERANCE).count(),
        },
    ))
}

/// The lowest collision-shape point over a few poses at one `d_e`, with reusable scratch.
struct CandidateClearance<'a> {
    model: &'a CrawlModel,
    scratch: CrawlModel,
    ws: Workspace,
    q: Vec<f64>,
}

impl<'a> CandidateClearance<'a> {
    fn new(model: &'a CrawlModel) -> Self {
        Self {
            model,
            scratch: model.clone(),
            ws: model.workspace(),
            q: vec![0.0; model.robot.nq()],
        }
    }

    fn lowest(&mut self, d_e: f64, poses: impl Iterator<Item = [f64; 3]>) -> Result<f64> {
        let g = &self.model.geometry;
        self.scratch.chain = ClosedChain::new(g.lengths, d_e, g.elbow_height)?;
        let mut low = f64::INFINITY;
        for p in poses {
            low = low.min(lowest_body_point(
                &self.scratch,
                &mut self.ws,
                &mut self.q,
                p,
            )?);
        }
        Ok(low)
    }
}

/// Chooses the elbow distance as [`choose_elbow_distance`] does, fast when no `d_e` of the joint
/// interval keeps the body out of the floor (the Nao over Table 1): the clearance of a few
/// `candidates` (the grid's corners and centre) is an upper bound of the whole grid's at every
/// `d_e`, so when its maximum over the joint interval (the same scan and golden-section search as
/// the full search's, to 1e-7 m) is below `-BODY_FLOOR_TOLERANCE`, there is no body interval and
/// the choice is the joint interval's middle, the full search's answer, without solving the grid.
/// Otherwise the full search runs.
///
/// Errors: as [`choose_elbow_distance`]'s.
pub fn choose_elbow_distance_fast(
    model: &CrawlModel,
    poses: &[[f64; 3]],
    candidates: &[[f64; 3]],
    joint_interval: (f64, f64),
) -> Result<ElbowDistanceChoice> {
    let (low, high) = joint_interval;
    if !candidates.is_empty() {
        let mut clearance_of = CandidateClearance::new(model);
        let mut bound = |d: f64| clearance_of.lowest(d, candidates.iter().copied());
        let d_star = maximize(low, high, CERTIFICATE_WIDTH, &mut bound)?;
        if bound(d_star)? < -BODY_FLOOR_TOLERANCE - CERTIFICATE_MARGIN {
            return Ok(ElbowDistanceChoice {
                joint_interval,
                body_interval: None,
                elbow_distance: 0.5 * (low + high),
            });
        }
    }
    Ok(choose_elbow_distance(model, poses, joint_interval)?.0)
}

/// The body's clearance over `poses` for `choice` (the full search's report: several scans of
/// the whole grid).
///
/// Errors: as [`choose_elbow_distance`]'s.
pub fn body_clearance(
    model: &CrawlModel,
    poses: &[[f64; 3]],
    choice: &ElbowDistanceChoice,
) -> Result<BodyClearance> {
    let (full_choice, clearance) = choose_elbow_distance(model, poses, choice.joint_interval)?;
    if full_choice.elbow_distance.to_bits() != choice.elbow_distance.to_bits() {
        return Err(Error::Solver {
            what: "the elbow distance's body clearance".into(),
            message: format!(
                "the full search chose d_e {} m, the fast one {} m",
                full_choice.elbow_distance, choice.elbow_distance
            ),
        });
    }
    Ok(clearance)
}

/// The last `d` from `good` (where `clear` holds) towards `limit` at which `clear` holds.
fn clear_end(good: f64, limit: f64, clear: &impl Fn(f64) -> Result<bool>) -> Result<f64> {
    if clear(limit)? {
        return Ok(limit);
    }
    let (mut good, mut bad) = (good, limit);
    while (good - bad).abs() > BODY_INTERVAL_WIDTH {
        let middle = 0.5 * (good + bad);
        if clear(middle)? {
            good = middle;
        } else {
            bad = middle;
        }
    }
    Ok(good)
}

/// The `d` in `[low, high]` maximizing `f`: the best of `CANDIDATE_SCAN_SAMPLES + 1` samples,
/// refined by golden-section search between its neighbours.
fn maximize(low: f64, high: f64, width: f64, mut f: impl FnMut(f64) -> Result<f64>) -> Result<f64> {
    let n = CANDIDATE_SCAN_SAMPLES;
    let sample = |i: usize| low + (high - low) * i as f64 / n as f64;
    let mut best = (0, f64::NEG_INFINITY);
    for i in 0..=n {
        let v = f(sample(i))?;
        if v > best.1 {
            best = (i, v);
        }
    }
    let (mut a, mut b) = (
        sample(best.0.saturating_sub(1)),
        sample((best.0 + 1).min(n)),
    );
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - ratio * (b - a), a + ratio * (b - a));
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    while b - a > width {
        if fc < fd {
            a = c;
            (c, fc) = (d, fd);
            d = a + ratio * (b - a);
            fd = f(d)?;
        } else {
            b = d;
            (d, fd) = (c, fc);
            c = b - ratio * (b - a);
            fc = f(c)?;
        }
    }
    let middle = 0.5 * (a + b);
    let (f_middle, f_best) = (f(middle)?, best.1);
    Ok(if f_middle >= f_best {
        middle
    } else {
        sample(best.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::crawl_model::ElbowDistance;
    use crate::kinematics::profile::RobotProfile;
    use crate::units::deg_to_rad;
    use approx::assert_abs_diff_eq;

    #[test]
    fn maximize_finds_the_peak_of_a_min_of_lines() {
        // min(2 (x - 0.1), 0.5 - x): the lines cross at x = 7/30.
        let f = |x: f64| Ok((2.0 * (x - 0.1)).min(0.5 - x));
        let x = maximize(0.0, 0.4, GOLDEN_WIDTH, f).unwrap();
        assert_abs_diff_eq!(x, 7.0 / 30.0, epsilon = 1e-8);
        // A peak at an end.
        let x = maximize(0.0, 0.4, GOLDEN_WIDTH, |x: f64| Ok(x)).unwrap();
        assert_abs_diff_eq!(x, 0.4, epsilon = 1e-8);
    }

    #[test]
    fn clear_end_bisects_to_the_switch() {
        let clear = |d: f64| Ok(d < 0.3);
        assert_abs_diff_eq!(
            clear_end(0.1, 0.5, &clear).unwrap(),
            0.3,
            epsilon = BODY_INTERVAL_WIDTH
        );
        assert_abs_diff_eq!(clear_end(0.1, 0.2, &clear).unwrap(), 0.2, epsilon = 0.0);
    }

    /// A small grid in the middle of Table 1 over which the Nao's body clears the floor: the body
    /// interval exists, the default is its middle, and just outside it a shape is in the floor.
    #[test]
    fn a_clearable_grid_gets_the_middle_of_its_body_interval() {
        let d = deg_to_rad;
        let grid = ElbowDistance::MiddleOfCommonInterval {
            theta3: (d(10.0), d(20.0), d(5.0)),
            theta4: (d(-10.0), d(0.0), d(5.0)),
            alpha: (d(-65.0), d(-55.0), d(5.0)),
        };
        let (model, joint) =
            CrawlModel::new(crate::model::nao(), RobotProfile::nao(), grid).expect("model");
        let choice = model.elbow_distance_choice.clone().expect("choice").0;
        assert_eq!(Some(choice.joint_interval), joint);
        let report = model.body_clearance().expect("report").expect("a grid");
        let (low, high) = choice.body_interval.expect("the body clears this grid");
        assert!(choice.joint_interval.0 <= low && high <= choice.joint_interval.1);
        assert_abs_diff_eq!(choice.elbow_distance, 0.5 * (low + high), epsilon = 0.0);
        assert_abs_diff_eq!(
            model.chain.elbow_distance,
            choice.elbow_distance,
            epsilon = 0.0
        );
        assert!(report.clearance >= -BODY_FLOOR_TOLERANCE);
        assert_eq!(report.poses_in_floor, 0);
        let poses = grid.grid_poses();
        let worst = |d_e: f64| lowest(&grid_lowest_body_points(&model, d_e, &poses).unwrap()).1;
        for (end, outward, limit) in [
            (low, -1.0, choice.joint_interval.0),
            (high, 1.0, choice.joint_interval.1),
        ] {
            assert!(worst(end) >= -BODY_FLOOR_TOLERANCE);
            if (end - limit).abs() > 1e-12 {
                assert!(worst(end + outward * 2.0 * BODY_INTERVAL_WIDTH) < -BODY_FLOOR_TOLERANCE);
            }
        }
        println!(
            "clearable grid: joint interval {:?}, body interval [{low:.6}, {high:.6}] m, d_e {:.6} m",
            choice.joint_interval, choice.elbow_distance
        );
    }
}

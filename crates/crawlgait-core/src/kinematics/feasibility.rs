//! Where a robot's closed chain can be: the map of feasible `(theta3, theta4, alpha)` poses
//! over candidate toe-to-elbow distances, and the grid and `d_e` it suggests (issue #14 item 5).
//!
//! The seed's Table 1 grid and the default `d_e` are the Nao's. For another robot this module
//! scans the planar angles its own joint limits allow: theta3 over the knee's range and theta4
//! over the hip's (each joint range mapped through the profile's sign and offset), alpha, the
//! humerus angle below the floor, over [-175, -5] deg; and `d_e` at [`ELBOW_CANDIDATES`] values
//! across the chain's reach, then at halving spacings around the most feasible one
//! ([`REFINEMENTS`] times). A pose is **feasible** when the planar chain closes with its joints
//! above the floor, the full-body pose solves (arms included), no joint is beyond its limits and
//! no collision shape is in the floor (the lowest point at most [`FLOOR_TOLERANCE_M`] below it).
//!
//! The suggestion: the `d_e` with the most feasible poses (ties: the smaller one), and the grid
//! box around its feasible poses, shrunk one face at a time (the face whose removal raises the
//! feasible share most; ties in the order theta3 low, theta3 high, theta4 low, ...) until at least
//! [`FeasibilitySettings::min_share`] of the box is feasible. Deterministic: poses are evaluated
//! in parallel but counted in grid order.

use rayon::prelude::*;

use super::crawl_model::CrawlModel;
use super::crawl_pose::{LIMIT_TOLERANCE, closed_chain_pose};
use super::profile::ProfileGrid;
use crate::units::{deg_to_rad, rad_to_deg};
use crate::{Error, Result};

/// How many toe-to-elbow distances are scanned across the chain's reach.
pub const ELBOW_CANDIDATES: usize = 16;

/// How many times the most feasible distance is refined between its neighbours (halving the
/// spacing each time: 16 candidates then 4 rounds resolve d_e to about 2 mm on the Nao).
pub const REFINEMENTS: usize = 4;

/// A collision shape this far below the floor (m) still counts as clear of it, here and in the
/// cost's body-in-floor indicator ([`crate::gait::cost`]): the shapes are primitives bounding the
/// links (or their meshes), and a forearm's shape may reach a few micrometres below the contact
/// line its profile radius puts on the floor (Romeo's drafted forearms: 33 um).
pub const FLOOR_TOLERANCE_M: f64 = 1e-3;

/// The scan's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibilitySettings {
    /// Grid spacing of theta3, theta4 and alpha (rad).
    pub step: f64,
    /// The least feasible share of the suggested grid box (0..=1).
    pub min_share: f64,
    /// Scan this toe-to-elbow distance (m) only, instead of searching one.
    pub elbow_distance_m: Option<f64>,
}

impl Default for FeasibilitySettings {
    fn default() -> Self {
        Self {
            step: deg_to_rad(5.0),
            min_share: 0.95,
            elbow_distance_m: None,
        }
    }
}

/// One axis of a grid: its values (rad), ascending.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The values (rad).
    pub values: Vec<f64>,
}

/// A sub-box of the scanned grid: inclusive index ranges per axis (theta3, theta4, alpha).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridBox {
    /// `[low, high]` index per axis.
    pub index: [[usize; 2]; 3],
}

impl GridBox {
    /// Number of poses in the box.
    pub fn len(&self) -> usize {
        self.index.iter().map(|[l, h]| h + 1 - l).product()
    }

    /// Whether the box holds no pose (never, for a box built here).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The scan at one `d_e`.
#[derive(Debug, Clone, PartialEq)]
pub struct ElbowDistanceScan {
    /// The distance (m).
    pub elbow_distance_m: f64,
    /// Feasible poses of the scanned grid.
    pub feasible: usize,
    /// Poses whose planar chain closes above the floor but whose full-body pose fails: a joint
    /// beyond its limits.
    pub beyond_limits: usize,
    /// ... or a collision shape in the floor.
    pub in_floor: usize,
    /// ... or no full-body solution (the arms cannot reach).
    pub unsolved: usize,
}

/// What keeps the scanned poses whose planar chain closes from being feasible, over every
/// scanned `d_e`: the joints beyond their limits, the bodies in the floor, and why a full-body
/// pose did not solve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FailureCauses {
    /// Per joint, the poses that put it beyond its limits (most first, then by name).
    pub joints_beyond_limits: Vec<(String, usize)>,
    /// Per body, the poses (within the limits) whose lowest collision shape in the floor is
    /// that body's (most first, then by name).
    pub bodies_in_floor: Vec<(String, usize)>,
    /// The error of the first pose whose full-body pose did not solve (smallest `d_e` first,
    /// then grid order), with its `(theta3, theta4, alpha)` (rad) and `d_e` (m).
    pub first_unsolved: Option<([f64; 3], f64, String)>,
}

/// The map and its suggestion.
#[derive(Debug, Clone, PartialEq)]
pub struct Feasibility {
    /// The scanned axes: theta3, theta4, alpha.
    pub axes: [Axis; 3],
    /// Per candidate `d_e`, in increasing order.
    pub scans: Vec<ElbowDistanceScan>,
    /// Index into `scans` of the suggested `d_e`; `None` when no pose is feasible at any.
    pub best: Option<usize>,
    /// The suggested grid box at the best `d_e`, and its feasible share.
    pub suggestion: Option<(GridBox, f64)>,
    /// The feasible mask at the best `d_e`, theta3 slowest.
    pub best_mask: Vec<bool>,
    /// Why the other poses are not feasible.
    pub causes: FailureCauses,
}

impl Feasibility {
    /// The suggested grid as `(min, max, step)` per axis (rad).
    pub fn suggested_ranges(&self) -> Option<[(f64, f64, f64); 3]> {
        let (grid, _) = self.suggestion?;
        Some(std::array::from_fn(|a| {
            let values = &self.axes[a].values;
            let step = if values.len() > 1 {
                values[1] - values[0]
            } else {
                0.0
            };
            (values[grid.index[a][0]], values[grid.index[a][1]], step)
        }))
    }

    /// The suggestion as a profile's grid (degrees, rounded to 1e-6) with its stroke from the
    /// grid's highest alpha to its lowest, and the suggested `d_e` (m); `None` without a
    /// suggestion, or when its alpha axis holds one value (no stroke).
    pub fn suggested_profile_grid(&self) -> Option<(ProfileGrid, f64)> {
        let r = self.suggested_ranges()?;
        let d = self.scans[self.best?].elbow_distance_m;
        let axis = |(lo, hi, step): (f64, f64, f64)| [deg(lo), deg(hi), deg(step)];
        let alpha = axis(r[2]);
        if alpha[1] <= alpha[0] {
            return None;
        }
        Some((
            ProfileGrid {
                theta3_deg: axis(r[0]),
                theta4_deg: axis(r[1]),
                alpha_deg: alpha,
                stroke_alpha_deg: [alpha[1], alpha[0]],
            },
            d,
        ))
    }

    /// The suggestion as command-line flags (degrees, metres), e.g.
    /// `--theta3 -5:45:5 --theta4 -30:15:5 --alpha -90:-30:5 --elbow-distance 0.41`.
    pub fn suggested_flags(&self) -> Option<String> {
        let ranges = self.suggested_ranges()?;
        let d = self.scans[self.best?].elbow_distance_m;
        let f = |(lo, hi, step): (f64, f64, f64)| {
            format!("{}:{}:{}", deg(lo), deg(hi), deg(step.max(deg_to_rad(0.5))))
        };
        Some(format!(
            "--theta3 {} --theta4 {} --alpha {} --elbow-distance {d}",
            f(ranges[0]),
            f(ranges[1]),
            f(ranges[2])
        ))
    }
}

/// Degrees, rounded to 1e-6 for printing grid values that are multiples of the step.
fn deg(radians: f64) -> f64 {
    (rad_to_deg(radians) * 1e6).round() / 1e6
}

/// Multiples of `step` (rad) within `[lo, hi]`.
fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// The planar angle range that joint `i`'s limits allow (rad), within (-pi, pi].
pub(crate) fn planar_range(model: &CrawlModel, i: usize) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for side in 0..2 {
        let limits = model.robot.joints()[model.joints.planar[i][side]].limits;
        for q in [limits.lower, limits.upper] {
            let theta =
                model.joint_to_planar(i, q.clamp(-std::f64::consts::PI, std::f64::consts::PI));
            lo = lo.min(theta);
            hi = hi.max(theta);
        }
    }
    (lo.max(-std::f64::consts::PI), hi.min(std::f64::consts::PI))
}

/// Why a pose is or is not feasible.
#[derive(Clone, PartialEq, Eq)]
enum Outcome {
    Feasible,
    PlanarFails,
    /// The joints beyond their limits.
    BeyondLimits(Vec<String>),
    /// The body whose collision shape is lowest.
    InFloor(usize),
    /// The error.
    Unsolved(String),
}

impl Outcome {
    fn kind(&self) -> u8 {
        match self {
            Outcome::Feasible => 0,
            Outcome::PlanarFails => 1,
            Outcome::BeyondLimits(_) => 2,
            Outcome::InFloor(_) => 3,
            Outcome::Unsolved(_) => 4,
        }
    }
}

fn outcome(model: &CrawlModel, ws: &mut crate::model::Workspace, p: [f64; 3]) -> Outcome {
    if !model.chain.solves(p[0], p[1], p[2]) {
        return Outcome::PlanarFails;
    }
    match closed_chain_pose(model, ws, p, 0.0) {
        Err(e) => Outcome::Unsolved(e.to_string()),
        Ok(pose) => {
            let beyond = model.robot.limit_violations(&pose.q, LIMIT_TOLERANCE);
            if !beyond.is_empty() {
                Outcome::BeyondLimits(beyond)
            } else if pose.lowest_point < -FLOOR_TOLERANCE_M {
                Outcome::InFloor(pose.lowest_body)
            } else {
                Outcome::Feasible
            }
        }
    }
}

/// Counts sorted most first, then by name.
fn ranked(counts: std::collections::BTreeMap<String, usize>) -> Vec<(String, usize)> {
    let mut v: Vec<(String, usize)> = counts.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    v
}

/// Maps the feasible poses of `model`'s robot and profile over candidate `d_e` (the model's own
/// `d_e` is ignored) and suggests a grid and `d_e`.
pub fn feasibility(model: &CrawlModel, settings: &FeasibilitySettings) -> Result<Feasibility> {
    let step = settings.step;
    if !(step.is_finite() && step >= deg_to_rad(0.5) && step <= deg_to_rad(30.0)) {
        return Err(Error::OutOfRange {
            field: "--step".into(),
            value: rad_to_deg(step),
            min: 0.5,
            max: 30.0,
            unit: "deg",
        });
    }
    if !(settings.min_share.is_finite() && (0.0..=1.0).contains(&settings.min_share)) {
        return Err(Error::OutOfRange {
            field: "--min-share".into(),
            value: settings.min_share,
            min: 0.0,
            max: 1.0,
            unit: "",
        });
    }
    let (t3_lo, t3_hi) = planar_range(model, 1);
    let (t4_lo, t4_hi) = planar_range(model, 2);
    let axes = [
        Axis {
            values: multiples(t3_lo, t3_hi, step),
        },
        Axis {
            values: multiples(t4_lo, t4_hi, step),
        },
        Axis {
            values: multiples(deg_to_rad(-175.0), deg_to_rad(-5.0), step),
        },
    ];
    if axes.iter().any(|a| a.values.is_empty()) {
        return Err(Error::invalid_parameter(
            "--step",
            format!("{} deg", rad_to_deg(step)),
            "the knee's or hip's range holds no multiple of the step: take a smaller step",
        ));
    }
    let mut poses = Vec::new();
    for &a in &axes[0].values {
        for &b in &axes[1].values {
            for &c in &axes[2].values {
                poses.push([a, b, c]);
            }
        }
    }
    let reach: f64 = model.geometry.lengths.iter().sum();
    // Per scanned d_e: the failure causes' counts and its first unsolved pose.
    type Causes = (
        std::collections::BTreeMap<String, usize>,
        std::collections::BTreeMap<String, usize>,
        Option<([f64; 3], f64, String)>,
    );
    let scan = |d: f64| -> Result<(ElbowDistanceScan, Vec<bool>, Causes)> {
        let at = model.with_elbow_distance(d)?;
        let outcomes: Vec<Outcome> = poses
            .par_iter()
            .map_init(|| at.workspace(), |ws, &p| outcome(&at, ws, p))
            .collect();
        let count = |kind: u8| outcomes.iter().filter(|x| x.kind() == kind).count();
        let mut causes: Causes = Default::default();
        for (o, p) in outcomes.iter().zip(&poses) {
            match o {
                Outcome::BeyondLimits(joints) => {
                    for j in joints {
                        *causes.0.entry(j.clone()).or_default() += 1;
                    }
                }
                Outcome::InFloor(body) => {
                    let name = model.robot.bodies()[*body].name.clone();
                    *causes.1.entry(name).or_default() += 1;
                }
                Outcome::Unsolved(message) if causes.2.is_none() => {
                    causes.2 = Some((*p, d, message.clone()));
                }
                _ => {}
            }
        }
        Ok((
            ElbowDistanceScan {
                elbow_distance_m: d,
                feasible: count(0),
                beyond_limits: count(2),
                in_floor: count(3),
                unsolved: count(4),
            },
            outcomes.iter().map(|o| *o == Outcome::Feasible).collect(),
            causes,
        ))
    };
    // Evenly across (0, reach), each rounded to the millimetre; then around the most feasible
    // one at halving spacings, REFINEMENTS times.
    let spacing = reach / (ELBOW_CANDIDATES + 1) as f64;
    let mm = |d: f64| (d * 1000.0).round() / 1000.0;
    let candidates: Vec<f64> = match settings.elbow_distance_m {
        Some(d) => {
            if !(d.is_finite() && d > 0.0) {
                return Err(Error::invalid_parameter(
                    "--elbow-distance",
                    d,
                    "the toe-to-elbow distance d_e must be a positive number of metres",
                ));
            }
            vec![d]
        }
        None => (1..=ELBOW_CANDIDATES)
            .map(|k| mm(spacing * k as f64))
            .collect(),
    };
    let mut scans: Vec<(ElbowDistanceScan, Vec<bool>, Causes)> =
        candidates.into_iter().map(scan).collect::<Result<_>>()?;
    let most_feasible = |scans: &[(ElbowDistanceScan, Vec<bool>, Causes)]| {
        scans
            .iter()
            .enumerate()
            .filter(|(_, (s, _, _))| s.feasible > 0)
            .max_by(|(i, (a, _, _)), (j, (b, _, _))| a.feasible.cmp(&b.feasible).then(j.cmp(i)))
            .map(|(i, _)| i)
    };
    let mut h = spacing;
    let refinements = if settings.elbow_distance_m.is_some() {
        0
    } else {
        REFINEMENTS
    };
    for _ in 0..refinements {
        let Some(i) = most_feasible(&scans) else {
            break;
        };
        h /= 2.0;
        let centre = scans[i].0.elbow_distance_m;
        for d in [mm(centre - h), mm(centre + h)] {
            if d > 0.0
                && scans
                    .iter()
                    .all(|(s, _, _)| (s.elbow_distance_m - d).abs() > 5e-4)
            {
                scans.push(scan(d)?);
            }
        }
        scans.sort_by(|(a, _, _), (b, _, _)| a.elbow_distance_m.total_cmp(&b.elbow_distance_m));
    }
    let best = most_feasible(&scans);
    let mut joints = std::collections::BTreeMap::new();
    let mut bodies = std::collections::BTreeMap::new();
    let mut first_unsolved = None;
    let mut masks = Vec::with_capacity(scans.len());
    let mut scan_rows = Vec::with_capacity(scans.len());
    for (row, mask, (j, b, u)) in scans {
        for (name, n) in j {
            *joints.entry(name).or_default() += n;
        }
        for (name, n) in b {
            *bodies.entry(name).or_default() += n;
        }
        if first_unsolved.is_none() {
            first_unsolved = u;
        }
        masks.push(mask);
        scan_rows.push(row);
    }
    let scans = scan_rows;
    let causes = FailureCauses {
        joints_beyond_limits: ranked(joints),
        bodies_in_floor: ranked(bodies),
        first_unsolved,
    };
    let best_mask = best.map(|i| masks[i].clone()).unwrap_or_default();
    let dims = [
        axes[0].values.len(),
        axes[1].values.len(),
        axes[2].values.len(),
    ];
    let suggestion = best.map(|_| suggest_box(&best_mask, dims, settings.min_share));
    Ok(Feasibility {
        axes,
        scans,
        best,
        suggestion,
        best_mask,
        causes,
    })
}

/// Feasible poses in `grid` of the mask (theta3 slowest).
fn feasible_in(mask: &[bool], dims: [usize; 3], grid: &GridBox) -> usize {
    let mut n = 0;
    for a in grid.index[0][0]..=grid.index[0][1] {
        for b in grid.index[1][0]..=grid.index[1][1] {
            for c in grid.index[2][0]..=grid.index[2][1] {
                n += usize::from(mask[(a * dims[1] + b) * dims[2] + c]);
            }
        }
    }
    n
}

/// The box around the feasible poses, shrunk face by face until `min_share` of it is feasible.
fn suggest_box(mask: &[bool], dims: [usize; 3], min_share: f64) -> (GridBox, f64) {
    let mut index = [[usize::MAX, 0]; 3];
    for a in 0..dims[0] {
        for b in 0..dims[1] {
            for c in 0..dims[2] {
                if mask[(a * dims[1] + b) * dims[2] + c] {
                    for (axis, v) in [a, b, c].into_iter().enumerate() {
                        index[axis][0] = index[axis][0].min(v);
                        index[axis][1] = index[axis][1].max(v);
                    }
                }
            }
        }
    }
    let mut grid = GridBox { index };
    let share = |g: &GridBox| feasible_in(mask, dims, g) as f64 / g.len() as f64;
    let mut current = share(&grid);
    while current < min_share {
        let mut best: Option<(GridBox, f64)> = None;
        for axis in 0..3 {
            let [lo, hi] = grid.index[axis];
            if lo == hi {
                continue;
            }
            for end in 0..2 {
                let mut candidate = grid;
                if end == 0 {
                    candidate.index[axis][0] += 1;
                } else {
                    candidate.index[axis][1] -= 1;
                }
                if feasible_in(mask, dims, &candidate) == 0 {
                    continue;
                }
                let s = share(&candidate);
                if best.is_none_or(|(_, b)| s > b) {
                    best = Some((candidate, s));
                }
            }
        }
        match best {
            Some((g, s)) => {
                grid = g;
                current = s;
            }
            None => break,
        }
    }
    (grid, current)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_box_shrinks_to_the_feasible_block() {
        // A 4 x 4 x 1 grid whose feasible poses are the 2 x 3 block at theta3 1..2, theta4 0..2,
        // plus one stray feasible corner: the box drops the stray row and column.
        let dims = [4, 4, 1];
        let mut mask = vec![false; 16];
        for a in 1..=2 {
            for b in 0..=2 {
                mask[a * 4 + b] = true;
            }
        }
        mask[3 * 4 + 3] = true;
        let (grid, share) = suggest_box(&mask, dims, 0.95);
        assert_eq!(grid.index, [[1, 2], [0, 2], [0, 0]]);
        assert!((share - 1.0).abs() < 1e-12);
        assert_eq!(grid.len(), 6);
    }

    #[test]
    fn multiples_of_the_step_within_a_range() {
        let m = multiples(deg_to_rad(-5.3), deg_to_rad(12.0), deg_to_rad(5.0));
        let d: Vec<f64> = m.iter().map(|&x| deg(x)).collect();
        // -5, 0, 5, 10: the multiples of 5 inside [-5.3, 12].
        assert_eq!(d.len(), 4);
        assert!(
            (d[0] - -5.0).abs() < 1e-9 && (d[3] - 10.0).abs() < 1e-9,
            "{d:?}"
        );
    }
}

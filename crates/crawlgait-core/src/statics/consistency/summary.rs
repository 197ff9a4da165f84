//! What a table's consistency says: the sign convention and its margin, which joints and which
//! parts of the grid agree with our model, and how the table's contact forces differ from ours.
//!
//! Everything is over the *counted* poses of [`super::table`] (checked, within the joint limits)
//! under the best convention. A pose *agrees* when its distance is at most the tolerance, a
//! joint at a pose when its residual is.

use super::table::{PoseCheck, TableConsistency};
use crate::statics::grid::AXIS_NAMES;

/// Root mean square (NaN for none).
pub fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// Median (NaN for none).
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    match sorted.len() {
        0 => f64::NAN,
        m if m % 2 == 1 => sorted[m / 2],
        m => 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]),
    }
}

/// One torque column under the best convention.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointAgreement {
    /// The joint.
    pub name: String,
    /// Its sign in the best convention.
    pub sign: f64,
    /// How much the RMS distance grows when only this joint's sign is flipped (N m); `None`
    /// when the conventions were not searched.
    pub flip_margin_nm: Option<f64>,
    /// RMS of its residual (claimed minus nearest consistent, N m).
    pub rms_residual_nm: f64,
    /// Fraction of the counted poses where `|residual|` is within the tolerance.
    pub agreeing_fraction: f64,
    /// RMS of the table's (signed) torque minus our minimum-effort torque at the same pose
    /// (N m): how far apart the two members of the consistent set are, value by value.
    pub rms_difference_to_min_effort_nm: f64,
}

/// The distance along one grid axis: per node, over the counted poses with that key.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AxisProfile {
    /// `theta3`, `theta4` or `alpha`.
    pub axis: String,
    /// The node values (rad).
    pub values_rad: Vec<f64>,
    /// Counted poses per node.
    pub counted: Vec<usize>,
    /// Median distance per node (N m; NaN with none counted).
    pub median_distance_nm: Vec<f64>,
    /// Fraction of agreeing poses per node.
    pub agreeing_fraction: Vec<f64>,
}

/// The summed force of one contact group, the table's nearest consistent one against ours.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ForceGroupComparison {
    /// E.g. `right toes`.
    pub group: String,
    /// Median of the group's summed force `[x, y, z]` under the table's torques (N).
    pub median_table_n: [f64; 3],
    /// Median of the same under our minimum-effort statics (N).
    pub median_ours_n: [f64; 3],
    /// Median of the difference, table minus ours, per component (N).
    pub median_difference_n: [f64; 3],
}

/// The summary of a [`TableConsistency`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConsistencySummary {
    /// Grid points of the table.
    pub poses: usize,
    /// Poses that enter the statistics.
    pub counted: usize,
    /// Poses without torques in the table.
    pub no_data: usize,
    /// Poses whose joint angles do not rest on toes and elbows.
    pub not_on_floor: usize,
    /// Checked poses left out because a joint is beyond its limits.
    pub beyond_limits: usize,
    /// Poses no contact forces can balance, or the solver did not finish.
    pub unsolved: usize,
    /// Range of the elbow distance the table's angles give (m) over the counted poses.
    pub elbow_distance_range_m: [f64; 2],
    /// The best convention's signs.
    pub best_signs: Vec<f64>,
    /// Its RMS and median distance (N m).
    pub best_rms_distance_nm: f64,
    /// Median distance under the best convention (N m).
    pub best_median_distance_nm: f64,
    /// The table's own convention's RMS distance (N m).
    pub own_rms_distance_nm: f64,
    /// RMS distance of the next-best convention (N m); `None` with one convention.
    pub next_best_rms_distance_nm: Option<f64>,
    /// The tolerance used for "agrees" (N m).
    pub tolerance_nm: f64,
    /// Fraction of counted poses whose distance is within the tolerance.
    pub agreeing_fraction: f64,
    /// Per torque column.
    pub joints: Vec<JointAgreement>,
    /// Along theta3, theta4 and alpha.
    pub axes: Vec<AxisProfile>,
    /// Per contact group (empty without our minimum-effort solution).
    pub forces: Vec<ForceGroupComparison>,
}

/// A group's summed force under the table's torques and under ours (N).
type ForcePair = ([f64; 3], [f64; 3]);

/// Summarises `consistency` with the agreement tolerance `tolerance_nm`.
pub fn summarize(
    consistency: &TableConsistency,
    grid: &crate::statics::grid::Grid3,
    tolerance_nm: f64,
) -> ConsistencySummary {
    let best = consistency.best;
    let counted: Vec<_> = consistency.poses.iter().filter(|p| p.counted()).collect();
    let count = |check: PoseCheck| {
        consistency
            .poses
            .iter()
            .filter(|p| p.check == check)
            .count()
    };
    let distances: Vec<f64> = counted
        .iter()
        .map(|p| p.conventions[best].distance_nm)
        .collect();
    let agrees = |d: f64| d <= tolerance_nm;
    let fraction = |hits: usize, total: usize| {
        if total == 0 {
            f64::NAN
        } else {
            hits as f64 / total as f64
        }
    };
    let mut ranked: Vec<f64> = consistency
        .scores
        .iter()
        .map(|s| s.rms_distance_nm)
        .collect();
    ranked.sort_by(f64::total_cmp);
    let best_signs = consistency.conventions[best].clone();
    let joints = consistency
        .joints
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let residuals: Vec<f64> = counted
                .iter()
                .map(|p| p.conventions[best].residuals_nm[k])
                .collect();
            let flip_margin_nm = consistency.searched.then(|| {
                let mut flipped = best_signs.clone();
                flipped[k] = -flipped[k];
                let other = consistency
                    .conventions
                    .iter()
                    .position(|c| *c == flipped)
                    .unwrap_or(best);
                consistency.scores[other].rms_distance_nm - consistency.scores[best].rms_distance_nm
            });
            let differences: Vec<f64> = counted
                .iter()
                .filter(|p| !p.min_effort_torques_nm.is_empty())
                .map(|p| best_signs[k] * p.table_torques_nm[k] - p.min_effort_torques_nm[k])
                .collect();
            JointAgreement {
                name: name.clone(),
                sign: best_signs[k],
                flip_margin_nm,
                rms_residual_nm: rms(&residuals),
                agreeing_fraction: fraction(
                    residuals.iter().filter(|r| agrees(r.abs())).count(),
                    residuals.len(),
                ),
                rms_difference_to_min_effort_nm: rms(&differences),
            }
        })
        .collect();
    let axes = (0..3)
        .map(|a| {
            let axis = grid.axes()[a];
            let mut counted_per = vec![0usize; axis.count];
            let mut per: Vec<Vec<f64>> = vec![Vec::new(); axis.count];
            for p in &counted {
                let (i, j, k) = grid.indices(p.index);
                let node = [i, j, k][a];
                counted_per[node] += 1;
                per[node].push(p.conventions[best].distance_nm);
            }
            AxisProfile {
                axis: AXIS_NAMES[a].to_string(),
                values_rad: (0..axis.count).map(|i| axis.value(i)).collect(),
                median_distance_nm: per.iter().map(|d| median(d)).collect(),
                agreeing_fraction: per
                    .iter()
                    .map(|d| fraction(d.iter().filter(|&&x| agrees(x)).count(), d.len()))
                    .collect(),
                counted: counted_per,
            }
        })
        .collect();
    let forces = consistency
        .contact_groups
        .iter()
        .filter(|_| counted.iter().any(|p| !p.min_effort_forces_n.is_empty()))
        .map(|(group, members)| {
            let sum = |forces: &[[f64; 3]]| {
                let mut total = [0.0; 3];
                for &m in members {
                    for (t, f) in total.iter_mut().zip(forces[m]) {
                        *t += f;
                    }
                }
                total
            };
            let pairs: Vec<ForcePair> = counted
                .iter()
                .filter(|p| !p.min_effort_forces_n.is_empty())
                .map(|p| {
                    (
                        sum(&p.conventions[best].forces_n),
                        sum(&p.min_effort_forces_n),
                    )
                })
                .collect();
            let component = |pick: &dyn Fn(&ForcePair) -> f64| {
                median(&pairs.iter().map(pick).collect::<Vec<_>>())
            };
            ForceGroupComparison {
                group: group.clone(),
                median_table_n: [0, 1, 2].map(|l| component(&|p| p.0[l])),
                median_ours_n: [0, 1, 2].map(|l| component(&|p| p.1[l])),
                median_difference_n: [0, 1, 2].map(|l| component(&|p| p.0[l] - p.1[l])),
            }
        })
        .collect();
    let elbow: Vec<f64> = counted.iter().map(|p| p.elbow_distance_m).collect();
    ConsistencySummary {
        poses: consistency.poses.len(),
        counted: counted.len(),
        no_data: count(PoseCheck::NoData),
        not_on_floor: count(PoseCheck::NotOnFloor),
        beyond_limits: consistency
            .poses
            .iter()
            .filter(|p| p.check == PoseCheck::Checked && !p.within_limits)
            .count(),
        unsolved: count(PoseCheck::PoseInfeasible) + count(PoseCheck::NotConverged),
        elbow_distance_range_m: [
            elbow.iter().copied().fold(f64::INFINITY, f64::min),
            elbow.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ],
        best_rms_distance_nm: consistency.scores[best].rms_distance_nm,
        best_median_distance_nm: consistency.scores[best].median_distance_nm,
        own_rms_distance_nm: consistency.scores[0].rms_distance_nm,
        next_best_rms_distance_nm: ranked.get(1).copied(),
        best_signs,
        tolerance_nm,
        agreeing_fraction: fraction(
            distances.iter().filter(|&&d| agrees(d)).count(),
            distances.len(),
        ),
        joints,
        axes,
        forces,
    }
}

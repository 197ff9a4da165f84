//! The inner loop of the gait cost: a trilinear interpolant of the cost's seven channels,
//! specialised for speed.
//!
//! Same values as [`GridInterpolator::evaluate_clamped`](crate::statics::interpolate) with the
//! trilinear method, up to rounding (the corner weights are formed once per query as products of
//! the axis fractions instead of nested linear interpolations, and the torques are pre-scaled by
//! the square roots of their cost weights; the difference is a few ulps):
//!
//! * per cell, the 8 corners' torques are stored together (256 bytes, one contiguous read per
//!   sample, no per-corner index arithmetic or bounds checks), scaled by `sqrt(w_i)` so the
//!   weighted sum of squares `sum_i w_i tau_i^2` is a plain sum of squares;
//! * the 8 corner weights are computed once per query and shared by every channel;
//! * a cell whose 8 corners all clear every indicator threshold (by 1e-9) is marked safe: no
//!   indicator can turn on inside it (trilinear values lie between the corners'), so only the
//!   torques are interpolated there. The other Ok cells keep their 8 corners' indicator channels
//!   (hip height, joint-limit margin, lowest body point, padded to 4) in a second per-cell table.
//!   The indicators are thus exactly those of the reference;
//! * the cell index is located with comparisons and the 2^52 rounding trick (no saturating float
//!   to integer conversion); a query outside the grid (or NaN) is clamped onto it, as
//!   `evaluate_clamped` does (the cost counts the range indicators itself);
//! * a cell whose 8 corners are not all Ok is reported as such and nothing is interpolated.
//!
//! Memory: 256 bytes per cell for the torques plus 256 per non-safe Ok cell (about 2.2 MB plus
//! up to as much again for the 20 x 18 x 24 cells of the seed's Table 1 grid); a gait touches a
//! few dozen cells, so the working set stays in cache.

use crate::statics::grid::Grid3;

/// Torque channels (the first four of the cost's channels).
pub(super) const TORQUES: usize = 4;
/// Indicator channels (hip height, limit margin, lowest point), padded to 4.
pub(super) const INDICATORS: usize = 4;
/// Whether a cell may be interpolated, and whether its indicator channels must be: a cell's
/// entry is [`CELL_NOT_OK`], [`CELL_SAFE`], or `CELL_CHECK + k` for the cell whose indicator
/// corners are `check_indicators[k]`.
const CELL_NOT_OK: u32 = 0;
const CELL_SAFE: u32 = 1;
const CELL_CHECK: u32 = 2;
/// Margin (m, rad) by which every corner of a "safe" cell clears each indicator threshold: far
/// above the rounding of a trilinear interpolation (a convex combination of the corners, so it
/// never goes below the smallest corner by more than a few ulps).
const SAFE_MARGIN: f64 = 1e-9;

/// Thresholds of the indicator channels: a channel value below its threshold turns the indicator
/// on (hip below the floor-contact height, limit margin or lowest point below `-tolerance`).
#[derive(Debug, Clone, Copy)]
pub(super) struct IndicatorThresholds {
    /// One per indicator channel; `-inf` for a channel that is not checked.
    pub(super) lowest_allowed: [f64; INDICATORS],
}

/// One axis, prepared for clamped location.
#[derive(Debug, Clone, Copy)]
struct ClampedAxis {
    min: f64,
    inverse_step: f64,
    /// `count - 1`, as a float: the largest fractional index.
    last_node: f64,
    /// `count - 2` as a float: the last cell.
    last_cell_float: f64,
    /// `count - 2`: the last cell.
    last_cell: u32,
}

/// 2^52: adding it to a float in `[0, 2^31)` leaves the nearest integer in the low 32 bits of
/// the sum's representation (one add and one move instead of the saturating `as` conversion).
const ROUND_TO_INTEGER: f64 = 4_503_599_627_370_496.0;

impl ClampedAxis {
    /// Cell and fraction of `x`, clamped onto the axis (NaN goes to the first node).
    #[inline(always)]
    fn locate(&self, x: f64) -> (usize, f64) {
        let t = (x - self.min) * self.inverse_step;
        // Written as comparisons (one maxsd / minsd each) rather than f64::max / f64::min, whose
        // NaN handling costs extra instructions: `t > 0` is false for NaN, so NaN lands on 0.
        let t = if t > 0.0 { t } else { 0.0 };
        let t = if t < self.last_node {
            t
        } else {
            self.last_node
        };
        // t is in [0, count - 1] here, far below 2^31 (the node count is checked in `new`):
        // the nearest integer, then one down if it is above t, is the floor.
        let nearest = (t + ROUND_TO_INTEGER).to_bits() as u32;
        let nearest_float = f64::from(nearest);
        let above = nearest_float > t;
        let floor = nearest - u32::from(above);
        let floor_float = if above {
            nearest_float - 1.0
        } else {
            nearest_float
        };
        // The last node belongs to the last cell (fraction 1).
        let i = floor.min(self.last_cell);
        let i_float = if floor_float < self.last_cell_float {
            floor_float
        } else {
            self.last_cell_float
        };
        (i as usize, t - i_float)
    }
}

/// A located query: its cell, its entry in `cells` and the 8 corner weights (in [`CORNERS`]
/// order).
#[derive(Debug, Clone, Copy)]
pub(super) struct Located {
    /// The cell index.
    cell: usize,
    /// The cell's entry in `cells`.
    entry: u32,
    /// The trilinear weights of the 8 corners.
    weights: [f64; 8],
}

/// The cost's channels on the grid, with per-cell flags (see the module documentation).
#[derive(Debug, Clone)]
pub(super) struct CostGrid {
    /// Per cell, the 8 corners' torques (in [`CORNERS`] order) scaled by the square root of
    /// their cost weights, so the weighted sum of squares is a plain sum of squares and each
    /// sample reads one contiguous 256-byte block.
    cell_torques: Vec<[[f64; TORQUES]; 8]>,
    /// The 8 corners' indicator channels of each cell that must check them (the others never
    /// read them), indexed by the cell's entry in `cells` minus [`CELL_CHECK`].
    check_indicators: Vec<[[f64; INDICATORS]; 8]>,
    /// Per cell, `(i3 * (n4 - 1) + i4) * (na - 1) + ia`: [`CELL_NOT_OK`] when a corner is not
    /// Ok, [`CELL_SAFE`] when every corner clears every indicator threshold by [`SAFE_MARGIN`]
    /// (so no indicator can turn on inside: trilinear values lie between the corners'), else
    /// [`CELL_CHECK`] plus the cell's index in `check_indicators`.
    cells: Vec<u32>,
    axes: [ClampedAxis; 3],
    /// Cell strides of theta3 and theta4 (alpha's is 1).
    cell_strides: [usize; 2],
}

/// Whether a located cell can be interpolated, and whether its indicators must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum CellState {
    /// A corner is not Ok: nothing can be interpolated.
    NotOk,
    /// No indicator can be on anywhere in the cell.
    Safe,
    /// The indicator channels must be interpolated.
    Check,
}

impl CostGrid {
    /// From `TORQUES + 3` values per node (`values[point * channels + channel]`: the torques,
    /// then the indicator channels), the Ok flags, the torque weights (>= 0) and the indicator
    /// thresholds. Needs at least 2 and fewer than 2^31 nodes per axis (the caller builds the
    /// `GridInterpolator` from the same data first, which checks the counts; a grid of 2^31
    /// nodes per axis could not be held in memory anyway).
    pub(super) fn new(
        grid: &Grid3,
        channels: usize,
        values: &[f64],
        ok: &[bool],
        weights: [f64; TORQUES],
        thresholds: IndicatorThresholds,
    ) -> Self {
        debug_assert!(channels > TORQUES && channels <= TORQUES + INDICATORS);
        let scale = weights.map(f64::sqrt);
        let mut torques = Vec::with_capacity(grid.len());
        let mut indicators = Vec::with_capacity(grid.len());
        for chunk in values.chunks_exact(channels) {
            let mut t = [0.0; TORQUES];
            for ((slot, value), scale) in t.iter_mut().zip(chunk).zip(scale) {
                *slot = scale * value;
            }
            torques.push(t);
            let mut i = [f64::INFINITY; INDICATORS];
            i[..channels - TORQUES].copy_from_slice(&chunk[TORQUES..]);
            indicators.push(i);
        }
        let axes = grid.axes().map(|axis| ClampedAxis {
            min: axis.min,
            inverse_step: 1.0 / axis.step,
            last_node: (axis.count - 1) as f64,
            last_cell_float: axis.count.saturating_sub(2) as f64,
            last_cell: u32::try_from(axis.count.saturating_sub(2)).unwrap_or(u32::MAX),
        });
        let (n3, n4, na) = (grid.theta3.count, grid.theta4.count, grid.alpha.count);
        let cell_count = n3.saturating_sub(1) * n4.saturating_sub(1) * na.saturating_sub(1);
        let mut cells = Vec::with_capacity(cell_count);
        let mut cell_torques = Vec::with_capacity(cell_count);
        let mut check_indicators = Vec::new();
        for c3 in 0..n3.saturating_sub(1) {
            for c4 in 0..n4.saturating_sub(1) {
                for ca in 0..na.saturating_sub(1) {
                    let mut all_ok = true;
                    let mut safe = true;
                    let mut corners = [[0.0; TORQUES]; 8];
                    let mut corner_indicators = [[0.0; INDICATORS]; 8];
                    for (((d3, d4, da), corner), corner_indicator) in CORNERS
                        .into_iter()
                        .zip(&mut corners)
                        .zip(&mut corner_indicators)
                    {
                        let index = grid.index(c3 + d3, c4 + d4, ca + da);
                        all_ok &= ok[index];
                        if ok[index] {
                            *corner = torques[index];
                        }
                        *corner_indicator = indicators[index];
                        for (value, lowest) in
                            indicators[index].iter().zip(thresholds.lowest_allowed)
                        {
                            // `!(a > b)` so that NaN is never safe.
                            safe &= *value > lowest + SAFE_MARGIN;
                        }
                    }
                    cell_torques.push(corners);
                    cells.push(match (all_ok, safe) {
                        (false, _) => CELL_NOT_OK,
                        (true, true) => CELL_SAFE,
                        (true, false) => {
                            check_indicators.push(corner_indicators);
                            // At most one entry per cell, and a grid has far fewer than 2^32 - 2
                            // cells (it is held in memory at 512 bytes a cell).
                            CELL_CHECK
                                + u32::try_from(check_indicators.len() - 1).unwrap_or(u32::MAX - 2)
                        }
                    });
                }
            }
        }
        CostGrid {
            cell_torques,
            check_indicators,
            cells,
            axes,
            cell_strides: [(n4 - 1) * (na - 1), na - 1],
        }
    }

    /// Locates `(theta3, theta4, alpha)`, clamped onto the grid, and says what its cell allows.
    #[inline(always)]
    pub(super) fn locate(&self, theta3: f64, theta4: f64, alpha: f64) -> (CellState, Located) {
        let (i3, f3) = self.axes[0].locate(theta3);
        let (i4, f4) = self.axes[1].locate(theta4);
        let (ia, fa) = self.axes[2].locate(alpha);
        let cell = i3 * self.cell_strides[0] + i4 * self.cell_strides[1] + ia;
        let entry = self.cells.get(cell).copied().unwrap_or(CELL_NOT_OK);
        let state = match entry {
            CELL_NOT_OK => CellState::NotOk,
            CELL_SAFE => CellState::Safe,
            _ => CellState::Check,
        };
        let (g3, g4, ga) = (1.0 - f3, 1.0 - f4, 1.0 - fa);
        let (w00, w01, w10, w11) = (g3 * g4, g3 * f4, f3 * g4, f3 * f4);
        let located = Located {
            cell,
            entry,
            weights: [
                w00 * ga,
                w00 * fa,
                w01 * ga,
                w01 * fa,
                w10 * ga,
                w10 * fa,
                w11 * ga,
                w11 * fa,
            ],
        };
        (state, located)
    }

    /// The weighted sum of squared torques `sum_i w_i tau_i^2` at a located query (a cell that
    /// is not [`CellState::NotOk`]; 0 for a cell index out of range, which `locate` never gives).
    #[inline(always)]
    pub(super) fn torque_square_sum(&self, located: &Located) -> f64 {
        let Some(corners) = self.cell_torques.get(located.cell) else {
            return 0.0;
        };
        let out = corner_sum(corners, located.weights);
        out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]
    }

    /// The indicator channels at a located query in a [`CellState::Check`] cell (`+inf` for
    /// any other cell, where none can be on).
    #[inline(always)]
    pub(super) fn indicators(&self, located: &Located) -> [f64; INDICATORS] {
        let Some(corners) = located
            .entry
            .checked_sub(CELL_CHECK)
            .and_then(|k| self.check_indicators.get(k as usize))
        else {
            return [f64::INFINITY; INDICATORS];
        };
        corner_sum(corners, located.weights)
    }
}

/// `sum_k weights[k] * corners[k]`, per lane.
#[inline(always)]
fn corner_sum<const N: usize>(corners: &[[f64; N]; 8], weights: [f64; 8]) -> [f64; N] {
    let mut out = [0.0; N];
    for (corner, w) in corners.iter().zip(weights) {
        for c in 0..N {
            out[c] += w * corner[c];
        }
    }
    out
}

/// The corner offsets `(d3, d4, da)` of a cell.
const CORNERS: [(usize, usize, usize); 8] = [
    (0, 0, 0),
    (0, 0, 1),
    (0, 1, 0),
    (0, 1, 1),
    (1, 0, 0),
    (1, 0, 1),
    (1, 1, 0),
    (1, 1, 1),
];

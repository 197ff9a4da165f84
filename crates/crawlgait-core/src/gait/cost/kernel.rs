//! The inner loop of the gait cost: a trilinear interpolant of the cost's seven channels,
//! specialised for speed.
//!
//! Same values as [`GridInterpolator::evaluate_clamped`](crate::statics::interpolate) with the
//! trilinear method, up to rounding (the corner weights are formed once per query as products of
//! the axis fractions instead of nested linear interpolations; the difference is a few ulps):
//!
//! * the torques of one grid point are stored together (4 values, 32 bytes), and apart the three
//!   indicator channels (hip height, joint-limit margin, lowest body point, padded to 4);
//! * the 8 corner weights are computed once per query and shared by every channel;
//! * a cell whose 8 corners all clear every indicator threshold (by 1e-9) is marked safe: no
//!   indicator can turn on inside it (trilinear values lie between the corners'), so only the
//!   torques are interpolated there and the indicator channels read `+inf`. The indicators are
//!   thus exactly those of the reference, and most cells of a feasible gait skip half the work;
//! * a query outside the grid (or NaN) is clamped onto it, as `evaluate_clamped` does (the cost
//!   counts the range indicators itself);
//! * a cell whose 8 corners are not all Ok is reported as such and nothing is interpolated.

use crate::statics::grid::Grid3;

/// Torque channels (the first four of the cost's channels).
pub(super) const TORQUES: usize = 4;
/// Indicator channels (hip height, limit margin, lowest point), padded to 4.
pub(super) const INDICATORS: usize = 4;
/// Whether a cell may be interpolated, and whether its indicator channels must be.
const CELL_NOT_OK: u8 = 0;
const CELL_SAFE: u8 = 1;
const CELL_CHECK: u8 = 2;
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
    /// `count - 2`: the last cell.
    last_cell: i32,
}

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
        // t is in [0, count - 1] here, so the i32 conversion is exact (truncation = floor); the
        // grid's node count is far below i32::MAX (checked in `new`).
        let i = t as i32;
        let i = if i < self.last_cell {
            i
        } else {
            self.last_cell
        };
        (i as usize, t - f64::from(i))
    }
}

/// A located query: its cell, the cell's first node and the 8 corner weights (in [`CORNERS`]
/// order).
#[derive(Debug, Clone, Copy)]
pub(super) struct Located {
    /// The cell index.
    cell: usize,
    /// The grid index of the cell's first corner.
    node: usize,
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
    /// Indicator channels per grid point.
    indicators: Vec<[f64; INDICATORS]>,
    /// Per cell, `(i3 * (n4 - 1) + i4) * (na - 1) + ia`: [`CELL_NOT_OK`] when a corner is not
    /// Ok, [`CELL_SAFE`] when every corner clears every indicator threshold by [`SAFE_MARGIN`]
    /// (so no indicator can turn on inside: trilinear values lie between the corners'), else
    /// [`CELL_CHECK`].
    cells: Vec<u8>,
    axes: [ClampedAxis; 3],
    /// Node strides of theta3 and theta4 (alpha's is 1).
    strides: [usize; 2],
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
            last_cell: i32::try_from(axis.count.saturating_sub(2)).unwrap_or(i32::MAX),
        });
        let (n3, n4, na) = (grid.theta3.count, grid.theta4.count, grid.alpha.count);
        let cell_count = n3.saturating_sub(1) * n4.saturating_sub(1) * na.saturating_sub(1);
        let mut cells = Vec::with_capacity(cell_count);
        let mut cell_torques = Vec::with_capacity(cell_count);
        for c3 in 0..n3.saturating_sub(1) {
            for c4 in 0..n4.saturating_sub(1) {
                for ca in 0..na.saturating_sub(1) {
                    let mut all_ok = true;
                    let mut safe = true;
                    let mut corners = [[0.0; TORQUES]; 8];
                    for ((d3, d4, da), corner) in CORNERS.into_iter().zip(&mut corners) {
                        let index = grid.index(c3 + d3, c4 + d4, ca + da);
                        all_ok &= ok[index];
                        if ok[index] {
                            *corner = torques[index];
                        }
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
                        (true, false) => CELL_CHECK,
                    });
                }
            }
        }
        CostGrid {
            cell_torques,
            indicators,
            cells,
            axes,
            strides: [n4 * na, na],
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
        let state = match self.cells.get(cell).copied().unwrap_or(CELL_NOT_OK) {
            CELL_SAFE => CellState::Safe,
            CELL_CHECK => CellState::Check,
            _ => CellState::NotOk,
        };
        let [s3, s4] = self.strides;
        let (g3, g4, ga) = (1.0 - f3, 1.0 - f4, 1.0 - fa);
        let (w00, w01, w10, w11) = (g3 * g4, g3 * f4, f3 * g4, f3 * f4);
        let located = Located {
            cell,
            node: i3 * s3 + i4 * s4 + ia,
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
        let mut out = [0.0; TORQUES];
        for (corner, w) in corners.iter().zip(located.weights) {
            for c in 0..TORQUES {
                out[c] += w * corner[c];
            }
        }
        out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]
    }

    /// The indicator channels at a located query in a [`CellState::Check`] cell (`+inf` if the
    /// cell index were out of range, which `locate` never gives).
    #[inline]
    pub(super) fn indicators(&self, located: &Located) -> [f64; INDICATORS] {
        let [s3, s4] = self.strides;
        let base = located.node;
        let Some(block) = self.indicators.get(base..base + s3 + s4 + 2) else {
            return [f64::INFINITY; INDICATORS];
        };
        let mut out = [0.0; INDICATORS];
        for ((d3, d4, da), w) in CORNERS.into_iter().zip(located.weights) {
            let corner = &block[d3 * s3 + d4 * s4 + da];
            for c in 0..INDICATORS {
                out[c] += w * corner[c];
            }
        }
        out
    }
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

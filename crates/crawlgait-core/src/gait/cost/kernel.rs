//! The inner loop of the gait cost: a trilinear interpolant of the cost's seven channels,
//! specialised for speed.
//!
//! Same values as [`GridInterpolator::evaluate_clamped`](crate::statics::interpolate) with the
//! trilinear method, up to rounding (the torques are evaluated as a polynomial in the cell's
//! fractions and pre-scaled by the square roots of their cost weights, the indicators from
//! corner weights formed as products of the axis fractions, where the reference nests linear
//! interpolations; the difference is a few ulps, 2e-15 relative in the torque cost at worst
//! over 20,000 random gaits on the V-REP table):
//!
//! * per cell, the torques are stored together (256 bytes, one contiguous read per sample, no
//!   per-corner index arithmetic or bounds checks), scaled by `sqrt(w_i)` so the weighted sum of
//!   squares `sum_i w_i tau_i^2` is a plain sum of squares, and as the 8 coefficients of their
//!   trilinear polynomial in the cell's fractions `(x, y, z)`, formed from the corners when the
//!   grid is built (`c0 + c1 x + c2 y + c3 z + c4 xy + c5 xz + c6 yz + c7 xyz`): a query forms
//!   4 products of its fractions instead of 8 corner weights (3 subtractions and 12 products),
//!   and adds 7 terms instead of 8. At a cell face the value is the corner's up to rounding,
//!   not exactly;
//! * the indicator channels, read only in cells that must check them, keep the corner form;
//! * a cell whose 8 corners all clear every indicator threshold (by 1e-9) is marked safe: no
//!   indicator can turn on inside it (trilinear values lie between the corners'), so only the
//!   torques are interpolated there. The other Ok cells keep their 8 corners' indicator channels
//!   (hip height, joint-limit margin, lowest body point, padded to 4) in a second per-cell table.
//!   The indicators are thus exactly those of the reference;
//! * the cell index is located with float comparisons and the 2^52 rounding trick (no branch,
//!   no saturating float to integer conversion, so a loop locating every sample of a gait
//!   vectorises); a query outside the grid (or NaN) is clamped onto it, as `evaluate_clamped`
//!   does (the cost counts the range indicators itself);
//! * a cell whose 8 corners are not all Ok is reported as such, and holds zero torques, so the
//!   torque cost of a whole gait is one pass without branches on the cell state.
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
}

/// 2^52: adding it to a float in `[0, 2^31)` rounds it to an integer, which the low 32 bits of
/// the sum's representation hold.
const ROUND_TO_INTEGER: f64 = 4_503_599_627_370_496.0;

impl ClampedAxis {
    /// Cell (an integer, as a float) and fraction of `x`, clamped onto the axis (NaN goes to
    /// the first node). Only float operations without branches, so that a loop over samples
    /// vectorises.
    #[inline(always)]
    fn locate(&self, x: f64) -> (f64, f64) {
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
        // adding and subtracting 2^52 rounds it to the nearest integer; one down if that is
        // above t gives the floor.
        let nearest = (t + ROUND_TO_INTEGER) - ROUND_TO_INTEGER;
        // (A subtraction of a masked 1 rather than a select, which SSE2 has no instruction for.)
        let floor = nearest - if nearest > t { 1.0 } else { 0.0 };
        // The last node belongs to the last cell (fraction 1).
        let i = if floor < self.last_cell_float {
            floor
        } else {
            self.last_cell_float
        };
        (i, t - i)
    }
}

/// A non-negative integer below 2^32 held in a float, as an integer: the low 32 bits of
/// `x + 2^52` (one add and one move instead of the saturating `as` conversion).
#[inline(always)]
fn float_to_index(x: f64) -> u32 {
    (x + ROUND_TO_INTEGER).to_bits() as u32
}

/// A located query: its cell's entry in `cells` and the 8 corner weights (in [`CORNERS`]
/// order).
#[derive(Debug, Clone, Copy)]
pub(super) struct Located {
    /// The cell's entry in `cells`.
    entry: u32,
    /// The trilinear weights of the 8 corners.
    weights: [f64; 8],
}

/// The cost's channels on the grid, with per-cell flags (see the module documentation).
#[derive(Debug, Clone)]
pub(super) struct CostGrid {
    /// Per cell, the 8 coefficients of the torques' trilinear polynomial (see
    /// [`monomial_coefficients`]), scaled by the square root of their cost weights, so the
    /// weighted sum of squares is a plain sum of squares and each sample reads one contiguous
    /// 256-byte block.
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
    /// Cell strides of theta3 and theta4 (alpha's is 1), as floats (exact: the cell count is
    /// far below 2^53).
    cell_strides: [f64; 2],
}

/// The located samples of one gait, one slot per sample (the fast path's scratch): each
/// sample's cell and its fractions along theta3, theta4 and alpha, and the list of samples
/// whose cell is not safe.
#[derive(Debug, Clone, Default)]
pub(super) struct SampleCells {
    cell: Vec<u32>,
    fractions: [Vec<f64>; 3],
    /// The samples whose cell is not [`CellState::Safe`], in sample order: the first
    /// `not_safe_count` slots, written by [`CostGrid::torque_cost`].
    not_safe: Vec<u32>,
    not_safe_count: usize,
}

impl SampleCells {
    /// Room for `samples` samples.
    pub(super) fn new(samples: usize) -> Self {
        SampleCells {
            cell: vec![0; samples],
            fractions: std::array::from_fn(|_| vec![0.0; samples]),
            not_safe: vec![0; samples],
            not_safe_count: 0,
        }
    }

    /// The samples whose cell is not [`CellState::Safe`], in sample order (as of the last
    /// [`CostGrid::torque_cost`]).
    pub(super) fn not_safe(&self) -> &[u32] {
        self.not_safe.get(..self.not_safe_count).unwrap_or(&[])
    }

    /// The number of sample slots.
    pub(super) fn len(&self) -> usize {
        self.cell.len()
    }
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
                    // A cell that is not Ok keeps zero torques, so that a loop over samples may
                    // add its (zero) contribution without a branch.
                    cell_torques.push(if all_ok {
                        monomial_coefficients(&corners)
                    } else {
                        [[0.0; TORQUES]; 8]
                    });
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
            cell_strides: [((n4 - 1) * (na - 1)) as f64, (na - 1) as f64],
        }
    }

    /// The cell (as a float) and the fractions of `(theta3, theta4, alpha)`, clamped onto the
    /// grid.
    #[inline(always)]
    fn cell_and_fractions(&self, theta3: f64, theta4: f64, alpha: f64) -> (f64, [f64; 3]) {
        let (i3, f3) = self.axes[0].locate(theta3);
        let (i4, f4) = self.axes[1].locate(theta4);
        let (ia, fa) = self.axes[2].locate(alpha);
        let cell = i3 * self.cell_strides[0] + i4 * self.cell_strides[1] + ia;
        (cell, [f3, f4, fa])
    }

    /// What the cell `cell` allows, with its entry in `cells` ([`CELL_NOT_OK`] for a cell out
    /// of range, which locating never gives).
    #[inline(always)]
    fn state(&self, cell: usize) -> (CellState, u32) {
        let entry = self.cells.get(cell).copied().unwrap_or(CELL_NOT_OK);
        let state = match entry {
            CELL_NOT_OK => CellState::NotOk,
            CELL_SAFE => CellState::Safe,
            _ => CellState::Check,
        };
        (state, entry)
    }

    /// Locates `(theta3, theta4, alpha)`, clamped onto the grid, and says what its cell allows.
    #[inline(always)]
    #[cfg(test)]
    pub(super) fn locate(
        &self,
        theta3: f64,
        theta4: f64,
        alpha: f64,
    ) -> (CellState, usize, [f64; 3], Located) {
        let (cell, fractions) = self.cell_and_fractions(theta3, theta4, alpha);
        let cell = float_to_index(cell) as usize;
        let (state, entry) = self.state(cell);
        let located = Located {
            entry,
            weights: corner_weights(fractions),
        };
        (state, cell, fractions, located)
    }

    /// Locates every sample `(theta3[k], theta4[k], alpha[k])` into `out` (the cells and
    /// fractions of `locate`, without reading the cell table: a loop the compiler vectorises).
    pub(super) fn locate_samples(&self, angles: [&[f64]; 3], out: &mut SampleCells) {
        let n = out.len();
        let (Some(theta3), Some(theta4), Some(alpha)) =
            (angles[0].get(..n), angles[1].get(..n), angles[2].get(..n))
        else {
            return;
        };
        let [f3, f4, fa] = &mut out.fractions;
        let (f3, f4, fa, cells) = (&mut f3[..n], &mut f4[..n], &mut fa[..n], &mut out.cell[..n]);
        for k in 0..n {
            let (cell, [g3, g4, ga]) = self.cell_and_fractions(theta3[k], theta4[k], alpha[k]);
            cells[k] = float_to_index(cell);
            f3[k] = g3;
            f4[k] = g4;
            fa[k] = ga;
        }
    }

    /// `sum_k quadrature[k] * c_tau(sample k)` over the located samples, in sample order: the
    /// same sum, bit for bit, as adding `torque_square_sum` of each sample whose
    /// cell is not [`CellState::NotOk`] (such a cell holds zero torques, so its sample adds
    /// +0). One pass without branches on the cell state (only bounds checks, always passed).
    /// As a side effect it lists the samples whose cell is not [`CellState::Safe`] in
    /// `samples` (see [`SampleCells::not_safe`]), replacing the previous gait's list.
    pub(super) fn torque_cost(&self, samples: &mut SampleCells, quadrature: &[f64]) -> f64 {
        let n = samples.len().min(quadrature.len());
        let [f3, f4, fa] = &samples.fractions;
        // Slices of one length, so the loop has no bounds checks.
        let (cells, quadrature) = (&samples.cell[..n], &quadrature[..n]);
        let (f3, f4, fa) = (&f3[..n], &f4[..n], &fa[..n]);
        // Cannot panic: every slot vector of a SampleCells has the length set in `new`, as for
        // `cell[..n]` above (a `get_mut(..n)` here measured 2% more instructions per evaluation).
        let not_safe = &mut samples.not_safe[..n];
        let mut not_safe_count = 0;
        let mut total = 0.0;
        for k in 0..n {
            let cell = cells[k] as usize;
            // Written unconditionally, kept only if the cell is not safe (no branch on the
            // state); the count never passes k, so the slot exists. `k as u32` is exact: the
            // cost model has far fewer than 2^32 samples (`CostModel::new` allocates per sample).
            if let Some(slot) = not_safe.get_mut(not_safe_count) {
                *slot = k as u32;
            }
            not_safe_count += usize::from(self.cells.get(cell) != Some(&CELL_SAFE));
            let Some(corners) = self.cell_torques.get(cell) else {
                continue;
            };
            let out = polynomial(corners, [f3[k], f4[k], fa[k]]);
            total += quadrature[k]
                * (out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
        }
        samples.not_safe_count = not_safe_count;
        total
    }

    /// What the cell of located sample `k` allows, and the sample as `locate` gives
    /// it (its corner weights are formed only for a [`CellState::Check`] cell, the only one
    /// whose indicators are read; `None` for `k` out of range).
    #[inline(always)]
    pub(super) fn sample(&self, samples: &SampleCells, k: usize) -> Option<(CellState, Located)> {
        let cell = *samples.cell.get(k)? as usize;
        let (state, entry) = self.state(cell);
        let weights = if state == CellState::Check {
            corner_weights(
                samples
                    .fractions
                    .each_ref()
                    .map(|f| f.get(k).copied().unwrap_or(0.0)),
            )
        } else {
            [0.0; 8]
        };
        Some((state, Located { entry, weights }))
    }

    /// The weighted sum of squared torques `sum_i w_i tau_i^2` at the fractions `fractions` of
    /// cell `cell` (a cell that is not [`CellState::NotOk`]; 0 for a cell index out of range,
    /// which `locate` never gives).
    #[inline(always)]
    #[cfg(test)]
    pub(super) fn torque_square_sum(&self, cell: usize, fractions: [f64; 3]) -> f64 {
        let Some(coefficients) = self.cell_torques.get(cell) else {
            return 0.0;
        };
        let out = polynomial(coefficients, fractions);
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

/// The trilinear weights of the 8 corners (in [`CORNERS`] order) at fractions
/// `[f3, f4, fa]`.
#[inline(always)]
fn corner_weights([f3, f4, fa]: [f64; 3]) -> [f64; 8] {
    let (g3, g4, ga) = (1.0 - f3, 1.0 - f4, 1.0 - fa);
    let (w00, w01, w10, w11) = (g3 * g4, g3 * f4, f3 * g4, f3 * f4);
    [
        w00 * ga,
        w00 * fa,
        w01 * ga,
        w01 * fa,
        w10 * ga,
        w10 * fa,
        w11 * ga,
        w11 * fa,
    ]
}

/// The coefficients of the trilinear interpolant of `corners` (in [`CORNERS`] order) as a
/// polynomial in the fractions `(x, y, z)` along theta3, theta4 and alpha: `[c0, cx, cy, cz,
/// cxy, cxz, cyz, cxyz]`, per lane, for [`polynomial`]. Equal to the corner form at every point
/// up to rounding (the coefficients are differences of the corners).
fn monomial_coefficients<const N: usize>(corners: &[[f64; N]; 8]) -> [[f64; N]; 8] {
    let mut c = [[0.0; N]; 8];
    for lane in 0..N {
        let v = corners.map(|corner| corner[lane]);
        // v[d3 * 4 + d4 * 2 + da], as CORNERS orders them.
        let (v000, v001, v010, v011) = (v[0], v[1], v[2], v[3]);
        let (v100, v101, v110, v111) = (v[4], v[5], v[6], v[7]);
        let terms = [
            v000,
            v100 - v000,
            v010 - v000,
            v001 - v000,
            (v110 - v100) - (v010 - v000),
            (v101 - v100) - (v001 - v000),
            (v011 - v010) - (v001 - v000),
            ((v111 - v110) - (v101 - v100)) - ((v011 - v010) - (v001 - v000)),
        ];
        for (slot, term) in c.iter_mut().zip(terms) {
            slot[lane] = term;
        }
    }
    c
}

/// The trilinear polynomial with coefficients `c` (from [`monomial_coefficients`]) at the
/// fractions `[x, y, z]`, per lane: `c0 + cx x + cy y + cz z + cxy xy + cxz xz + cyz yz +
/// cxyz xyz`, added left to right.
#[inline(always)]
fn polynomial<const N: usize>(c: &[[f64; N]; 8], [x, y, z]: [f64; 3]) -> [f64; N] {
    let xy = x * y;
    let monomials = [x, y, z, xy, x * z, y * z, xy * z];
    let mut out = c[0];
    for (coefficient, m) in c[1..].iter().zip(monomials) {
        for lane in 0..N {
            out[lane] += m * coefficient[lane];
        }
    }
    out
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

#[cfg(test)]
mod tests {
    use super::{CORNERS, corner_sum, corner_weights, monomial_coefficients, polynomial};
    use proptest::prelude::*;

    /// Exact equality (these hand-solved values are dyadic, so no rounding is involved).
    fn assert_same(a: f64, b: f64, what: &str) {
        assert_eq!(a.to_bits(), b.to_bits(), "{what}: {a} vs {b}");
    }

    /// 8 corners of 4 lanes from 32 values.
    fn corners_from(values: &[f64]) -> [[f64; 4]; 8] {
        std::array::from_fn(|k| std::array::from_fn(|lane| values[4 * k + lane]))
    }

    #[test]
    fn the_polynomial_of_a_hand_solved_cell() {
        // Lane 0: v = 1 + 2x + 3y + 4z + 5xy + 6xz + 7yz + 8xyz at the corners, so the
        // coefficients are exactly 1..=8; lane 1: a constant; lanes 2, 3: x and xyz alone.
        let corners = CORNERS.map(|(d3, d4, da)| {
            let (x, y, z) = (d3 as f64, d4 as f64, da as f64);
            [
                1.0 + 2.0 * x
                    + 3.0 * y
                    + 4.0 * z
                    + 5.0 * x * y
                    + 6.0 * x * z
                    + 7.0 * y * z
                    + 8.0 * x * y * z,
                -2.5,
                x,
                x * y * z,
            ]
        });
        let c = monomial_coefficients(&corners);
        for (k, coefficient) in c.iter().enumerate() {
            assert_same(
                coefficient[0],
                (k + 1) as f64,
                &format!("coefficient {k} lane 0"),
            );
            assert_same(
                coefficient[1],
                if k == 0 { -2.5 } else { 0.0 },
                &format!("coefficient {k} lane 1"),
            );
            assert_same(
                coefficient[2],
                if k == 1 { 1.0 } else { 0.0 },
                &format!("coefficient {k} lane 2"),
            );
            assert_same(
                coefficient[3],
                if k == 7 { 1.0 } else { 0.0 },
                &format!("coefficient {k} lane 3"),
            );
        }
        let [v, constant, x, xyz] = polynomial(&c, [0.5, 0.25, 0.75]);
        let expected = 1.0 + 1.0 + 0.75 + 3.0 + 0.625 + 2.25 + 1.3125 + 8.0 * 0.5 * 0.25 * 0.75;
        assert_same(v, expected, "v");
        assert_same(constant, -2.5, "constant");
        assert_same(x, 0.5, "x");
        assert_same(xyz, 0.5 * 0.25 * 0.75, "xyz");
    }

    proptest! {
        /// The polynomial form is the trilinear interpolant of the corners: equal to the corner
        /// form up to rounding everywhere in the cell, and to each corner at the corners.
        #[test]
        fn the_polynomial_equals_the_corner_form(
            values in prop::collection::vec(-100.0..100.0_f64, 32),
            fractions in prop::array::uniform3(0.0..=1.0_f64),
        ) {
            let corners = corners_from(&values);
            let c = monomial_coefficients(&corners);
            let scale = values.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            let by_corners = corner_sum(&corners, corner_weights(fractions));
            for (p, q) in polynomial(&c, fractions).iter().zip(by_corners) {
                prop_assert!((p - q).abs() <= 64.0 * f64::EPSILON * scale, "{p} vs {q}");
            }
            for ((d3, d4, da), corner) in CORNERS.into_iter().zip(&corners) {
                let at = polynomial(&c, [d3 as f64, d4 as f64, da as f64]);
                for (p, q) in at.iter().zip(corner) {
                    prop_assert!((p - q).abs() <= 64.0 * f64::EPSILON * scale, "{p} vs {q}");
                }
            }
        }
    }
}

//! Eq 4.28, `[tau2, tau3, tau4, tau5] = jointTorques(theta3, theta4, alpha)`: interpolation of
//! the pseudo-static torque table.
//!
//! [`GridInterpolator`] copies the chosen torque channels of a [`TorqueTable`] into one dense
//! array (channels contiguous per grid point, alpha fastest) and evaluates them allocation-free:
//!
//! * [`InterpolationMethod::Trilinear`]: the 8 corners of the cell. Reproduces exactly every
//!   function `sum c_ijk x^i y^j z^k` with `i, j, k <= 1` (trilinear functions).
//! * [`InterpolationMethod::Tricubic`]: tensor-product cubic convolution (Catmull-Rom, Keys 1981,
//!   parameter a = -1/2) on 4 x 4 x 4 nodes. At the first and last cell of an axis the missing
//!   outer node is replaced by Keys' boundary extrapolation `p[-1] = 3 p[0] - 3 p[1] + p[2]`
//!   (likewise at the top), i.e. the stencil becomes one-sided over the 3 edge nodes. The result
//!   interpolates the nodes, is C1 in the interior, and reproduces exactly every polynomial of
//!   degree <= 2 in each variable (triquadratics), edge cells included; cubics are not
//!   reproduced. Needs at least 4 nodes per axis.
//!
//! Never extrapolates: a query outside the grid (beyond a 1e-12 rad end tolerance) is an
//! [`EvaluationFailure::OutsideGrid`]. Poses whose status is not `Ok` are not interpolated
//! through: a query whose cell stencil (the 8 corners, or the tricubic 4 x 4 x 4 / edge 3-node
//! window) contains a non-Ok pose returns [`EvaluationFailure::NotOk`], even where that pose's
//! weight happens to be zero. The stencil that serves a query is the cell given by
//! [`crate::statics::grid::GridAxis::locate`] (a query exactly on an interior node uses the cell
//! above it). [`GridInterpolator::evaluate_clamped`] is the variant for cost functions that
//! count outside samples as violations.

use serde::{Deserialize, Serialize};

use super::grid::{AXIS_NAMES, Grid3, LOCATE_END_TOLERANCE};
use super::table::TorqueTable;
use crate::{Error, Result};

/// How to interpolate between grid nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum InterpolationMethod {
    /// 8-corner trilinear interpolation (C0).
    #[default]
    Trilinear,
    /// Catmull-Rom cubic convolution with Keys' one-sided edges (C1, reproduces quadratics).
    Tricubic,
}

/// A query outside the grid: which axis, the value and the axis range (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutsideGrid {
    /// The axis name: `theta3`, `theta4` or `alpha`.
    pub axis: &'static str,
    /// The queried value, radians (may be NaN).
    pub value: f64,
    /// The axis' first node, radians.
    pub min: f64,
    /// The axis' last node, radians.
    pub max: f64,
}

/// Why [`GridInterpolator::evaluate_into`] returned no values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EvaluationFailure {
    /// The query lies outside the grid.
    OutsideGrid(OutsideGrid),
    /// The query's cell stencil contains a pose whose status is not `Ok`.
    NotOk {
        /// The queried `[theta3, theta4, alpha]`, radians.
        point: [f64; 3],
    },
    /// `out` does not have one slot per channel.
    OutputLength {
        /// The number of channels.
        expected: usize,
        /// `out.len()`.
        actual: usize,
    },
}

impl std::fmt::Display for EvaluationFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EvaluationFailure::OutsideGrid(o) => write!(
                f,
                "{} = {} rad is outside the torque table [{}, {}] rad",
                o.axis, o.value, o.min, o.max
            ),
            EvaluationFailure::NotOk { point } => write!(
                f,
                "torque table cell at (theta3, theta4, alpha) = {point:?} rad touches a pose that is not ok"
            ),
            EvaluationFailure::OutputLength { expected, actual } => {
                write!(f, "output has {actual} slots for {expected} channels")
            }
        }
    }
}

impl std::error::Error for EvaluationFailure {}

impl From<EvaluationFailure> for Error {
    fn from(failure: EvaluationFailure) -> Self {
        match failure {
            EvaluationFailure::OutsideGrid(o) => Error::OutOfRange {
                field: o.axis.to_string(),
                value: o.value,
                min: o.min,
                max: o.max,
                unit: "rad",
            },
            EvaluationFailure::NotOk { point } => Error::invalid_parameter(
                "torque table query (theta3, theta4, alpha)",
                format!("{point:?} rad"),
                "the cell touches a pose that is not ok",
            ),
            EvaluationFailure::OutputLength { expected, actual } => Error::Dimension {
                what: "torque interpolation output".to_string(),
                expected,
                actual,
            },
        }
    }
}

/// What [`GridInterpolator::evaluate_clamped`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ClampedEvaluation {
    /// The query was outside the grid (or NaN) and was clamped onto it.
    pub outside: bool,
    /// The (clamped) query's stencil touches a non-Ok pose: `out` was filled with NaN.
    pub not_ok: bool,
}

/// One axis prepared for fast location.
#[derive(Clone, Copy, Debug)]
struct FastAxis {
    min: f64,
    inverse_step: f64,
    max: f64,
    lowest: f64,
    highest: f64,
    count: usize,
}

impl FastAxis {
    /// Cell index and fraction, or `None` outside (NaN included).
    #[inline(always)]
    fn locate(&self, x: f64) -> Option<(usize, f64)> {
        if !(x >= self.lowest && x <= self.highest) {
            return None;
        }
        let last_cell = self.count - 2;
        let t = ((x - self.min) * self.inverse_step).max(0.0);
        let i = (t as usize).min(last_cell);
        Some((i, (t - i as f64).min(1.0)))
    }
}

/// A dense interpolant of some torque channels of a table (eq 4.28).
#[derive(Clone, Debug)]
pub struct GridInterpolator {
    grid: Grid3,
    channels: usize,
    /// `values[point * channels + channel]`, 0 at non-Ok points (never read: see `cell_ok`).
    values: Vec<f64>,
    channel_names: Vec<String>,
    method: InterpolationMethod,
    axes: [FastAxis; 3],
    /// Strides of the value array, in f64s, for theta3, theta4, alpha.
    strides: [usize; 3],
    /// Per cell (`(i3 * (n4 - 1) + i4) * (na - 1) + ia`): whether every stencil pose is Ok.
    cell_ok: Vec<bool>,
}

impl TorqueTable {
    /// An interpolant of the torque columns `names` (in that order) with `method`.
    pub fn interpolator(
        &self,
        names: &[&str],
        method: InterpolationMethod,
    ) -> Result<GridInterpolator> {
        self.validate()?;
        let columns = names
            .iter()
            .map(|n| self.torque_index(n))
            .collect::<Result<Vec<_>>>()?;
        let mut values = Vec::with_capacity(self.poses.len() * columns.len());
        let mut ok = Vec::with_capacity(self.poses.len());
        for pose in &self.poses {
            ok.push(pose.status.is_ok());
            for &c in &columns {
                values.push(if pose.status.is_ok() {
                    pose.torques_nm[c]
                } else {
                    0.0
                });
            }
        }
        let names = names.iter().map(|s| s.to_string()).collect();
        GridInterpolator::new(self.grid, names, values, &ok, method)
    }
}

impl GridInterpolator {
    /// An interpolant from raw values: `values[point * channels + channel]` in grid index order,
    /// `ok[point]` whether that point may be used. Values at Ok points must be finite; each axis
    /// needs at least 2 nodes (trilinear) or 4 (tricubic).
    pub fn new(
        grid: Grid3,
        channel_names: Vec<String>,
        values: Vec<f64>,
        ok: &[bool],
        method: InterpolationMethod,
    ) -> Result<Self> {
        let channels = channel_names.len();
        if channels == 0 {
            return Err(Error::invalid_parameter(
                "interpolator channels",
                "[]",
                "name at least one channel",
            ));
        }
        let points = grid.len();
        for (what, expected, actual) in [
            ("interpolator values", points * channels, values.len()),
            ("interpolator ok flags", points, ok.len()),
        ] {
            if expected != actual {
                return Err(Error::Dimension {
                    what: what.to_string(),
                    expected,
                    actual,
                });
            }
        }
        for (i, chunk) in values.chunks_exact(channels).enumerate() {
            if ok[i] {
                for (value, name) in chunk.iter().zip(&channel_names) {
                    crate::error::ensure_finite_with(|| format!("grid point {i} {name}"), *value)?;
                }
            }
        }
        let needed = match method {
            InterpolationMethod::Trilinear => 2,
            InterpolationMethod::Tricubic => 4,
        };
        let mut axes = [FastAxis {
            min: 0.0,
            inverse_step: 0.0,
            max: 0.0,
            lowest: 0.0,
            highest: 0.0,
            count: 0,
        }; 3];
        for ((fast, axis), name) in axes.iter_mut().zip(grid.axes()).zip(AXIS_NAMES) {
            if axis.count < needed {
                return Err(Error::invalid_parameter(
                    format!("{name} axis node count"),
                    axis.count,
                    format!("{method:?} interpolation needs at least {needed} nodes per axis"),
                ));
            }
            *fast = FastAxis {
                min: axis.min,
                inverse_step: 1.0 / axis.step,
                max: axis.max(),
                lowest: axis.min - LOCATE_END_TOLERANCE,
                highest: axis.max() + LOCATE_END_TOLERANCE,
                count: axis.count,
            };
        }
        let (n3, n4, na) = (grid.theta3.count, grid.theta4.count, grid.alpha.count);
        let strides = [n4 * na * channels, na * channels, channels];
        let mut cell_ok = Vec::with_capacity((n3 - 1) * (n4 - 1) * (na - 1));
        for c3 in 0..n3 - 1 {
            for c4 in 0..n4 - 1 {
                for ca in 0..na - 1 {
                    let r3 = stencil_nodes(method, c3, n3);
                    let r4 = stencil_nodes(method, c4, n4);
                    let ra = stencil_nodes(method, ca, na);
                    let all = r3.clone().all(|i3| {
                        r4.clone()
                            .all(|i4| ra.clone().all(|ia| ok[grid.index(i3, i4, ia)]))
                    });
                    cell_ok.push(all);
                }
            }
        }
        Ok(GridInterpolator {
            grid,
            channels,
            values,
            channel_names,
            method,
            axes,
            strides,
            cell_ok,
        })
    }

    /// The grid.
    pub fn grid(&self) -> &Grid3 {
        &self.grid
    }

    /// The number of channels (values per evaluation).
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The channel (joint) names, in output order.
    pub fn channel_names(&self) -> &[String] {
        &self.channel_names
    }

    /// The interpolation method.
    pub fn method(&self) -> InterpolationMethod {
        self.method
    }

    /// Interpolates every channel at `(theta3, theta4, alpha)` (radians) into `out` (one slot per
    /// channel, N m). Allocation-free.
    #[inline]
    pub fn evaluate_into(
        &self,
        theta3: f64,
        theta4: f64,
        alpha: f64,
        out: &mut [f64],
    ) -> std::result::Result<(), EvaluationFailure> {
        if out.len() != self.channels {
            return Err(EvaluationFailure::OutputLength {
                expected: self.channels,
                actual: out.len(),
            });
        }
        let point = [theta3, theta4, alpha];
        let locate = |k: usize| {
            self.axes[k].locate(point[k]).ok_or_else(|| {
                EvaluationFailure::OutsideGrid(OutsideGrid {
                    axis: AXIS_NAMES[k],
                    value: point[k],
                    min: self.axes[k].min,
                    max: self.axes[k].max,
                })
            })
        };
        let cells = [locate(0)?, locate(1)?, locate(2)?];
        let [(i3, _), (i4, _), (ia, _)] = cells;
        let cell = (i3 * (self.axes[1].count - 1) + i4) * (self.axes[2].count - 1) + ia;
        if !self.cell_ok[cell] {
            return Err(EvaluationFailure::NotOk { point });
        }
        match self.method {
            InterpolationMethod::Trilinear => self.trilinear(cells, out),
            InterpolationMethod::Tricubic => self.tricubic(cells, out),
        }
        Ok(())
    }

    /// Like [`GridInterpolator::evaluate_into`], but a query outside the grid (or NaN) is clamped
    /// onto the nearest grid face (NaN to the axis minimum) and flagged `outside` instead of
    /// failing. If the stencil touches a non-Ok pose, `out` is filled with NaN and `not_ok` is set.
    /// With a wrong `out` length nothing is written and both flags are set.
    pub fn evaluate_clamped(
        &self,
        theta3: f64,
        theta4: f64,
        alpha: f64,
        out: &mut [f64],
    ) -> ClampedEvaluation {
        let mut point = [theta3, theta4, alpha];
        let mut outside = false;
        for (x, axis) in point.iter_mut().zip(self.grid.axes()) {
            let clamped = if x.is_nan() {
                axis.min
            } else {
                x.clamp(axis.min, axis.max())
            };
            if x.is_nan() || (*x - clamped).abs() > LOCATE_END_TOLERANCE {
                outside = true;
            }
            *x = clamped;
        }
        match self.evaluate_into(point[0], point[1], point[2], out) {
            Ok(()) => ClampedEvaluation {
                outside,
                not_ok: false,
            },
            Err(EvaluationFailure::OutputLength { .. }) => ClampedEvaluation {
                outside: true,
                not_ok: true,
            },
            Err(_) => {
                out.fill(f64::NAN);
                ClampedEvaluation {
                    outside,
                    not_ok: true,
                }
            }
        }
    }

    /// Eq 4.28: the channels at `(theta3, theta4, alpha)` as a new vector (allocates; use
    /// [`GridInterpolator::evaluate_into`] in loops).
    pub fn joint_torques(&self, theta3: f64, theta4: f64, alpha: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.channels];
        self.evaluate_into(theta3, theta4, alpha, &mut out)?;
        Ok(out)
    }

    #[inline(always)]
    fn trilinear(&self, cells: [(usize, f64); 3], out: &mut [f64]) {
        let [(i3, f3), (i4, f4), (ia, fa)] = cells;
        let [s3, s4, sa] = self.strides;
        let base = i3 * s3 + i4 * s4 + ia * sa;
        let block = &self.values[base..base + s3 + s4 + sa + self.channels];
        for (c, slot) in out.iter_mut().enumerate() {
            let lerp = |o: usize| {
                let v0 = block[o + c];
                v0 + fa * (block[o + sa + c] - v0)
            };
            let v00 = lerp(0);
            let v01 = lerp(s4);
            let v10 = lerp(s3);
            let v11 = lerp(s3 + s4);
            let v0 = v00 + f4 * (v01 - v00);
            let v1 = v10 + f4 * (v11 - v10);
            *slot = v0 + f3 * (v1 - v0);
        }
    }

    fn tricubic(&self, cells: [(usize, f64); 3], out: &mut [f64]) {
        let mut starts = [0usize; 3];
        let mut weights = [[0.0; 4]; 3];
        for k in 0..3 {
            (starts[k], weights[k]) = cubic_stencil(cells[k].0, cells[k].1, self.axes[k].count);
        }
        let [s3, s4, sa] = self.strides;
        out.fill(0.0);
        for (j3, w3) in weights[0].iter().enumerate() {
            for (j4, w4) in weights[1].iter().enumerate() {
                let w34 = w3 * w4;
                if w34 == 0.0 {
                    continue;
                }
                let row = (starts[0] + j3) * s3 + (starts[1] + j4) * s4 + starts[2] * sa;
                for (ja, wa) in weights[2].iter().enumerate() {
                    let w = w34 * wa;
                    let at = row + ja * sa;
                    for (slot, value) in out.iter_mut().zip(&self.values[at..at + self.channels]) {
                        *slot += w * value;
                    }
                }
            }
        }
    }
}

/// Catmull-Rom weights of the nodes `i-1, i, i+1, i+2` at fraction `f` of cell `i`.
#[inline]
fn catmull_rom_weights(f: f64) -> [f64; 4] {
    let f2 = f * f;
    let f3 = f2 * f;
    [
        0.5 * (-f3 + 2.0 * f2 - f),
        0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
        0.5 * (-3.0 * f3 + 4.0 * f2 + f),
        0.5 * (f3 - f2),
    ]
}

/// The first node and the 4 weights of the cubic stencil of cell `i` (of an axis with `count >=
/// 4` nodes) at fraction `f`, with Keys' boundary nodes folded into the edge nodes.
#[inline]
fn cubic_stencil(i: usize, f: f64, count: usize) -> (usize, [f64; 4]) {
    let [wm, w0, w1, w2] = catmull_rom_weights(f);
    if i == 0 {
        // p[-1] = 3 p[0] - 3 p[1] + p[2]
        (0, [w0 + 3.0 * wm, w1 - 3.0 * wm, w2 + wm, 0.0])
    } else if i + 2 == count {
        // p[n] = 3 p[n-1] - 3 p[n-2] + p[n-3]; the stencil starts at n-4.
        (count - 4, [0.0, wm + w2, w0 - 3.0 * w2, w1 + 3.0 * w2])
    } else {
        (i - 1, [wm, w0, w1, w2])
    }
}

/// The nodes of an axis that the stencil of cell `i` reads.
fn stencil_nodes(method: InterpolationMethod, i: usize, count: usize) -> std::ops::Range<usize> {
    match method {
        InterpolationMethod::Trilinear => i..i + 2,
        InterpolationMethod::Tricubic if i == 0 => 0..3,
        InterpolationMethod::Tricubic if i + 2 == count => count - 3..count,
        InterpolationMethod::Tricubic => i - 1..i + 3,
    }
}

#[cfg(test)]
mod tests;

//! The passes of [`CostModel::evaluate`] over a gait's samples, and their scratch.
//!
//! Each pass is a short loop over the samples (the angles, the range test, locating on the grid,
//! the torque cost, the indicators of cells that are not safe), so the compiler keeps each in
//! registers and vectorises the arithmetic ones; one loop doing everything per sample was
//! latency-bound (measured: locating alone cost 0.74 us of 2.2 us per evaluation).

use super::kernel;
use super::{CostBreakdown, CostModel, INDICATOR_TOLERANCE, RANGE_TOLERANCE, Sums, Violations};
use crate::gait::spline::{AnglesAndRates, GaitParameterization, Parameterization};
use crate::{Error, Result};

/// The weights of a cubic parameterisation at the sample times, stored by term (column `j`
/// holds term `j`'s weight at every sample), so that forming one angle at every sample is a loop
/// over samples the compiler vectorises. Sample `s` of an angle with coefficients `c` is
/// `values[0][s] c[0] + values[1][s] c[1] + values[2][s] c[2] + values[3][s] c[3]`, summed left to
/// right as [`dot4`](crate::gait::spline::dot4) does, so the angles are bit-identical to
/// [`Parameterization::sample_into`]'s.
#[derive(Debug, Clone, Default)]
pub(super) struct SampleWeights {
    values: [Vec<f64>; 4],
    rates: [Vec<f64>; 4],
}

impl SampleWeights {
    /// The weights of `parameterization` at `times` (empty unless it is one cubic per angle).
    pub(super) fn new(parameterization: &GaitParameterization, times: &[f64]) -> Self {
        let mut weights = SampleWeights::default();
        let Some(per_sample) = times
            .iter()
            .map(|&t| parameterization.cubic_weights(t))
            .collect::<Option<Vec<_>>>()
        else {
            return weights;
        };
        for w in per_sample {
            for j in 0..4 {
                weights.values[j].push(w.values[j]);
                weights.rates[j].push(w.rates[j]);
            }
        }
        weights
    }

    /// Whether there is one weight per sample of `count`.
    fn covers(&self, count: usize) -> bool {
        self.values[0].len() == count
    }
}

/// `out[a][s] = columns[0][s] c[a][0] + columns[1][s] c[a][1] + columns[2][s] c[a][2] +
/// columns[3][s] c[a][3]`, left to right, for every sample `s` of each of the `A` outputs `a`
/// (one loop, so the columns are read once for all outputs).
#[inline(always)]
fn combine_columns<const A: usize>(
    columns: &[Vec<f64>; 4],
    c: [&[f64; 4]; A],
    out: [&mut [f64]; A],
) {
    let n = out.iter().map(|o| o.len()).min().unwrap_or(0);
    let (Some(w0), Some(w1), Some(w2), Some(w3)) = (
        columns[0].get(..n),
        columns[1].get(..n),
        columns[2].get(..n),
        columns[3].get(..n),
    ) else {
        return;
    };
    let mut out = out.map(|o| &mut o[..n]);
    for s in 0..n {
        // Read once: the outputs arrive in an array, which carries no `noalias`, so as far as
        // the compiler knows the stores below could alias the columns.
        let w = [w0[s], w1[s], w2[s], w3[s]];
        for (o, c) in out.iter_mut().zip(c) {
            o[s] = w[0] * c[0] + w[1] * c[1] + w[2] * c[2] + w[3] * c[3];
        }
    }
}

/// Scratch of [`CostModel::evaluate`]: one slot per sample time, reused across evaluations.
#[derive(Debug, Clone)]
pub struct CostScratch {
    /// Angles and rates per sample, for the piecewise parameterisations and the reference.
    pub(super) samples: Vec<AnglesAndRates>,
    /// theta3, theta4 and alpha (rad) per sample.
    pub(super) angles: [Vec<f64>; 3],
    /// d alpha / dt (rad/s) per sample.
    pub(super) alpha_rate: Vec<f64>,
    /// The samples' cells on the table's grid.
    cells: kernel::SampleCells,
}

impl CostScratch {
    pub(super) fn new(samples: usize) -> Self {
        CostScratch {
            samples: vec![([0.0; 3], [0.0; 3]); samples],
            angles: std::array::from_fn(|_| vec![0.0; samples]),
            alpha_rate: vec![0.0; samples],
            cells: kernel::SampleCells::new(samples),
        }
    }

    /// The number of sample slots.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there are no sample slots (never, for a scratch from [`CostModel::scratch`]).
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
}

impl CostModel {
    /// Scratch for [`CostModel::evaluate`] and [`CostModel::evaluate_reference`].
    pub fn scratch(&self) -> CostScratch {
        CostScratch::new(self.times.len())
    }

    /// The breakdown of the gait with parameters `params`. Allocation-free (`scratch` is from
    /// [`CostModel::scratch`]); equal to [`CostModel::evaluate_reference`] up to rounding.
    ///
    /// In passes over the samples, each a short loop (see `cost/kernel.rs`):
    /// 1. the angles and alpha's rate at every sample (for [`Seed12`](crate::gait::spline::Seed12)
    ///    and [`Code9`](crate::gait::spline::Code9) from cubic weights precomputed at the sample
    ///    times, bit-identical to [`Parameterization::sample_into`]);
    /// 2. whether any range or rate indicator is on anywhere (an infeasible candidate);
    /// 3. every sample located on the grid;
    /// 4. the torque cost, one pass without branches, which also lists the samples whose cell
    ///    is not safe;
    /// 5. the indicators: of the listed samples, or, if a range or rate indicator is on
    ///    somewhere, of every sample.
    ///
    /// The same bits as taking every sample on its own through every test, in the order of
    /// [`CostModel::evaluate_reference`] (unit-tested against that per-sample path): the same
    /// per-sample values, added in the same order.
    pub fn evaluate(&self, params: &[f64], scratch: &mut CostScratch) -> Result<CostBreakdown> {
        let n = self.times.len();
        if scratch.len() != n {
            return Err(Error::Dimension {
                what: "cost scratch (one slot per sample time)".to_string(),
                expected: n,
                actual: scratch.len(),
            });
        }
        ensure_finite_parameters(params)?;
        self.sample_angles(params, scratch)?;
        let [theta3, theta4, alpha] = &scratch.angles;
        let angles = [theta3.as_slice(), theta4.as_slice(), alpha.as_slice()];
        let any_range = self.any_range_indicator(angles, &scratch.alpha_rate);
        let cells = &mut scratch.cells;
        self.fast.locate_samples(angles, cells);
        // Also lists the samples whose cell is not safe, for the indicators below.
        let mut sums = Sums {
            torque_cost: self.fast.torque_cost(cells, &self.quadrature),
            ..Sums::default()
        };
        if any_range {
            for (k, &weight) in self.quadrature.iter().enumerate() {
                let Some((state, located)) = self.fast.sample(cells, k) else {
                    break;
                };
                // (Every sample has its angles: the scratch was checked to have n slots.)
                let (excess, violated) = match angles_at(angles, k) {
                    Some(sample) => self.add_range_indicators(
                        &mut sums.violations,
                        sample,
                        scratch.alpha_rate.get(k).copied().unwrap_or(f64::NAN),
                        weight,
                    ),
                    None => (0.0, false),
                };
                if state == kernel::CellState::Safe && !violated {
                    continue;
                }
                self.finish_sample(&mut sums, state, &located, weight, excess, violated);
            }
        } else {
            // With no range or rate indicator on anywhere, every excess starts at zero, as in
            // the per-sample path, and a safe cell has nothing to add: only the samples in
            // cells that are not safe, in sample order.
            for &k in cells.not_safe() {
                let k = k as usize;
                let (Some((state, located)), Some(&weight)) =
                    (self.fast.sample(cells, k), self.quadrature.get(k))
                else {
                    break;
                };
                self.finish_sample(&mut sums, state, &located, weight, 0.0, false);
            }
        }
        Ok(self.breakdown(sums.torque_cost, sums.violations, sums.measure))
    }

    /// [`CostModel::evaluate`] one sample at a time, with every indicator: what the passes are
    /// tested against.
    #[cfg(test)]
    pub(super) fn evaluate_per_sample(
        &self,
        angles: [&[f64]; 3],
        alpha_rate: &[f64],
    ) -> CostBreakdown {
        let mut sums = Sums::default();
        let [theta3, theta4, alpha] = angles;
        for ((((&t3, &t4), &a), &rate), &weight) in theta3
            .iter()
            .zip(theta4)
            .zip(alpha)
            .zip(alpha_rate)
            .zip(&self.quadrature)
        {
            self.add_sample(&mut sums, [t3, t4, a], rate, weight);
        }
        self.breakdown(sums.torque_cost, sums.violations, sums.measure)
    }

    /// Pass 1 of [`CostModel::evaluate`]: the angles and alpha's rate at every sample time.
    pub(super) fn sample_angles(&self, params: &[f64], scratch: &mut CostScratch) -> Result<()> {
        let n = self.times.len();
        match self.parameterization.cubic_coefficients(params)? {
            Some(c) if self.sample_weights.covers(n) => {
                let [theta3, theta4, alpha] = &mut scratch.angles;
                combine_columns(
                    &self.sample_weights.values,
                    [&c[0], &c[1], &c[2]],
                    [theta3, theta4, alpha],
                );
                combine_columns(
                    &self.sample_weights.rates,
                    [&c[2]],
                    [&mut scratch.alpha_rate],
                );
            }
            _ => {
                self.parameterization
                    .sample_into(params, &self.times, &mut scratch.samples)?;
                for (k, (angles, rates)) in scratch.samples.iter().enumerate() {
                    for (column, &value) in scratch.angles.iter_mut().zip(angles) {
                        column[k] = value;
                    }
                    scratch.alpha_rate[k] = rates[2];
                }
            }
        }
        Ok(())
    }

    /// Pass 2 of [`CostModel::evaluate`]: whether any sample has a range or rate indicator on
    /// (or a NaN angle or rate), by the tests of [`CostModel::add_range_indicators`].
    pub(super) fn any_range_indicator(&self, angles: [&[f64]; 3], alpha_rate: &[f64]) -> bool {
        let tol = RANGE_TOLERANCE;
        let [theta3, theta4, alpha] = angles;
        let mut any = false;
        for (((&t3, &t4), &a), &rate) in theta3.iter().zip(theta4).zip(alpha).zip(alpha_rate) {
            let [e3, e4, ea] = self.range_excesses([t3, t4, a]);
            let inside = (e3 <= tol) & (e4 <= tol) & (ea <= tol) & (rate < 0.0);
            any |= !inside;
        }
        any
    }

    /// How far theta3, theta4 and alpha lie beyond their ranges (rad; negative inside, NaN for
    /// a NaN angle): what both the range test of pass 2 and [`CostModel::add_range_indicators`]
    /// compare with the tolerance.
    #[inline(always)]
    fn range_excesses(&self, [t3, t4, a]: [f64; 3]) -> [f64; 3] {
        let [[t3_low, t3_high], [t4_low, t4_high]] = self.table_ranges_rad;
        let [a_low, a_high] = self.alpha_range;
        // `if x > y { x } else { y }` equals f64::max here (both operands are NaN together).
        let larger = |x: f64, y: f64| if x > y { x } else { y };
        [
            larger(t3_low - t3, t3 - t3_high),
            larger(t4_low - t4, t4 - t4_high),
            larger(a_low - a, a - a_high),
        ]
    }

    /// One sample of [`CostModel::evaluate_per_sample`]: the same indicators, in the same order,
    /// as [`CostModel::evaluate_reference`].
    #[cfg(test)]
    fn add_sample(&self, sums: &mut Sums, angles: [f64; 3], alpha_rate: f64, weight: f64) {
        let [t3, t4, a] = angles;
        let (excess, violated) =
            self.add_range_indicators(&mut sums.violations, angles, alpha_rate, weight);
        let (state, cell, fractions, located) = self.fast.locate(t3, t4, a);
        if state != kernel::CellState::NotOk {
            sums.torque_cost += weight * self.fast.torque_square_sum(cell, fractions);
        }
        self.finish_sample(sums, state, &located, weight, excess, violated);
    }

    /// The range and rate indicators of one sample (the tests of [`CostModel::evaluate_reference`],
    /// in its order): adds their times to `v`, and returns the sample's excess so far and
    /// whether one is on.
    #[inline(always)]
    fn add_range_indicators(
        &self,
        v: &mut Violations,
        angles: [f64; 3],
        alpha_rate: f64,
        weight: f64,
    ) -> (f64, bool) {
        let tol = RANGE_TOLERANCE;
        let [e3, e4, ea] = self.range_excesses(angles);
        let mut excess = 0.0;
        let mut violated = false;
        // One branch for the usual case (no range or rate indicator on).
        if (e3 > tol) | (e4 > tol) | (ea > tol) | (alpha_rate >= 0.0) {
            if e3 > tol {
                v.theta3_range_s += weight;
                excess += e3;
            }
            if e4 > tol {
                v.theta4_range_s += weight;
                excess += e4;
            }
            if ea > tol {
                v.alpha_range_s += weight;
                excess += ea;
            }
            if alpha_rate >= 0.0 {
                v.alpha_rate_s += weight;
                excess += alpha_rate + 1e-3;
            }
            violated = true;
        }
        (excess, violated)
    }

    /// The end of one sample: the indicators its cell decides (no torque for a cell that is not
    /// Ok; hip height, joint limits and body in the floor for a cell that must check them),
    /// added to the sample's `excess` and `violated` so far (from its range and rate
    /// indicators), then the sample's term of the violation measure.
    #[inline(always)]
    fn finish_sample(
        &self,
        sums: &mut Sums,
        state: kernel::CellState,
        located: &kernel::Located,
        weight: f64,
        mut excess: f64,
        mut violated: bool,
    ) {
        let v = &mut sums.violations;
        match state {
            kernel::CellState::NotOk => {
                v.no_torque_s += weight;
                excess += 1.0;
                violated = true;
            }
            kernel::CellState::Safe => {}
            kernel::CellState::Check => {
                let [hip, margin, lowest, _] = self.fast.indicators(located);
                let below = self.hip_threshold_m - hip;
                if below > 0.0 {
                    v.hip_height_s += weight;
                    excess += below;
                    violated = true;
                }
                if self.settings.joint_limits && margin < -INDICATOR_TOLERANCE {
                    v.joint_limits_s += weight;
                    excess -= margin;
                    violated = true;
                }
                if lowest < -crate::kinematics::feasibility::FLOOR_TOLERANCE_M {
                    v.body_in_floor_s += weight;
                    excess -= lowest;
                    violated = true;
                }
            }
        }
        if violated {
            sums.measure += weight * excess;
        }
    }
}

/// The angles of sample `k` (`None` past the end).
#[inline(always)]
fn angles_at([theta3, theta4, alpha]: [&[f64]; 3], k: usize) -> Option<[f64; 3]> {
    Some([*theta3.get(k)?, *theta4.get(k)?, *alpha.get(k)?])
}

/// [`Error::NonFinite`] for the first parameter that is NaN or infinite: a NaN angle would be
/// clamped onto the grid's first node and, with no range indicator able to see it, scored as a
/// feasible gait.
pub(super) fn ensure_finite_parameters(params: &[f64]) -> Result<()> {
    match params.iter().position(|p| !p.is_finite()) {
        Some(k) => Err(Error::NonFinite {
            field: format!("gait parameter {k}"),
            value: params[k],
        }),
        None => Ok(()),
    }
}

//! Spline parameterisations of the closed-chain phase: the triplet of curves
//! `[theta3(t), theta4(t), alpha(t)]` over `t` in `[0, T]` (seed section 4.3).
//!
//! A [`Parameterization`] maps a parameter vector (what the optimiser searches) to the three
//! curves, with bounds and optional linear equalities for the optimiser. Three kinds:
//!
//! * [`Seed12`]: the seed's "12 triplet parameters (4 parameters for each cubic spline)": one
//!   cubic per angle in Bernstein (Bezier) form, parameters = its 4 control values. alpha's first
//!   and last control values (parameters 8 and 11) are pinned: their bounds are
//!   `[alpha_start, alpha_start]` and `[alpha_end, alpha_end]`, they appear in the linear
//!   equalities, and [`Parameterization::evaluate`] ignores them and uses the fields, so alpha
//!   starts and ends exactly on `alpha_start_rad` / `alpha_end_rad` whatever the optimiser sends.
//! * [`Code9`]: the original thesis code's (griswaldbrooks/naocrawl_sim, `PK_GA/optimize_crawl.m`):
//!   `q(u) = c3 u^3 + c2 u^2 + c1 u + q(0)` with normalised time `u = t / T`, the start values
//!   pinned (fields), 9 parameters in the code's order `[alpha c3, c2, c1, theta3 c3, c2, c1,
//!   theta4 c3, c2, c1]`, bounds +-2 (the code's), and 3 linear equalities
//!   `c3 + c2 + c1 = q(T) - q(0)` tying the end values: `alpha(T) = alpha_end`, `theta3(T) =
//!   theta3(0)`, `theta4(T) = theta4(0)`; 6 free dimensions. The equalities are the optimiser's
//!   to satisfy; evaluation does not enforce them.
//! * [`NaturalSpline`]: a natural cubic spline (zero second derivative at both ends) through `K`
//!   knot values per angle at the uniform times `t_k = k T / (K - 1)`; parameters `[theta3 at
//!   t_0..t_{K-1}, theta4 at t_0..t_{K-1}, alpha at t_1..t_{K-2}]` (3K - 2): alpha's first and
//!   last knots are pinned to the fields and are not parameters.
//!
//! Angles are radians, rates rad/s, times seconds. Evaluation is allocation-free; outside
//! `[0, T]` the end polynomials continue (no clamping). Parameters are not checked for finiteness.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::units::deg_to_rad;
use crate::{Error, Result};

/// `([theta3, theta4, alpha] rad, [d theta3/dt, d theta4/dt, d alpha/dt] rad/s)`.
pub type AnglesAndRates = ([f64; 3], [f64; 3]);

/// The most knots a [`NaturalSpline`] may have (its evaluation uses fixed-size stack arrays).
pub const MAX_KNOTS: usize = 64;

/// The default alpha at t = 0: -30 deg (seed section 4.3.1).
pub fn default_alpha_start_rad() -> f64 {
    deg_to_rad(-30.0)
}

/// The default alpha at t = T: -90 deg.
pub fn default_alpha_end_rad() -> f64 {
    deg_to_rad(-90.0)
}

/// The default theta3 bounds: the seed's Table 1 range, -5..45 deg.
pub fn default_theta3_range_rad() -> [f64; 2] {
    [deg_to_rad(-5.0), deg_to_rad(45.0)]
}

/// The default theta4 bounds: the seed's Table 1 range, -30..15 deg.
pub fn default_theta4_range_rad() -> [f64; 2] {
    [deg_to_rad(-30.0), deg_to_rad(15.0)]
}

/// A map from a parameter vector to the curves `[theta3(t), theta4(t), alpha(t)]`.
pub trait Parameterization {
    /// The length of the parameter vector.
    fn dimension(&self) -> usize;

    /// Lower and upper bounds per parameter (radians; equal bounds mark a pinned parameter).
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);

    /// Linear equalities `A x = b` the parameters must satisfy, if any.
    fn linear_equalities(&self) -> Option<(DMatrix<f64>, DVector<f64>)>;

    /// The phase duration T, s.
    fn duration_s(&self) -> f64;

    /// Checks the settings (finite angles, T > 0, knot count...).
    fn validate(&self) -> Result<()>;

    /// The parameters of the seed's nominal gait: theta3 and theta4 held at the given values
    /// (radians), alpha linear from start to end. [`Code9`] ignores the arguments: its start
    /// values are its fields.
    fn nominal_parameters(&self, theta3: f64, theta4: f64) -> Vec<f64>;

    /// Angles and rates at time `t`, s. Allocation-free.
    fn evaluate(&self, params: &[f64], t: f64) -> Result<AnglesAndRates>;

    /// Angles and rates at each of `times` into `out` (same length). Allocation-free; any
    /// per-parameter-vector preparation is done once.
    fn sample_into(&self, params: &[f64], times: &[f64], out: &mut [AnglesAndRates]) -> Result<()>;
}

fn check_dimension(what: &str, expected: usize, params: &[f64]) -> Result<()> {
    if params.len() == expected {
        Ok(())
    } else {
        Err(Error::Dimension {
            what: format!("{what} parameters"),
            expected,
            actual: params.len(),
        })
    }
}

fn check_samples(times: &[f64], out: &[AnglesAndRates]) -> Result<()> {
    if times.len() == out.len() {
        Ok(())
    } else {
        Err(Error::Dimension {
            what: "spline samples (one output per time)".to_string(),
            expected: times.len(),
            actual: out.len(),
        })
    }
}

fn check_common(
    alpha_start: f64,
    alpha_end: f64,
    duration: f64,
    ranges: &[(&str, [f64; 2])],
) -> Result<()> {
    crate::error::ensure_finite("alpha_start_rad", alpha_start)?;
    crate::error::ensure_finite("alpha_end_rad", alpha_end)?;
    crate::error::ensure_finite("duration_s", duration)?;
    if duration <= 0.0 {
        return Err(Error::invalid_parameter(
            "duration_s",
            duration,
            "must be positive",
        ));
    }
    for (name, [lo, hi]) in ranges {
        crate::error::ensure_finite(name, *lo)?;
        crate::error::ensure_finite(name, *hi)?;
        if lo > hi {
            return Err(Error::invalid_parameter(
                *name,
                format!("[{lo}, {hi}]"),
                "lower bound above upper",
            ));
        }
    }
    Ok(())
}

fn alpha_range(start: f64, end: f64) -> [f64; 2] {
    [start.min(end), start.max(end)]
}

/// The seed's 12-parameter triplet of Bezier cubics (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Seed12 {
    /// alpha(0), rad (pinned).
    pub alpha_start_rad: f64,
    /// alpha(T), rad (pinned).
    pub alpha_end_rad: f64,
    /// T, s.
    pub duration_s: f64,
    /// Bounds of theta3's control values, rad (a Bezier curve stays inside its control values).
    pub theta3_range_rad: [f64; 2],
    /// Bounds of theta4's control values, rad.
    pub theta4_range_rad: [f64; 2],
}

impl Default for Seed12 {
    fn default() -> Self {
        Seed12 {
            alpha_start_rad: default_alpha_start_rad(),
            alpha_end_rad: default_alpha_end_rad(),
            duration_s: 1.0,
            theta3_range_rad: default_theta3_range_rad(),
            theta4_range_rad: default_theta4_range_rad(),
        }
    }
}

/// The weights of one cubic curve's four coefficients at one time: the angle is
/// `dot4(&values, &c)` and its rate `dot4(&rates, &c)` (rad/s) for the coefficients `c` of
/// [`GaitParameterization::cubic_coefficients`]. [`Seed12`] and [`Code9`] evaluate through these
/// weights, so weights computed once per sample time (the cost model does) give bit-identical
/// angles and rates to [`Parameterization::sample_into`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicWeights {
    /// Weights of the angle.
    pub values: [f64; 4],
    /// Weights of the rate (per second: the duration is folded in).
    pub rates: [f64; 4],
}

/// `w[0] c[0] + w[1] c[1] + w[2] c[2] + w[3] c[3]`, summed left to right (the one rounding
/// order every cubic evaluation uses).
#[inline(always)]
pub fn dot4(w: &[f64; 4], c: &[f64; 4]) -> f64 {
    w[0] * c[0] + w[1] * c[1] + w[2] * c[2] + w[3] * c[3]
}

/// Bernstein weights of a Bezier cubic at `u = t / duration` (values, and slopes per second).
#[inline]
fn bezier_weights(t: f64, duration: f64) -> CubicWeights {
    let u = t / duration;
    let v = 1.0 - u;
    CubicWeights {
        values: [v * v * v, 3.0 * u * v * v, 3.0 * u * u * v, u * u * u],
        rates: [
            -3.0 * v * v / duration,
            3.0 * v * (v - 2.0 * u) / duration,
            3.0 * u * (2.0 * v - u) / duration,
            3.0 * u * u / duration,
        ],
    }
}

/// Monomial weights `[1, u, u^2, u^3]` at `u = t / duration` (values, and slopes per second).
#[inline]
fn monomial_weights(t: f64, duration: f64) -> CubicWeights {
    let u = t / duration;
    CubicWeights {
        values: [1.0, u, u * u, u * u * u],
        rates: [
            0.0,
            1.0 / duration,
            2.0 * u / duration,
            3.0 * u * u / duration,
        ],
    }
}

/// Angles and rates from the per-angle coefficients and the weights at one time.
#[inline(always)]
pub fn cubic_sample(coefficients: &[[f64; 4]; 3], w: &CubicWeights) -> AnglesAndRates {
    let mut angles = [0.0; 3];
    let mut rates = [0.0; 3];
    for k in 0..3 {
        angles[k] = dot4(&w.values, &coefficients[k]);
        rates[k] = dot4(&w.rates, &coefficients[k]);
    }
    (angles, rates)
}

impl Seed12 {
    /// The control values of `[theta3, theta4, alpha]` (alpha's ends from the fields).
    #[inline]
    fn coefficients(&self, p: &[f64]) -> [[f64; 4]; 3] {
        [
            [p[0], p[1], p[2], p[3]],
            [p[4], p[5], p[6], p[7]],
            [self.alpha_start_rad, p[9], p[10], self.alpha_end_rad],
        ]
    }

    #[inline]
    fn evaluate_unchecked(&self, p: &[f64], t: f64) -> AnglesAndRates {
        cubic_sample(&self.coefficients(p), &bezier_weights(t, self.duration_s))
    }
}

impl Parameterization for Seed12 {
    fn dimension(&self) -> usize {
        12
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let [a_lo, a_hi] = alpha_range(self.alpha_start_rad, self.alpha_end_rad);
        let mut lower = Vec::with_capacity(12);
        let mut upper = Vec::with_capacity(12);
        for [lo, hi] in [self.theta3_range_rad, self.theta4_range_rad] {
            lower.extend([lo; 4]);
            upper.extend([hi; 4]);
        }
        lower.extend([self.alpha_start_rad, a_lo, a_lo, self.alpha_end_rad]);
        upper.extend([self.alpha_start_rad, a_hi, a_hi, self.alpha_end_rad]);
        (lower, upper)
    }

    fn linear_equalities(&self) -> Option<(DMatrix<f64>, DVector<f64>)> {
        let mut a = DMatrix::zeros(2, 12);
        a[(0, 8)] = 1.0;
        a[(1, 11)] = 1.0;
        Some((
            a,
            DVector::from_vec(vec![self.alpha_start_rad, self.alpha_end_rad]),
        ))
    }

    fn duration_s(&self) -> f64 {
        self.duration_s
    }

    fn validate(&self) -> Result<()> {
        check_common(
            self.alpha_start_rad,
            self.alpha_end_rad,
            self.duration_s,
            &[
                ("theta3_range_rad", self.theta3_range_rad),
                ("theta4_range_rad", self.theta4_range_rad),
            ],
        )
    }

    fn nominal_parameters(&self, theta3: f64, theta4: f64) -> Vec<f64> {
        let (a0, a1) = (self.alpha_start_rad, self.alpha_end_rad);
        let mut p = vec![theta3; 4];
        p.extend([theta4; 4]);
        // Equally spaced control values give a linear Bezier curve.
        p.extend([a0, a0 + (a1 - a0) / 3.0, a0 + 2.0 * (a1 - a0) / 3.0, a1]);
        p
    }

    fn evaluate(&self, params: &[f64], t: f64) -> Result<AnglesAndRates> {
        check_dimension("Seed12", 12, params)?;
        Ok(self.evaluate_unchecked(params, t))
    }

    fn sample_into(&self, params: &[f64], times: &[f64], out: &mut [AnglesAndRates]) -> Result<()> {
        check_dimension("Seed12", 12, params)?;
        check_samples(times, out)?;
        for (slot, &t) in out.iter_mut().zip(times) {
            *slot = self.evaluate_unchecked(params, t);
        }
        Ok(())
    }
}

/// The original thesis code's 9-coefficient cubics (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Code9 {
    /// alpha(0), rad (pinned).
    pub alpha_start_rad: f64,
    /// alpha(T), rad (tied by an equality).
    pub alpha_end_rad: f64,
    /// theta3(0) = theta3(T), rad; the code's 0.28798 (16.5 deg).
    pub theta3_start_rad: f64,
    /// theta4(0) = theta4(T), rad; the code's 0.47996 (27.5 deg, outside the Table 1 range).
    pub theta4_start_rad: f64,
    /// T, s.
    pub duration_s: f64,
    /// Every coefficient lies in `[-bound, bound]`, rad; the code's 2.
    pub coefficient_bound_rad: f64,
}

impl Default for Code9 {
    fn default() -> Self {
        Code9 {
            alpha_start_rad: default_alpha_start_rad(),
            alpha_end_rad: default_alpha_end_rad(),
            theta3_start_rad: deg_to_rad(16.5),
            theta4_start_rad: deg_to_rad(27.5),
            duration_s: 1.0,
            coefficient_bound_rad: 2.0,
        }
    }
}

impl Code9 {
    /// The monomial coefficients `[q(0), c1, c2, c3]` of `[theta3, theta4, alpha]`.
    #[inline]
    fn coefficients(&self, p: &[f64]) -> [[f64; 4]; 3] {
        // Output order [theta3, theta4, alpha]; parameter blocks [alpha, theta3, theta4], each
        // [c3, c2, c1].
        [
            [self.theta3_start_rad, p[5], p[4], p[3]],
            [self.theta4_start_rad, p[8], p[7], p[6]],
            [self.alpha_start_rad, p[2], p[1], p[0]],
        ]
    }

    #[inline]
    fn evaluate_unchecked(&self, p: &[f64], t: f64) -> AnglesAndRates {
        cubic_sample(&self.coefficients(p), &monomial_weights(t, self.duration_s))
    }
}

impl Parameterization for Code9 {
    fn dimension(&self) -> usize {
        9
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (
            vec![-self.coefficient_bound_rad; 9],
            vec![self.coefficient_bound_rad; 9],
        )
    }

    fn linear_equalities(&self) -> Option<(DMatrix<f64>, DVector<f64>)> {
        let mut a = DMatrix::zeros(3, 9);
        for row in 0..3 {
            for column in 0..3 {
                a[(row, 3 * row + column)] = 1.0;
            }
        }
        let b = DVector::from_vec(vec![self.alpha_end_rad - self.alpha_start_rad, 0.0, 0.0]);
        Some((a, b))
    }

    fn duration_s(&self) -> f64 {
        self.duration_s
    }

    fn validate(&self) -> Result<()> {
        check_common(
            self.alpha_start_rad,
            self.alpha_end_rad,
            self.duration_s,
            &[],
        )?;
        crate::error::ensure_finite("theta3_start_rad", self.theta3_start_rad)?;
        crate::error::ensure_finite("theta4_start_rad", self.theta4_start_rad)?;
        crate::error::ensure_finite("coefficient_bound_rad", self.coefficient_bound_rad)?;
        if self.coefficient_bound_rad <= 0.0 {
            return Err(Error::invalid_parameter(
                "coefficient_bound_rad",
                self.coefficient_bound_rad,
                "must be positive",
            ));
        }
        Ok(())
    }

    fn nominal_parameters(&self, _theta3: f64, _theta4: f64) -> Vec<f64> {
        let mut p = vec![0.0; 9];
        p[2] = self.alpha_end_rad - self.alpha_start_rad;
        p
    }

    fn evaluate(&self, params: &[f64], t: f64) -> Result<AnglesAndRates> {
        check_dimension("Code9", 9, params)?;
        Ok(self.evaluate_unchecked(params, t))
    }

    fn sample_into(&self, params: &[f64], times: &[f64], out: &mut [AnglesAndRates]) -> Result<()> {
        check_dimension("Code9", 9, params)?;
        check_samples(times, out)?;
        for (slot, &t) in out.iter_mut().zip(times) {
            *slot = self.evaluate_unchecked(params, t);
        }
        Ok(())
    }
}

mod natural;
pub use natural::NaturalSpline;

/// Any of the three parameterisations, for configuration files (`kind = "seed12" | "code9" |
/// "natural_spline"`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GaitParameterization {
    /// [`Seed12`].
    Seed12(Seed12),
    /// [`Code9`].
    Code9(Code9),
    /// [`NaturalSpline`].
    NaturalSpline(NaturalSpline),
}

impl GaitParameterization {
    fn inner(&self) -> &dyn Parameterization {
        match self {
            GaitParameterization::Seed12(p) => p,
            GaitParameterization::Code9(p) => p,
            GaitParameterization::NaturalSpline(p) => p,
        }
    }
}

impl GaitParameterization {
    /// The cubic weights at time `t` (s), for the parameterisations that are one cubic per angle
    /// ([`Seed12`], [`Code9`]); `None` for [`NaturalSpline`] (piecewise).
    pub fn cubic_weights(&self, t: f64) -> Option<CubicWeights> {
        match self {
            GaitParameterization::Seed12(s) => Some(bezier_weights(t, s.duration_s)),
            GaitParameterization::Code9(c) => Some(monomial_weights(t, c.duration_s)),
            GaitParameterization::NaturalSpline(_) => None,
        }
    }

    /// The per-angle coefficients of `params` that [`GaitParameterization::cubic_weights`]
    /// weigh (checks the length); `None` for [`NaturalSpline`].
    pub fn cubic_coefficients(&self, params: &[f64]) -> Result<Option<[[f64; 4]; 3]>> {
        match self {
            GaitParameterization::Seed12(s) => {
                check_dimension("Seed12", 12, params)?;
                Ok(Some(s.coefficients(params)))
            }
            GaitParameterization::Code9(c) => {
                check_dimension("Code9", 9, params)?;
                Ok(Some(c.coefficients(params)))
            }
            GaitParameterization::NaturalSpline(_) => Ok(None),
        }
    }
}

impl Parameterization for GaitParameterization {
    fn dimension(&self) -> usize {
        self.inner().dimension()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.inner().bounds()
    }
    fn linear_equalities(&self) -> Option<(DMatrix<f64>, DVector<f64>)> {
        self.inner().linear_equalities()
    }
    fn duration_s(&self) -> f64 {
        self.inner().duration_s()
    }
    fn validate(&self) -> Result<()> {
        self.inner().validate()
    }
    fn nominal_parameters(&self, theta3: f64, theta4: f64) -> Vec<f64> {
        self.inner().nominal_parameters(theta3, theta4)
    }
    fn evaluate(&self, params: &[f64], t: f64) -> Result<AnglesAndRates> {
        self.inner().evaluate(params, t)
    }
    fn sample_into(&self, params: &[f64], times: &[f64], out: &mut [AnglesAndRates]) -> Result<()> {
        self.inner().sample_into(params, times, out)
    }
}

#[cfg(test)]
mod tests;

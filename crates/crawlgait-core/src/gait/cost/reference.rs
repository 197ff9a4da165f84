//! The straightforward evaluation of the cost, the reference the fast passes are tested against.

use super::{
    CHANNELS, CostBreakdown, CostModel, CostScratch, HIP, INDICATOR_TOLERANCE, LIMIT_MARGIN,
    LOWEST, Violations,
};
use crate::Result;
use crate::gait::spline::Parameterization;

impl CostModel {
    /// The same breakdown as [`CostModel::evaluate`], computed the straightforward way (the
    /// general [`GridInterpolator::evaluate_clamped`](crate::statics::interpolate::GridInterpolator::evaluate_clamped) per sample): the reference the fast path is
    /// tested against (they agree to rounding, see `tests/cost.rs`).
    pub fn evaluate_reference(
        &self,
        params: &[f64],
        scratch: &mut CostScratch,
    ) -> Result<CostBreakdown> {
        super::passes::ensure_finite_parameters(params)?;
        let samples = &mut scratch.samples;
        self.parameterization
            .sample_into(params, &self.times, samples)?;
        let mut b = CostBreakdown::default();
        let mut v = Violations::default();
        let mut measure = 0.0;
        let mut out = [0.0; CHANNELS];
        let w = self.settings.weights;
        let tol = 1e-9;
        for ((angles, rates), weight) in samples.iter().zip(&self.quadrature) {
            let [t3, t4, a] = *angles;
            let mut excess = 0.0;
            let e3 = (self.table_ranges_rad[0][0] - t3).max(t3 - self.table_ranges_rad[0][1]);
            if e3 > tol {
                v.theta3_range_s += weight;
                excess += e3;
            }
            let e4 = (self.table_ranges_rad[1][0] - t4).max(t4 - self.table_ranges_rad[1][1]);
            if e4 > tol {
                v.theta4_range_s += weight;
                excess += e4;
            }
            let ea = (self.alpha_range[0] - a).max(a - self.alpha_range[1]);
            if ea > tol {
                v.alpha_range_s += weight;
                excess += ea;
            }
            if rates[2] >= 0.0 {
                v.alpha_rate_s += weight;
                excess += rates[2] + 1e-3;
            }
            let clamped = self.interpolant.evaluate_clamped(t3, t4, a, &mut out);
            if clamped.not_ok {
                v.no_torque_s += weight;
                excess += 1.0;
            } else {
                let c_tau = w[0] * out[0] * out[0]
                    + w[1] * out[1] * out[1]
                    + w[2] * out[2] * out[2]
                    + w[3] * out[3] * out[3];
                b.torque_cost += weight * c_tau;
                let below = self.hip_threshold_m - out[HIP];
                if below > 0.0 {
                    v.hip_height_s += weight;
                    excess += below;
                }
                if self.settings.joint_limits && out[LIMIT_MARGIN] < -INDICATOR_TOLERANCE {
                    v.joint_limits_s += weight;
                    excess -= out[LIMIT_MARGIN];
                }
                if out[LOWEST] < -crate::kinematics::feasibility::FLOOR_TOLERANCE_M {
                    v.body_in_floor_s += weight;
                    excess -= out[LOWEST];
                }
            }
            measure += weight * excess;
        }
        let total = v.total_s();
        b.violations = v;
        b.penalty = self.settings.violation_constant * total;
        b.seed_total = b.torque_cost + b.penalty;
        b.violation_measure = if total > 0.0 { total + measure } else { 0.0 };
        Ok(b)
    }
}

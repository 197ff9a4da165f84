//! CMA-ES with IPOP restarts.
//!
//! The algorithm and every constant follow N. Hansen, "The CMA Evolution Strategy: A Tutorial",
//! arXiv:1604.00772 (2016), Table 1 and Appendix B (positive recombination weights only): weighted
//! recombination of the best `mu = floor(lambda/2)` of `lambda = 4 + floor(3 ln n)` samples,
//! cumulative step-size adaptation, rank-one and rank-mu covariance updates, and a lazily updated
//! eigendecomposition (nalgebra). Restarts follow A. Auger and N. Hansen, "A Restart CMA Evolution
//! Strategy With Increasing Population Size", IEEE CEC 2005: when a run meets one of the tutorial's
//! stopping tests (TolFun, TolX, NoEffectAxis, NoEffectCoord, ConditionCov, MaxIter; Appendix B.3)
//! a new run starts from a uniformly random mean with the population multiplied by
//! [`CmaesSettings::population_increase`].
//!
//! Constraints: the search runs on the free variables `x = x0 + N z` of the linear equalities
//! (see [`SearchSpace`](super::search_space::SearchSpace)), normalised so that the box enclosing
//! them is `[0, 1]^k` (so one step size fits every coordinate). Free coordinates whose range is
//! zero are fixed and left out. Each sample is repaired onto the bounds and equalities, evaluated
//! there, and the *repaired* point is used in the update (Lamarckian repair, as for injected
//! solutions in N. Hansen, "Injecting External Solutions Into CMA-ES", INRIA RR-7748, 2011). The
//! mean is thus a convex combination of feasible points and cannot drift out of the box, so no
//! penalty term is needed; samples are ranked by Deb's rules.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::evaluator::Evaluator;
use super::executor::TerminationReason;
use super::problem::{Evaluation, Problem};
use super::random;
use super::solver::{Solver, State};
use crate::{Error, Result};

/// CMA-ES hyper-parameters; `Default` gives the tutorial's defaults and 9 IPOP restarts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CmaesSettings {
    /// Population `lambda` of the first run; `None` (default) = 4 + floor(3 ln n).
    pub population_size: Option<usize>,
    /// Initial step size as a fraction of the range of each (normalised) coordinate; default 0.3.
    pub initial_step_size: f64,
    /// Restarts after the first run; default 9.
    pub max_restarts: usize,
    /// Factor on the population at each restart; default 2 (IPOP).
    pub population_increase: f64,
    /// TolFun: stop a run when the best costs of the last `10 + ceil(30 n / lambda)` generations
    /// and all costs of the current one lie within this range; default 1e-12.
    pub tol_fun: f64,
    /// TolX, relative to the initial step size: stop a run when `sigma * sqrt(C_ii)` and
    /// `sigma * p_c,i` are below `tol_x * initial_step_size` for all i; default 1e-11.
    pub tol_x: f64,
    /// ConditionCov: stop a run when the condition number of C exceeds this; default 1e14.
    pub max_condition: f64,
    /// Mean of the first run (problem variables, repaired onto the constraints); default: uniform
    /// random in the bounds, as for every restart.
    pub initial_point: Option<Vec<f64>>,
}

impl Default for CmaesSettings {
    fn default() -> Self {
        CmaesSettings {
            population_size: None,
            initial_step_size: 0.3,
            max_restarts: 9,
            population_increase: 2.0,
            tol_fun: 1e-12,
            tol_x: 1e-11,
            max_condition: 1e14,
            initial_point: None,
        }
    }
}

fn positive(name: &str, value: f64) -> Result<()> {
    crate::error::ensure_finite(name, value)?;
    if value <= 0.0 {
        return Err(Error::invalid_parameter(name, value, "must be positive"));
    }
    Ok(())
}

impl CmaesSettings {
    /// Checks the settings that do not depend on the problem.
    pub fn validate(&self) -> Result<()> {
        if let Some(size) = self.population_size.filter(|&size| size < 2) {
            return Err(Error::invalid_parameter(
                "population_size",
                size,
                "must be at least 2",
            ));
        }
        positive("initial_step_size", self.initial_step_size)?;
        positive("tol_fun", self.tol_fun)?;
        positive("tol_x", self.tol_x)?;
        crate::error::ensure_finite("population_increase", self.population_increase)?;
        if self.population_increase < 1.0 {
            return Err(Error::invalid_parameter(
                "population_increase",
                self.population_increase,
                "must be at least 1",
            ));
        }
        crate::error::ensure_finite("max_condition", self.max_condition)?;
        if self.max_condition <= 1.0 {
            return Err(Error::invalid_parameter(
                "max_condition",
                self.max_condition,
                "must exceed 1",
            ));
        }
        Ok(())
    }
}

/// Strategy constants of one run (Hansen 2016, Table 1).
#[derive(Debug, Clone)]
struct Constants {
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    history_length: usize,
    max_iterations: u64,
}

impl Constants {
    fn new(n: usize, lambda: usize) -> Self {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let alpha_cov = 2.0;
        let c_1 = alpha_cov / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu = (1.0 - c_1).min(
            alpha_cov * (mu_eff - 2.0 + 1.0 / mu_eff)
                / ((nf + 2.0).powi(2) + alpha_cov * mu_eff / 2.0),
        );
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Constants {
            lambda,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            history_length: 10 + (30.0 * nf / lambda as f64).ceil() as usize,
            max_iterations: (100.0 + 50.0 * (nf + 3.0).powi(2) / (lambda as f64).sqrt()) as u64,
        }
    }
}

/// The state of one run.
#[derive(Debug, Clone)]
struct Run {
    constants: Constants,
    mean: DVector<f64>,
    sigma: f64,
    path_sigma: DVector<f64>,
    path_c: DVector<f64>,
    covariance: DMatrix<f64>,
    basis: DMatrix<f64>,
    scales: DVector<f64>,
    inverse_sqrt: DMatrix<f64>,
    generation: u64,
    eigen_generation: u64,
    best_costs: Vec<f64>,
    samples: DMatrix<f64>,
}

/// IPOP-CMA-ES (see the module documentation).
#[derive(Debug, Clone)]
pub struct Cmaes {
    settings: CmaesSettings,
    active: Vec<usize>,
    free_mid: Vec<f64>,
    dimension: usize,
    free_dimension: usize,
    restarts: usize,
    /// The run (restarts done before it) the last evaluated generation belongs to.
    evaluated_run: usize,
    finished: bool,
    run: Option<Run>,
    lambda: usize,
    z: Vec<f64>,
    x: Vec<f64>,
    evaluations: Vec<Evaluation>,
    order: Vec<usize>,
    normals: DVector<f64>,
    step: DVector<f64>,
}

impl Cmaes {
    /// A CMA-ES with validated settings.
    pub fn new(settings: CmaesSettings) -> Result<Self> {
        settings.validate()?;
        Ok(Cmaes {
            settings,
            active: Vec::new(),
            free_mid: Vec::new(),
            dimension: 0,
            free_dimension: 0,
            restarts: 0,
            evaluated_run: 0,
            finished: false,
            run: None,
            lambda: 0,
            z: Vec::new(),
            x: Vec::new(),
            evaluations: Vec::new(),
            order: Vec::new(),
            normals: DVector::zeros(0),
            step: DVector::zeros(0),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &CmaesSettings {
        &self.settings
    }

    /// Restarts done so far.
    pub fn restarts(&self) -> usize {
        self.restarts
    }

    fn start_run(&mut self, mean: DVector<f64>) {
        let n = self.active.len();
        let constants = Constants::new(n, self.lambda);
        self.z = vec![0.0; self.lambda * self.free_dimension];
        self.x = vec![0.0; self.lambda * self.dimension];
        self.evaluations = vec![Evaluation::worst(); self.lambda];
        self.run = Some(Run {
            samples: DMatrix::zeros(n, constants.lambda),
            constants,
            mean,
            sigma: self.settings.initial_step_size,
            path_sigma: DVector::zeros(n),
            path_c: DVector::zeros(n),
            covariance: DMatrix::identity(n, n),
            basis: DMatrix::identity(n, n),
            scales: DVector::from_element(n, 1.0),
            inverse_sqrt: DMatrix::identity(n, n),
            generation: 0,
            eigen_generation: 0,
            best_costs: Vec::new(),
        });
    }

    fn random_mean(&self, rng: &mut ChaCha8Rng) -> DVector<f64> {
        DVector::from_fn(self.active.len(), |_, _| random::uniform(rng))
    }

    /// Whether the current run meets a stopping test (Hansen 2016, Appendix B.3).
    fn run_should_stop(&self, run: &Run) -> bool {
        let c = &run.constants;
        let n = self.active.len();
        if run.generation >= c.max_iterations {
            return true;
        }
        // TolFun: only on feasible generations, where costs are comparable.
        if run.best_costs.len() >= c.history_length
            && self.evaluations.iter().all(|e| e.is_feasible())
        {
            let recent = &run.best_costs[run.best_costs.len() - c.history_length..];
            let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
            for &v in recent
                .iter()
                .chain(self.evaluations.iter().map(|e| &e.cost))
            {
                low = low.min(v);
                high = high.max(v);
            }
            if high - low < self.settings.tol_fun {
                return true;
            }
        }
        let tol_x = self.settings.tol_x * self.settings.initial_step_size;
        if (0..n).all(|i| {
            run.sigma * run.covariance[(i, i)].sqrt() < tol_x
                && run.sigma * run.path_c[i].abs() < tol_x
        }) {
            return true;
        }
        let axis = (run.generation as usize) % n;
        let shift = 0.1 * run.sigma * run.scales[axis];
        if (0..n).all(|i| {
            (run.mean[i] + shift * run.basis[(i, axis)]).to_bits() == run.mean[i].to_bits()
        }) {
            return true;
        }
        if (0..n).any(|i| {
            (run.mean[i] + 0.2 * run.sigma * run.covariance[(i, i)].sqrt()).to_bits()
                == run.mean[i].to_bits()
        }) {
            return true;
        }
        let (low, high) = (run.scales.min(), run.scales.max());
        low.is_nan()
            || low <= 0.0
            || (high / low).powi(2) > self.settings.max_condition
            || !run.sigma.is_finite()
    }

    fn update_eigen(run: &mut Run) -> bool {
        run.covariance = (&run.covariance + run.covariance.transpose()) * 0.5;
        let eigen = SymmetricEigen::new(run.covariance.clone());
        if eigen
            .eigenvalues
            .iter()
            .any(|v| !(v.is_finite() && *v > 0.0))
        {
            return false;
        }
        run.basis = eigen.eigenvectors;
        run.scales = eigen.eigenvalues.map(f64::sqrt);
        let inverse = DMatrix::from_diagonal(&run.scales.map(|d| 1.0 / d));
        run.inverse_sqrt = &run.basis * inverse * run.basis.transpose();
        true
    }
}

impl<P: Problem> Solver<P> for Cmaes {
    fn name(&self) -> &'static str {
        "cmaes"
    }

    fn run_index(&self) -> u64 {
        self.evaluated_run as u64
    }

    fn initialize(&mut self, evaluator: &mut Evaluator<'_, P>, rng: &mut ChaCha8Rng) -> Result<()> {
        let space = evaluator.space();
        self.dimension = space.dimension();
        self.free_dimension = space.free_dimension();
        let range: Vec<f64> = space
            .free_lower()
            .iter()
            .zip(space.free_upper())
            .map(|(l, u)| u - l)
            .collect();
        let largest = range.iter().cloned().fold(0.0, f64::max);
        self.active = (0..self.free_dimension)
            .filter(|&j| range[j] > 1e-12 * largest.max(1e-300))
            .collect();
        self.free_mid = space
            .free_lower()
            .iter()
            .zip(space.free_upper())
            .map(|(l, u)| 0.5 * (l + u))
            .collect();
        let n = self.active.len();
        self.restarts = 0;
        self.evaluated_run = 0;
        self.finished = false;
        if n == 0 {
            // Nothing to search: evaluate the single repaired point.
            let mut z = self.free_mid.clone();
            let mut x = vec![0.0; self.dimension];
            space.repair_free(&mut z, &mut x);
            let mut result = [Evaluation::worst()];
            evaluator.evaluate(&x, &mut result);
            self.finished = true;
            return Ok(());
        }
        self.lambda = self
            .settings
            .population_size
            .unwrap_or(4 + (3.0 * (n as f64).ln()).floor() as usize);
        let mean = match &self.settings.initial_point {
            None => self.random_mean(rng),
            Some(point) => {
                if point.len() != self.dimension {
                    return Err(Error::Dimension {
                        what: "CMA-ES initial point".to_string(),
                        expected: self.dimension,
                        actual: point.len(),
                    });
                }
                for (j, &v) in point.iter().enumerate() {
                    crate::error::ensure_finite(&format!("initial point [{j}]"), v)?;
                }
                let mut x = point.clone();
                space.repair(&mut x);
                let mut z = vec![0.0; self.free_dimension];
                space.to_free(&x, &mut z);
                DVector::from_iterator(
                    n,
                    self.active
                        .iter()
                        .map(|&j| ((z[j] - space.free_lower()[j]) / range[j]).clamp(0.0, 1.0)),
                )
            }
        };
        self.normals = DVector::zeros(n);
        self.step = DVector::zeros(n);
        self.start_run(mean);
        Solver::<P>::step(self, evaluator, rng)
    }

    fn step(&mut self, evaluator: &mut Evaluator<'_, P>, rng: &mut ChaCha8Rng) -> Result<()> {
        // A restart at the end of this step starts the next run, not this generation's.
        self.evaluated_run = self.restarts;
        if self.finished {
            return Ok(());
        }
        let Some(mut run) = self.run.take() else {
            return Err(Error::Solver {
                what: "CMA-ES".to_string(),
                message: "step before initialize".to_string(),
            });
        };
        let n = self.active.len();
        let (k, dim) = (self.free_dimension, self.dimension);
        let space = evaluator.space();
        let lower = space.free_lower().to_vec();
        let range: Vec<f64> = lower
            .iter()
            .zip(space.free_upper())
            .map(|(l, u)| u - l)
            .collect();
        let mut u = vec![0.0; n];
        for i in 0..run.constants.lambda {
            random::fill_standard_normal(rng, self.normals.as_mut_slice());
            self.normals.component_mul_assign(&run.scales);
            self.step.gemv(1.0, &run.basis, &self.normals, 0.0);
            for ((ua, m), s) in u.iter_mut().zip(run.mean.iter()).zip(self.step.iter()) {
                *ua = m + run.sigma * s;
            }
            let z = &mut self.z[i * k..(i + 1) * k];
            // Normalised active coordinates u to free coordinates z (fixed ones at mid-range).
            z.copy_from_slice(&self.free_mid);
            for (a, &j) in self.active.iter().enumerate() {
                z[j] = lower[j] + range[j] * u[a];
            }
            space.repair_free(z, &mut self.x[i * dim..(i + 1) * dim]);
            for (a, &j) in self.active.iter().enumerate() {
                let repaired = (z[j] - lower[j]) / range[j];
                run.samples[(a, i)] = (repaired - run.mean[a]) / run.sigma;
            }
        }
        evaluator.evaluate(&self.x, &mut self.evaluations);
        self.order.clear();
        self.order.extend(0..run.constants.lambda);
        let evaluations = &self.evaluations;
        self.order
            .sort_by(|&i, &j| evaluations[i].compare(&evaluations[j]));
        run.best_costs.push(self.evaluations[self.order[0]].cost);

        // Recombination and updates (Hansen 2016, Table 1 / eqs. 41-47).
        let c = run.constants.clone();
        let mut y_w = DVector::zeros(n);
        for (w, &i) in c.weights.iter().zip(&self.order) {
            y_w.axpy(*w, &run.samples.column(i), 1.0);
        }
        run.mean.axpy(run.sigma, &y_w, 1.0);
        let whitened = &run.inverse_sqrt * &y_w;
        run.path_sigma.axpy(
            (c.c_sigma * (2.0 - c.c_sigma) * c.mu_eff).sqrt(),
            &whitened,
            1.0 - c.c_sigma,
        );
        run.generation += 1;
        let norm_sigma = run.path_sigma.norm();
        let correction = (1.0 - (1.0 - c.c_sigma).powi(2 * run.generation as i32)).sqrt();
        let h_sigma =
            norm_sigma / correction.max(1e-300) < (1.4 + 2.0 / (n as f64 + 1.0)) * c.chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        run.path_c.axpy(
            h * (c.c_c * (2.0 - c.c_c) * c.mu_eff).sqrt(),
            &y_w,
            1.0 - c.c_c,
        );
        let delta = (1.0 - h) * c.c_c * (2.0 - c.c_c);
        run.covariance *= 1.0 - c.c_1 - c.c_mu + c.c_1 * delta;
        run.covariance.ger(c.c_1, &run.path_c, &run.path_c, 1.0);
        for (w, &i) in c.weights.iter().zip(&self.order) {
            let y = run.samples.column(i).clone_owned();
            run.covariance.ger(c.c_mu * w, &y, &y, 1.0);
        }
        run.sigma *= ((c.c_sigma / c.d_sigma) * (norm_sigma / c.chi_n - 1.0)).exp();
        // Lazy eigendecomposition: every lambda / ((c1 + cmu) n 10) generations.
        let mut healthy = true;
        if (run.generation - run.eigen_generation) as f64
            > c.lambda as f64 / ((c.c_1 + c.c_mu) * n as f64 * 10.0)
        {
            run.eigen_generation = run.generation;
            healthy = Self::update_eigen(&mut run);
        }
        if !healthy || self.run_should_stop(&run) {
            if self.restarts >= self.settings.max_restarts {
                self.finished = true;
                self.run = Some(run);
                return Ok(());
            }
            self.restarts += 1;
            self.lambda =
                ((self.lambda as f64) * self.settings.population_increase).round() as usize;
            let mean = self.random_mean(rng);
            self.start_run(mean);
        } else {
            self.run = Some(run);
        }
        Ok(())
    }

    fn terminate(&self, _state: &State) -> Option<TerminationReason> {
        self.finished.then_some(TerminationReason::Converged)
    }
}

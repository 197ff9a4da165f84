//! The toe-to-elbow distance `d_e` chosen with the gait (issue #16 item 4).
//!
//! The seed fixed `d_e` (its code used 430 mm) and built one torque table for it. But `d_e`
//! decides which joint limits bind, how close the body comes to the floor and what the joints
//! carry, so it is searched here together with the spline parameters: every candidate `d_e` gets
//! its own torque table on the robot's full grid and its own optimized gait, and the candidates
//! are compared by the optimizer's own order (feasible first, that is zero violation measure,
//! then the torque cost; the same rule as [`super::design::best_nominal_gait`]), with one
//! criterion between the two: the failed checks of the whole cycle built from the candidate's
//! gait that make it unplayable (a joint beyond its position, velocity or torque limit, a body in
//! the floor). The closed-chain cost sees only the stroke; at the Nao's longest distances the
//! stroke is feasible but the resting poses of the cycle put an ankle in the floor.
//!
//! # The search
//!
//! The candidates are the multiples of [`ElbowSearchSettings::step_m`] inside the interval of
//! distances over which the whole grid is reachable (every table is built for an exact, short
//! decimal value, so it can be named and cached by it). A coarse scan of
//! [`ElbowSearchSettings::coarse_points`] evenly spread candidates is followed by a refinement
//! that halves the spacing around the best candidate so far, evaluating its two neighbours at
//! each spacing, down to one step. On the embedded Nao (Table 1 grid, 2.5 mm steps over
//! [0.3642, 0.4354] m: 29 candidates) that is 11 evaluations. The cost over `d_e` need not be
//! unimodal; the coarse scan is what guards against a local best, and every evaluated candidate
//! is returned so that the curve can be shown.
//!
//! The evaluation itself (table, cost model, optimizer) is the caller's closure, so the search
//! does not fix how tables are built, cached or reported. It is deterministic: the candidates
//! and their order depend only on the interval and the settings.

use crate::{Error, Result};

/// How the distances are searched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElbowSearchSettings {
    /// Spacing of the candidate distances (m): every candidate is a multiple of it.
    pub step_m: f64,
    /// Candidates of the coarse scan (at least 2), spread evenly over the interval's lattice.
    pub coarse_points: usize,
}

impl Default for ElbowSearchSettings {
    fn default() -> Self {
        Self {
            step_m: 2.5e-3,
            coarse_points: 5,
        }
    }
}

impl ElbowSearchSettings {
    /// Refuses a step that is not a positive finite length or a coarse scan of fewer than two.
    pub fn validate(&self) -> Result<()> {
        if !(self.step_m.is_finite() && self.step_m > 0.0) {
            return Err(Error::invalid_parameter(
                "elbow distance search step (m)",
                self.step_m,
                "must be a positive finite length",
            ));
        }
        if self.coarse_points < 2 {
            return Err(Error::invalid_parameter(
                "elbow distance search coarse points",
                self.coarse_points,
                "give at least 2",
            ));
        }
        Ok(())
    }
}

/// What the comparison of two candidates needs from an evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElbowScore {
    /// The optimized gait's torque cost (N^2 m^2 s).
    pub torque_cost: f64,
    /// Its violation measure (0 iff feasible).
    pub violation_measure: f64,
    /// Failed checks of its whole cycle that make the cycle unplayable (`u64::MAX` when no
    /// cycle could be built).
    pub cycle_failures: u64,
}

impl ElbowScore {
    /// Smaller violation measure first, then fewer cycle failures, then smaller torque cost (NaN
    /// sorts last).
    pub fn compare(&self, other: &Self) -> std::cmp::Ordering {
        let key = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        key(self.violation_measure)
            .total_cmp(&key(other.violation_measure))
            .then(self.cycle_failures.cmp(&other.cycle_failures))
            .then(key(self.torque_cost).total_cmp(&key(other.torque_cost)))
    }

    /// Whether the gait has no violation.
    pub fn feasible(&self) -> bool {
        self.violation_measure <= 0.0
    }
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct ElbowCandidate {
    /// The distance (m).
    pub elbow_distance_m: f64,
    /// Its score.
    pub score: ElbowScore,
    /// In which order it was evaluated (0 first).
    pub order: usize,
}

/// The outcome of [`search_elbow_distance`].
#[derive(Debug, Clone)]
pub struct ElbowSearch<T> {
    /// Every evaluated candidate, by increasing distance.
    pub candidates: Vec<ElbowCandidate>,
    /// The index of the best candidate in `candidates`.
    pub best: usize,
    /// What the closure returned for the best candidate besides its score.
    pub best_payload: T,
    /// How many candidates the interval's lattice holds.
    pub lattice_size: usize,
}

impl<T> ElbowSearch<T> {
    /// The best candidate.
    pub fn chosen(&self) -> &ElbowCandidate {
        &self.candidates[self.best]
    }
}

/// The candidate distances: the multiples of `step` within `[lo, hi]` (m).
pub fn lattice(interval: (f64, f64), step: f64) -> Vec<f64> {
    let (lo, hi) = interval;
    if !(lo.is_finite() && hi.is_finite() && lo <= hi && step > 0.0) {
        return Vec::new();
    }
    // A multiple within 1e-9 steps of an end counts as inside (rounding of lo / step).
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    // k / (1 / step) when 1 / step is a whole number (2.5 mm: 400 per metre), so that a
    // candidate is the correctly rounded decimal (0.4075, not 0.40750000000000003).
    let per_metre = (1.0 / step).round();
    let whole = ((1.0 / step) - per_metre).abs() <= 1e-9 * per_metre;
    (first..=last)
        .map(|k| {
            if whole {
                k as f64 / per_metre
            } else {
                k as f64 * step
            }
        })
        .collect()
}

/// Searches `interval` (m) for the best distance by `evaluate`, which returns a candidate's score
/// and whatever the caller wants kept for the best one (its table, gait, ...). An error of
/// `evaluate` stops the search and is returned.
pub fn search_elbow_distance<T, F>(
    interval: (f64, f64),
    settings: &ElbowSearchSettings,
    mut evaluate: F,
) -> Result<ElbowSearch<T>>
where
    F: FnMut(f64) -> Result<(ElbowScore, T)>,
{
    settings.validate()?;
    let values = lattice(interval, settings.step_m);
    if values.is_empty() {
        return Err(Error::invalid_parameter(
            "elbow distance search interval (m)",
            format!("[{}, {}]", interval.0, interval.1),
            format!(
                "holds no multiple of the search step {} m: no distance reaches the whole grid, \
                 or the interval is narrower than a step (give --elbow-distance in metres)",
                settings.step_m
            ),
        ));
    }
    let n = values.len();
    let mut scores: Vec<Option<(ElbowScore, usize)>> = vec![None; n];
    let mut best: Option<(usize, T)> = None;
    let mut order = 0;
    let mut visit = |i: usize,
                     scores: &mut Vec<Option<(ElbowScore, usize)>>,
                     best: &mut Option<(usize, T)>|
     -> Result<()> {
        if scores[i].is_some() {
            return Ok(());
        }
        let (score, payload) = evaluate(values[i])?;
        scores[i] = Some((score, order));
        order += 1;
        let better = match best {
            None => true,
            Some((b, _)) => {
                let current = scores[*b].as_ref().map(|s| s.0);
                current.is_none_or(|c| score.compare(&c).is_lt())
            }
        };
        if better {
            *best = Some((i, payload));
        }
        Ok(())
    };
    let coarse = settings.coarse_points.min(n);
    let mut spacing = 1;
    if coarse <= 1 {
        visit(0, &mut scores, &mut best)?;
    } else {
        for j in 0..coarse {
            let i = ((j * (n - 1)) as f64 / (coarse - 1) as f64).round() as usize;
            visit(i, &mut scores, &mut best)?;
        }
        spacing = (n - 1).div_ceil(coarse - 1);
    }
    while spacing > 1 {
        spacing = spacing.div_ceil(2);
        // Both neighbours of the best before this spacing's visits.
        let b = best.as_ref().map_or(0, |(b, _)| *b);
        if b >= spacing {
            visit(b - spacing, &mut scores, &mut best)?;
        }
        if b + spacing < n {
            visit(b + spacing, &mut scores, &mut best)?;
        }
    }
    let (best_index, best_payload) = best.ok_or_else(|| {
        Error::invalid_parameter("elbow distance search", "no candidate", "nothing evaluated")
    })?;
    let mut candidates = Vec::new();
    let mut best_position = 0;
    for (i, s) in scores.iter().enumerate() {
        if let Some((score, order)) = s {
            if i == best_index {
                best_position = candidates.len();
            }
            candidates.push(ElbowCandidate {
                elbow_distance_m: values[i],
                score: *score,
                order: *order,
            });
        }
    }
    Ok(ElbowSearch {
        candidates,
        best: best_position,
        best_payload,
        lattice_size: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn score(torque_cost: f64, violation_measure: f64) -> ElbowScore {
        ElbowScore {
            torque_cost,
            violation_measure,
            cycle_failures: 0,
        }
    }

    #[test]
    fn the_lattice_holds_the_multiples_of_the_step_inside_the_interval() {
        let l = lattice((0.364_232, 0.435_4), 2.5e-3);
        assert_eq!(l.len(), 29);
        assert!((l[0] - 0.365).abs() < 1e-15);
        assert!((l[28] - 0.435).abs() < 1e-15);
        // The candidates are the decimals they name, bit for bit.
        assert_eq!(l[17].to_bits(), 0.4075f64.to_bits());
        assert_eq!(l[25].to_bits(), 0.4275f64.to_bits());
        // An end that is a multiple is inside despite rounding.
        assert_eq!(lattice((0.3, 0.31), 0.005).len(), 3);
        assert!(lattice((0.3611, 0.3624), 2.5e-3).is_empty());
        assert!(lattice((0.4, 0.3), 2.5e-3).is_empty());
        assert!(lattice((f64::NAN, 0.3), 2.5e-3).is_empty());
    }

    #[test]
    fn a_feasible_candidate_beats_any_infeasible_one_then_torque_decides() {
        assert!(score(10.0, 0.0).compare(&score(0.1, 1e-9)).is_lt());
        assert!(score(0.2, 0.0).compare(&score(0.3, 0.0)).is_lt());
        assert!(score(0.2, 0.0).compare(&score(f64::NAN, 0.0)).is_lt());
        assert!(score(0.2, 0.5).compare(&score(0.2, f64::NAN)).is_lt());
        let failing = ElbowScore {
            cycle_failures: 3,
            ..score(0.1, 0.0)
        };
        assert!(score(0.2, 0.0).compare(&failing).is_lt());
        assert!(failing.compare(&score(0.05, 1e-9)).is_lt());
    }

    /// A cost falling with d_e up to a feasibility edge, as the Nao's does (measured: 0.441 N^2 m^2 s
    /// at 0.365 m, 0.220 at 0.425 m, infeasible at 0.435 m).
    fn edge_cost(edge: f64) -> impl FnMut(f64) -> Result<(ElbowScore, f64)> {
        move |d| {
            let violation = if d > edge { d - edge } else { 0.0 };
            Ok((score(1.0 - d, violation), d))
        }
    }

    #[test]
    fn the_search_finds_the_last_feasible_distance_before_an_edge() {
        for edge in [0.3651, 0.371, 0.4, 0.4249, 0.4276, 0.433, 0.44] {
            let s = search_elbow_distance(
                (0.364_232, 0.435_4),
                &ElbowSearchSettings::default(),
                edge_cost(edge),
            )
            .unwrap();
            let expected = lattice((0.364_232, 0.435_4), 2.5e-3)
                .into_iter()
                .filter(|d| *d <= edge)
                .fold(f64::NAN, f64::max);
            assert!(
                (s.chosen().elbow_distance_m - expected).abs() < 1e-12,
                "edge {edge}: chose {} instead of {expected}",
                s.chosen().elbow_distance_m
            );
            assert_eq!(
                s.best_payload.to_bits(),
                s.chosen().elbow_distance_m.to_bits()
            );
            assert!(
                s.candidates.len() <= 11,
                "{} evaluations",
                s.candidates.len()
            );
            assert!(
                s.candidates
                    .windows(2)
                    .all(|w| w[0].elbow_distance_m < w[1].elbow_distance_m)
            );
        }
    }

    #[test]
    fn the_search_finds_the_minimum_of_any_unimodal_cost_on_the_lattice() {
        let values = lattice((0.30, 0.45), 2.5e-3);
        for &centre in &values {
            let s = search_elbow_distance((0.30, 0.45), &ElbowSearchSettings::default(), |d| {
                Ok((score((d - centre).abs(), 0.0), ()))
            })
            .unwrap();
            assert!(
                (s.chosen().elbow_distance_m - centre).abs() < 1e-12,
                "minimum at {centre}, chose {}",
                s.chosen().elbow_distance_m
            );
        }
    }

    #[test]
    fn one_candidate_and_an_empty_interval() {
        let s = search_elbow_distance((0.4, 0.4), &ElbowSearchSettings::default(), |d| {
            Ok((score(d, 0.0), ()))
        })
        .unwrap();
        assert_eq!(s.candidates.len(), 1);
        assert_eq!(s.lattice_size, 1);
        let e = search_elbow_distance((0.401, 0.402), &ElbowSearchSettings::default(), |d| {
            Ok((score(d, 0.0), ()))
        })
        .unwrap_err();
        assert!(e.to_string().contains("--elbow-distance"), "{e}");
        let bad = ElbowSearchSettings {
            step_m: 0.0,
            ..ElbowSearchSettings::default()
        };
        assert!(search_elbow_distance((0.3, 0.4), &bad, |d| Ok((score(d, 0.0), ()))).is_err());
    }

    #[test]
    fn an_evaluation_error_stops_the_search() {
        let mut calls = 0;
        let e = search_elbow_distance((0.3, 0.4), &ElbowSearchSettings::default(), |d| {
            calls += 1;
            if calls == 3 {
                Err(Error::invalid_parameter("d", d, "test"))
            } else {
                Ok((score(d, 0.0), ()))
            }
        })
        .unwrap_err();
        assert!(e.to_string().contains("test"));
        assert_eq!(calls, 3);
    }

    #[test]
    fn the_same_interval_gives_the_same_candidates_in_the_same_order() {
        let run = || {
            search_elbow_distance(
                (0.364_232, 0.435_4),
                &ElbowSearchSettings::default(),
                edge_cost(0.428),
            )
            .unwrap()
            .candidates
        };
        assert_eq!(run(), run());
    }
}

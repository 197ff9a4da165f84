//! The hot team: same bits as the serial path for any thread count, every slot filled under uneven
//! work, panics propagated, and no deadlock with a problem that uses rayon itself.

use std::hint::black_box;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread::{self, ThreadId};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::test_problems::*;
use super::tests::assert_bit_identical;
use super::*;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap_or_else(|e| panic!("{e}"))
}

fn ga_settings() -> GaSettings {
    GaSettings::default()
}

fn run<P: Problem>(problem: &P, use_cmaes: bool, parallel: bool) -> OptimizationResult {
    let settings = ExecutorSettings {
        parallel,
        max_generations: Some(if use_cmaes { 400 } else { 60 }),
        ..Default::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let result = if use_cmaes {
        let solver = Cmaes::new(CmaesSettings::default()).unwrap_or_else(|e| panic!("{e}"));
        Executor::new(problem, solver, settings).run(&mut rng)
    } else {
        let solver = GeneticAlgorithm::new(ga_settings()).unwrap_or_else(|e| panic!("{e}"));
        Executor::new(problem, solver, settings).run(&mut rng)
    };
    result.unwrap_or_else(|e| panic!("{e}"))
}

/// Wraps a problem and records every evaluation as bits (point, cost, violation).
struct Recorded<P> {
    inner: P,
    log: Mutex<Vec<(Vec<u64>, u64, u64)>>,
}

impl<P> Recorded<P> {
    fn new(inner: P) -> Self {
        Recorded {
            inner,
            log: Mutex::new(Vec::new()),
        }
    }

    /// The distinct evaluations in a canonical order, emptied (the team may evaluate a row
    /// twice, with the same bits).
    fn take_sorted(&self) -> Vec<(Vec<u64>, u64, u64)> {
        let mut log = std::mem::take(&mut *self.log.lock().unwrap_or_else(|e| e.into_inner()));
        log.sort();
        log.dedup();
        log
    }
}

impl<P: Problem> Problem for Recorded<P> {
    type Scratch = P::Scratch;
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn bounds(&self) -> &Bounds {
        self.inner.bounds()
    }
    fn linear_equalities(&self) -> Option<&LinearEqualities> {
        self.inner.linear_equalities()
    }
    fn scratch(&self) -> P::Scratch {
        self.inner.scratch()
    }
    fn evaluate(&self, x: &[f64], scratch: &mut P::Scratch) -> Evaluation {
        let evaluation = self.inner.evaluate(x, scratch);
        let point = x.iter().map(|v| v.to_bits()).collect();
        self.log.lock().unwrap_or_else(|e| e.into_inner()).push((
            point,
            evaluation.cost.to_bits(),
            evaluation.violation.to_bits(),
        ));
        evaluation
    }
}

fn check_same_bits<P: Problem>(problem: &Recorded<P>, name: &str) {
    for use_cmaes in [false, true] {
        let serial = run(problem, use_cmaes, false);
        let serial_log = problem.take_sorted();
        for threads in [1, 2, 3, 4] {
            for parallel in [true, false] {
                let result = pool(threads).install(|| run(problem, use_cmaes, parallel));
                assert_bit_identical(&serial, &result);
                let log = problem.take_sorted();
                assert!(
                    log == serial_log,
                    "{name}, CMA-ES {use_cmaes}, {threads} threads, parallel {parallel}: \
                     evaluations differ"
                );
            }
        }
    }
}

#[test]
fn runs_through_the_team_give_the_serial_bits_for_1_to_4_threads() {
    check_same_bits(&Recorded::new(Rosenbrock::new(6)), "Rosenbrock");
    check_same_bits(&Recorded::new(SumToOne::new(4)), "SumToOne");
    check_same_bits(&Recorded::new(HalfPlane::new()), "HalfPlane");
}

/// Evaluation time varies a lot with the point; `x[0]` is the row index, counted per call.
struct Uneven {
    bounds: Bounds,
    calls: Vec<AtomicUsize>,
}

impl Problem for Uneven {
    type Scratch = Vec<f64>;
    fn dimension(&self) -> usize {
        2
    }
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }
    fn scratch(&self) -> Vec<f64> {
        vec![0.0; 2]
    }
    fn evaluate(&self, x: &[f64], scratch: &mut Vec<f64>) -> Evaluation {
        scratch.copy_from_slice(x);
        let row = x[0] as usize;
        self.calls[row].fetch_add(1, Ordering::Relaxed);
        let mut burn = x[1];
        for _ in 0..(row * 7919) % 61 * 200 {
            burn = black_box(burn * 0.999_999_9 + 1e-12);
        }
        Evaluation {
            cost: x[1].sin() * burn.signum(),
            violation: (x[1] - 0.5).max(0.0),
        }
    }
}

#[test]
fn uneven_work_fills_every_slot_with_the_serial_bits() {
    let sizes = [200, 7, 1, 0, 2, 350, 3, 200];
    let problem = Uneven {
        bounds: Bounds::uniform(2, -1.0, 1e3).unwrap_or_else(|e| panic!("{e}")),
        calls: (0..350).map(|_| AtomicUsize::new(0)).collect(),
    };
    let points = |count: usize, round: usize| -> Vec<f64> {
        (0..count)
            .flat_map(|row| [row as f64, (row * 31 + round * 17) as f64 * 0.013 - 1.0])
            .collect()
    };
    let mut serial = Vec::new();
    let mut scratches = Vec::new();
    for round in 0..5 {
        for &count in &sizes {
            let mut results = vec![Evaluation::worst(); count];
            evaluate_population(
                &problem,
                &points(count, round),
                &mut results,
                &mut scratches,
                false,
            );
            serial.push(results);
        }
    }
    for threads in [2, 3, 4] {
        for calls in &problem.calls {
            calls.store(0, Ordering::Relaxed);
        }
        pool(threads).install(|| {
            with_team(&problem, true, |mut team| {
                assert_eq!(team.threads(), threads);
                let mut expected = serial.iter();
                for round in 0..5 {
                    for &count in &sizes {
                        let mut results = vec![Evaluation::worst(); count];
                        team.evaluate(&points(count, round), &mut results);
                        let bits = |r: &[Evaluation]| {
                            r.iter()
                                .map(|e| (e.cost.to_bits(), e.violation.to_bits()))
                                .collect::<Vec<_>>()
                        };
                        let reference = expected.next().map_or(&[][..], |r| &r[..]);
                        assert_eq!(bits(&results), bits(reference), "{threads} threads");
                    }
                }
            })
        });
        // Every slot was filled (the bits above); a row is evaluated once by its claimer and at
        // most once more by the caller's rescue of unfinished rows.
        for (row, calls) in problem.calls.iter().enumerate() {
            let expected = 5 * sizes.iter().filter(|&&count| count > row).count();
            let calls = calls.load(Ordering::Relaxed);
            assert!(
                (expected..=2 * expected).contains(&calls),
                "row {row}: {calls} calls for {expected} evaluations"
            );
        }
    }
    // Serial team: no threads, the same bits.
    with_team(&problem, false, |mut team| {
        assert_eq!(team.threads(), 1);
        let mut results = vec![Evaluation::worst(); 200];
        team.evaluate(&points(200, 0), &mut results);
        assert!(results.iter().zip(&serial[0]).all(|(a, b)| a == b));
    });
}

/// Panics on any thread but `caller`; the caller waits (in its first evaluation) until another
/// thread has evaluated, so a helper surely panics.
struct PanicsOffCaller {
    bounds: Bounds,
    caller: ThreadId,
    helper_started: AtomicBool,
    panic_on_caller: bool,
}

impl Problem for PanicsOffCaller {
    type Scratch = ();
    fn dimension(&self) -> usize {
        2
    }
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }
    fn scratch(&self) {}
    fn evaluate(&self, x: &[f64], _scratch: &mut ()) -> Evaluation {
        if self.panic_on_caller {
            if thread::current().id() == self.caller {
                panic!("caller boom");
            }
        } else if thread::current().id() == self.caller {
            while !self.helper_started.load(Ordering::Acquire) {
                std::hint::spin_loop();
            }
        } else {
            self.helper_started.store(true, Ordering::Release);
            panic!("helper boom");
        }
        Evaluation::feasible(x[0] * x[0] + x[1] * x[1])
    }
}

#[test]
fn a_panic_in_a_helper_or_the_caller_propagates_without_hanging() {
    for threads in [2, 4] {
        for panic_on_caller in [false, true] {
            let outcome = pool(threads).install(|| {
                let problem = PanicsOffCaller {
                    bounds: Bounds::uniform(2, -1.0, 1.0).unwrap_or_else(|e| panic!("{e}")),
                    caller: thread::current().id(),
                    helper_started: AtomicBool::new(false),
                    panic_on_caller,
                };
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run(&problem, false, true)
                }))
            });
            let payload = match outcome {
                Ok(result) => panic!("{threads} threads: no panic, {:?}", result.termination),
                Err(payload) => payload,
            };
            let message = payload.downcast_ref::<&str>().copied().unwrap_or_default();
            let expected = if panic_on_caller {
                "caller boom"
            } else {
                "helper boom"
            };
            assert_eq!(message, expected, "{threads} threads");
        }
    }
}

/// Rosenbrock computed with a rayon reduction inside each evaluation.
struct RayonInside(Rosenbrock);

impl Problem for RayonInside {
    type Scratch = ();
    fn dimension(&self) -> usize {
        self.0.dimension()
    }
    fn bounds(&self) -> &Bounds {
        self.0.bounds()
    }
    fn scratch(&self) {}
    fn evaluate(&self, x: &[f64], _scratch: &mut ()) -> Evaluation {
        // Fixed-order reduction: collect the terms in parallel, sum sequentially.
        let terms: Vec<f64> = x
            .par_windows(2)
            .map(|p| 100.0 * (p[1] - p[0] * p[0]).powi(2) + (1.0 - p[0]).powi(2))
            .collect();
        Evaluation::feasible(terms.iter().sum())
    }
}

#[test]
fn rayon_inside_the_problem_and_runs_in_parallel_do_not_deadlock() {
    let problem = RayonInside(Rosenbrock::new(6));
    let serial = run(&problem, false, false);
    for threads in [2, 3] {
        let result = pool(threads).install(|| run(&problem, false, true));
        assert_bit_identical(&serial, &result);
    }
    // From a thread outside any pool (helpers on the global pool).
    let outside = thread::scope(|s| {
        s.spawn(|| run(&problem, false, true))
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e))
    });
    assert_bit_identical(&serial, &outside);
    // Several runs at once, each with its own team, inside one pool.
    let rosenbrock = Rosenbrock::new(6);
    let alone = run(&rosenbrock, true, false);
    let together: Vec<OptimizationResult> = pool(2).install(|| {
        (0..4)
            .into_par_iter()
            .map(|_| run(&rosenbrock, true, true))
            .collect()
    });
    for result in &together {
        assert_bit_identical(&alone, result);
    }
}

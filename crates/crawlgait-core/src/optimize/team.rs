//! A hot team of rayon workers that evaluates one population after another with a dispatch of
//! about a microsecond instead of a thread wake-up.
//!
//! A generation of 200 gait evaluations is only a few hundred microseconds of work, while waking
//! a sleeping thread in a virtual machine costs tens of microseconds (futex, vCPU halt and IPI),
//! so a plain rayon `par_iter` per generation gains little from a second core. [`with_team`]
//! instead keeps helper loops alive on the rayon pool for the whole of a run:
//!
//! * The calling thread publishes each generation as a job (an owned copy of the points and
//!   one result slot per point) behind an epoch counter; helpers spin on the counter
//!   ([`std::hint::spin_loop`]) and start within about a microsecond.
//! * Work is shared dynamically: everyone, the caller included, claims a few rows at a time from
//!   a shared counter; once none are left the caller evaluates, from the last one back, the rows
//!   still unfinished, so a helper whose vCPU is taken away mid-claim delays nobody (a row done
//!   twice gives the same bits twice).
//! * A helper that has been idle for [`IDLE_LIMIT`] returns its worker to rayon (which sleeps in
//!   the usual way); the caller spawns a fresh one at the next generation. An idle team therefore
//!   never burns a core for long, and a pool worker is never held hostage by an idle helper (so a
//!   problem that uses rayon itself cannot deadlock the team).
//! * Each point's evaluation depends on that point only and lands in its own slot, so results are
//!   bit-identical to the serial path for any thread count.
//! * A panic in a helper is caught, handed to the caller and resumed there; the team shuts down
//!   when the body of [`with_team`] returns or unwinds.

use std::any::Any;
use std::hint::spin_loop;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, ThreadId};
use std::time::{Duration, Instant};

use super::problem::{Evaluation, Problem};

/// How long a helper spins without work before it gives its rayon worker back to the pool.
pub const IDLE_LIMIT: Duration = Duration::from_millis(2);

/// Spin iterations between two reads of the clock in an idle helper.
const SPINS_PER_CLOCK_CHECK: u32 = 64;

/// Clock checks between two offers to run other pending rayon work while idle.
const CLOCK_CHECKS_PER_RAYON_YIELD: u32 = 8;

/// Idle time after which a helper also yields its time slice at each clock check, so that on a
/// loaded machine it does not take the core from the caller (or anyone) between generations.
/// Shorter than most solver steps would be too eager; a yield with nothing else to run costs
/// about a microsecond.
const IDLE_BEFORE_OS_YIELD: Duration = Duration::from_micros(50);

/// Claims per thread and generation aimed at (more claims balance better; each costs one
/// contended atomic add and moves the result cache lines once).
const CLAIMS_PER_THREAD: usize = 16;

/// The most rows in one claim.
const MAX_ROWS_PER_CLAIM: usize = 32;

/// Locks a mutex, ignoring poisoning (no lock here is held across code that can panic).
fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// One generation: an owned copy of the points, a result slot per point and the claim counters.
#[derive(Default)]
struct Job {
    dimension: usize,
    count: usize,
    rows_per_claim: usize,
    points: Vec<f64>,
    costs: Vec<AtomicU64>,
    violations: Vec<AtomicU64>,
    /// Per row: whether its result is stored.
    finished: Vec<AtomicBool>,
    /// The first row not yet claimed (may run past `count`).
    next: AtomicUsize,
    /// Rows evaluated and stored.
    done: AtomicUsize,
}

impl Job {
    /// Refills a job that nobody else holds.
    fn fill(&mut self, dimension: usize, points: &[f64], count: usize, rows_per_claim: usize) {
        self.dimension = dimension;
        self.count = count;
        self.rows_per_claim = rows_per_claim;
        self.points.clear();
        self.points.extend_from_slice(points);
        self.costs.resize_with(count, AtomicU64::default);
        self.violations.resize_with(count, AtomicU64::default);
        self.finished.resize_with(count, AtomicBool::default);
        for finished in &mut self.finished {
            *finished.get_mut() = false;
        }
        *self.next.get_mut() = 0;
        *self.done.get_mut() = 0;
    }

    /// Claims rows and evaluates them until none are left; each claim's results are published
    /// together, so cache lines shared with other threads move once per claim, not per row.
    fn work<P: Problem>(&self, problem: &P, scratch: &mut P::Scratch) {
        let mut claimed = [Evaluation::worst(); MAX_ROWS_PER_CLAIM];
        loop {
            let start = self.next.fetch_add(self.rows_per_claim, Ordering::Relaxed);
            if start >= self.count {
                return;
            }
            let end = (start + self.rows_per_claim).min(self.count);
            for (row, evaluation) in (start..end).zip(claimed.iter_mut()) {
                *evaluation = self.evaluate_row(row, problem, scratch);
            }
            self.publish(start, &claimed[..end - start]);
        }
    }

    /// Evaluates the rows that are claimed but not yet stored, from the last one back, while
    /// their claimers (which go forward) may be descheduled: a vCPU that is taken away mid-claim
    /// then delays nobody. A row evaluated twice gets the same bits both times. On return every
    /// row's result is visible to this thread: it saw `done` complete, or saw each row's
    /// `finished` flag (acquiring the stores made before it) or stored the row itself.
    fn rescue<P: Problem>(&self, problem: &P, scratch: &mut P::Scratch) {
        for row in (0..self.count).rev() {
            if self.is_done() {
                return;
            }
            if !self.finished[row].load(Ordering::Acquire) {
                let evaluation = self.evaluate_row(row, problem, scratch);
                self.publish(row, &[evaluation]);
            }
        }
    }

    fn evaluate_row<P: Problem>(
        &self,
        row: usize,
        problem: &P,
        scratch: &mut P::Scratch,
    ) -> Evaluation {
        let dimension = self.dimension;
        let x = &self.points[row * dimension..(row + 1) * dimension];
        problem.evaluate(x, scratch).sanitized()
    }

    /// Stores the results of the rows from `start` on.
    fn publish(&self, start: usize, evaluations: &[Evaluation]) {
        let mut first = 0;
        for (row, evaluation) in (start..).zip(evaluations) {
            self.costs[row].store(evaluation.cost.to_bits(), Ordering::Relaxed);
            self.violations[row].store(evaluation.violation.to_bits(), Ordering::Relaxed);
            // Only the first to store a row counts it.
            if !self.finished[row].swap(true, Ordering::AcqRel) {
                first += 1;
            }
        }
        if first > 0 {
            // Release: the stores above are visible to whoever acquires `done`.
            self.done.fetch_add(first, Ordering::Release);
        }
    }

    /// Whether every row is stored (acquires the helpers' stores).
    fn is_done(&self) -> bool {
        self.done.load(Ordering::Acquire) >= self.count
    }

    /// Copies the results out (after [`Job::rescue`]).
    fn read(&self, results: &mut [Evaluation]) {
        for ((result, cost), violation) in results.iter_mut().zip(&self.costs).zip(&self.violations)
        {
            *result = Evaluation {
                cost: f64::from_bits(cost.load(Ordering::Relaxed)),
                violation: f64::from_bits(violation.load(Ordering::Relaxed)),
            };
        }
    }
}

/// What the caller and its helpers share for the length of a team.
struct Shared<'p, P: Problem> {
    problem: &'p P,
    /// Helpers wanted besides the caller.
    helpers: usize,
    /// The thread that called [`with_team`].
    caller: ThreadId,
    /// Bumped once per published job.
    epoch: AtomicU64,
    /// The current job, if any.
    job: Mutex<Option<Arc<Job>>>,
    /// Helpers spawned and not yet gone (spawned ones that have not started count too).
    live: AtomicUsize,
    shutdown: AtomicBool,
    panicked: AtomicBool,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
    /// Scratches of helpers that left, for the next ones.
    scratches: Mutex<Vec<P::Scratch>>,
}

impl<P: Problem> Shared<'_, P> {
    /// One helper: serves jobs until shutdown or an idle time-out; a panic is caught and passed
    /// to the caller.
    fn help(&self) {
        if let Err(payload) = panic::catch_unwind(AssertUnwindSafe(|| self.serve())) {
            let mut slot = lock(&self.panic);
            if slot.is_none() {
                *slot = Some(payload);
            }
            drop(slot);
            self.panicked.store(true, Ordering::Release);
            self.live.fetch_sub(1, Ordering::SeqCst);
        }
    }

    /// The helper loop; leaves `live` decremented exactly once when it returns.
    fn serve(&self) {
        // The lock is released before `scratch()` (user code) runs.
        let reused = lock(&self.scratches).pop();
        let mut scratch = reused.unwrap_or_else(|| self.problem.scratch());
        // Run on the caller's own thread (rayon let it pick this job up while it waited): help
        // with the current job only, since the caller cannot publish another until we return.
        let on_caller_thread = thread::current().id() == self.caller;
        let mut seen = 0;
        let mut idle_since = Instant::now();
        let mut spins = 0u32;
        loop {
            if self.shutdown.load(Ordering::Acquire) {
                self.live.fetch_sub(1, Ordering::SeqCst);
                break;
            }
            let epoch = self.epoch.load(Ordering::Acquire);
            if epoch != seen {
                seen = epoch;
                let job = lock(&self.job).clone();
                if let Some(job) = job {
                    job.work(self.problem, &mut scratch);
                }
                idle_since = Instant::now();
                spins = 0;
                continue;
            }
            if on_caller_thread {
                self.live.fetch_sub(1, Ordering::SeqCst);
                break;
            }
            spin_loop();
            spins = spins.wrapping_add(1);
            if spins % SPINS_PER_CLOCK_CHECK != 0 {
                continue;
            }
            let idle = idle_since.elapsed();
            if idle >= IDLE_LIMIT {
                // Leave, unless a job arrived meanwhile and there is still room: the caller
                // counts `live` after bumping the epoch, we check the epoch after leaving `live`,
                // so either it spawns a replacement or we see its job (SeqCst on both sides).
                self.live.fetch_sub(1, Ordering::SeqCst);
                let rejoin = self.epoch.load(Ordering::SeqCst) != seen
                    && !self.shutdown.load(Ordering::SeqCst)
                    && self
                        .live
                        .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |live| {
                            (live < self.helpers).then_some(live + 1)
                        })
                        .is_ok();
                if !rejoin {
                    break;
                }
                idle_since = Instant::now();
            } else if (spins / SPINS_PER_CLOCK_CHECK) % CLOCK_CHECKS_PER_RAYON_YIELD == 0 {
                // Run pending rayon work (e.g. jobs a problem's own parallel code injected).
                let _ = rayon::yield_now();
            } else if idle >= IDLE_BEFORE_OS_YIELD {
                thread::yield_now();
            }
        }
        lock(&self.scratches).push(scratch);
    }

    /// Resumes a helper's panic on the calling thread.
    fn resume_helper_panic(&self) {
        if self.panicked.load(Ordering::Acquire) {
            match lock(&self.panic).take() {
                Some(payload) => panic::resume_unwind(payload),
                None => panic!("a team helper panicked"),
            }
        }
    }
}

/// Spawns helpers into the rayon scope hosting the team (a trait object, so that [`Team`] does
/// not carry the scope's invariant lifetime).
trait SpawnHelper {
    fn spawn_helper(&self);
}

struct ScopeSpawner<'r, 'scope, 'p, P: Problem> {
    scope: &'r rayon::Scope<'scope>,
    shared: &'scope Shared<'p, P>,
}

impl<P: Problem> SpawnHelper for ScopeSpawner<'_, '_, '_, P> {
    fn spawn_helper(&self) {
        let shared = self.shared;
        self.scope.spawn(move |_| shared.help());
    }
}

/// Sets the shutdown flag when the team's body returns or unwinds, so helpers leave and the
/// scope can end.
struct ShutdownOnDrop<'s, 'p, P: Problem>(&'s Shared<'p, P>);

impl<P: Problem> Drop for ShutdownOnDrop<'_, '_, P> {
    fn drop(&mut self) {
        self.0.shutdown.store(true, Ordering::SeqCst);
    }
}

/// The parallel part of a [`Team`].
struct Hot<'a, P: Problem> {
    shared: &'a Shared<'a, P>,
    spawner: &'a (dyn SpawnHelper + 'a),
}

impl<P: Problem> Clone for Hot<'_, P> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P: Problem> Copy for Hot<'_, P> {}

/// A population evaluator for the length of [`with_team`]: the calling thread plus, when
/// parallel, `rayon::current_num_threads() - 1` hot helpers on the rayon pool. Results are
/// bit-identical to [`evaluate_population`](super::evaluator::evaluate_population) whatever the
/// number of threads.
pub struct Team<'a, P: Problem> {
    problem: &'a P,
    hot: Option<Hot<'a, P>>,
    /// The calling thread's scratch.
    scratch: Option<P::Scratch>,
    /// The last job, reused when no helper still holds it.
    job: Option<Arc<Job>>,
}

/// Runs `body` with a [`Team`] for `problem`. With `parallel` and more than one rayon thread,
/// helper loops run on the current rayon pool (hosted by [`rayon::in_place_scope`], so `body`
/// runs on the calling thread) until `body` returns; otherwise the team is the calling thread
/// alone and no thread is involved. A panic of a helper is resumed on the calling thread.
pub fn with_team<P: Problem, R>(
    problem: &P,
    parallel: bool,
    body: impl FnOnce(Team<'_, P>) -> R,
) -> R {
    let threads = if parallel {
        rayon::current_num_threads()
    } else {
        1
    };
    if threads <= 1 {
        return body(Team {
            problem,
            hot: None,
            scratch: None,
            job: None,
        });
    }
    let shared = Shared {
        problem,
        helpers: threads - 1,
        caller: thread::current().id(),
        epoch: AtomicU64::new(0),
        job: Mutex::new(None),
        live: AtomicUsize::new(0),
        shutdown: AtomicBool::new(false),
        panicked: AtomicBool::new(false),
        panic: Mutex::new(None),
        scratches: Mutex::new(Vec::new()),
    };
    let result = rayon::in_place_scope(|scope| {
        let _shutdown = ShutdownOnDrop(&shared);
        let spawner = ScopeSpawner {
            scope,
            shared: &shared,
        };
        body(Team {
            problem,
            hot: Some(Hot {
                shared: &shared,
                spawner: &spawner,
            }),
            scratch: None,
            job: None,
        })
    });
    // The scope has waited for every helper: a panic the caller worked around (by rescuing the
    // rows) or finished before seeing is resumed now.
    shared.resume_helper_panic();
    result
}

impl<'a, P: Problem> Team<'a, P> {
    /// The problem.
    pub fn problem(&self) -> &'a P {
        self.problem
    }

    /// The threads evaluating (the caller included): 1 for a serial team.
    pub fn threads(&self) -> usize {
        self.hot.map_or(1, |hot| hot.shared.helpers + 1)
    }

    /// Evaluates the `results.len()` points stored row after row in `points` (each
    /// `problem.dimension()` long); evaluations are [`Evaluation::sanitized`].
    pub fn evaluate(&mut self, points: &[f64], results: &mut [Evaluation]) {
        let dimension = self.problem.dimension();
        let count = results.len();
        debug_assert_eq!(points.len(), count * dimension);
        let problem = self.problem;
        let scratch = self.scratch.get_or_insert_with(|| problem.scratch());
        let Some(hot) = self.hot.filter(|_| count >= 2) else {
            for (x, result) in points.chunks_exact(dimension).zip(results.iter_mut()) {
                *result = problem.evaluate(x, scratch).sanitized();
            }
            return;
        };
        let shared = hot.shared;
        shared.resume_helper_panic();
        let rows_per_claim =
            (count / ((shared.helpers + 1) * CLAIMS_PER_THREAD)).clamp(1, MAX_ROWS_PER_CLAIM);
        let fill = |job: &mut Job| job.fill(dimension, points, count, rows_per_claim);
        // Reuse the last job's buffers unless a helper still holds it.
        let mut reused = self.job.take();
        let job = match reused.as_mut().and_then(Arc::get_mut) {
            Some(job) => {
                fill(job);
                reused.unwrap_or_default()
            }
            None => {
                let mut job = Job::default();
                fill(&mut job);
                Arc::new(job)
            }
        };
        *lock(&shared.job) = Some(Arc::clone(&job));
        shared.epoch.fetch_add(1, Ordering::SeqCst);
        // Top the team up (helpers that timed out, or the first generation).
        loop {
            let live = shared.live.load(Ordering::SeqCst);
            if live >= shared.helpers {
                break;
            }
            if shared
                .live
                .compare_exchange(live, live + 1, Ordering::SeqCst, Ordering::SeqCst)
                .is_ok()
            {
                hot.spawner.spawn_helper();
            }
        }
        job.work(problem, scratch);
        // Afterwards every row is stored and visible here: the caller never waits for a helper.
        job.rescue(problem, scratch);
        *lock(&shared.job) = None;
        // A helper may have panicked on a row the caller then evaluated itself.
        shared.resume_helper_panic();
        job.read(results);
        self.job = Some(job);
    }
}

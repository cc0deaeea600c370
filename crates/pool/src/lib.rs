//! A fork-join pool for jobs of a few microseconds (a vector-env step, a gradient shard).
//!
//! # Why not rayon
//! A vector-env step is 10-50 us of work. On a virtual machine, waking a sleeping rayon
//! worker and waking the caller back costs about 25 us per `install` (`BENCHMARKS.md`),
//! so two threads stepped 64 envs *slower* than one. Here idle workers poll for the next
//! job for [`SPIN`] before they park (OpenMP runtimes make the same trade,
//! `KMP_BLOCKTIME`), so a hand-off costs well under a microsecond.
//!
//! # How work is shared
//! [`Pool::run`] publishes a job of `n` parts. Every thread, the caller included, claims
//! the next unclaimed part with one atomic increment and runs it, until none is left;
//! then the caller waits for the parts other threads claimed. Nobody is assigned a part
//! in advance, so a worker that the operating system does not schedule (another process
//! is busy on the machine) simply claims nothing and the caller does its share: two
//! threads are never much slower than one. A caller that must wait spins briefly and then
//! parks, which frees its core for the worker it waits for.
//!
//! # Soundness
//! The job borrows the caller's stack; the one `unsafe` block erases that borrow's
//! lifetime so workers can reach it. The closure is only called for a part that was
//! claimed (`claim < n`), and [`Pool::run`] does not return (or unwind) before every
//! claimed part has finished, so no call outlives the borrow. A worker that arrives late
//! finds every part claimed and never touches the closure; the job's bookkeeping is
//! reference counted, so a late worker never reads freed memory. Two threads may call
//! [`Pool::run`] on one pool at the same time: each job is its own allocation with its own
//! counters, and each caller waits only for its own parts.
//!
//! Results never depend on the thread count as long as each part writes only its own
//! data, which the safe helper [`Pool::for_each`] enforces by moving each part's data in.
#![warn(missing_docs)]

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::{JoinHandle, Thread};
use std::time::{Duration, Instant};

/// How long an idle worker polls for the next job before it parks, unless the pool was
/// given another time ([`Pool::with_spin`]).
pub const SPIN: Duration = Duration::from_micros(200);

/// How long a caller spins for parts claimed by other threads before it parks.
const WAIT_SPIN: Duration = Duration::from_micros(30);

/// The job's closure with its lifetime erased (see the crate docs for why this is sound).
type ErasedFn = *const (dyn Fn(usize) + Sync + 'static);

/// One call of [`Pool::run`]: the closure, its part count and the claim counters.
struct Job {
    f: ErasedFn,
    parts: usize,
    /// The next part to claim; values `>= parts` mean nothing is left.
    next: AtomicUsize,
    /// Parts finished (run to the end or unwound).
    done: AtomicUsize,
    /// A part unwound.
    panicked: AtomicBool,
    /// The caller, unparked when the last part finishes.
    caller: Thread,
}

// SAFETY: `f` points to a `Fn + Sync` closure, callable from any thread; it is only
// dereferenced while the caller of `run` keeps it alive (crate docs). The other fields are
// `Send + Sync` themselves.
unsafe impl Send for Job {}
unsafe impl Sync for Job {}

impl Job {
    /// Claims and runs parts until none is left; returns the first panic payload of a
    /// part run here, if any.
    fn work(&self) -> Option<Box<dyn std::any::Any + Send>> {
        let mut payload = None;
        loop {
            let i = self.next.fetch_add(1, SeqCst);
            if i >= self.parts {
                return payload;
            }
            // SAFETY: part `i < parts` is claimed and not finished, so the caller of
            // `run` is still waiting and the closure is alive (crate docs).
            let f = unsafe { &*self.f };
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| f(i))) {
                self.panicked.store(true, SeqCst);
                payload.get_or_insert(p);
            }
            if self.done.fetch_add(1, SeqCst) + 1 == self.parts {
                self.caller.unpark();
            }
        }
    }
}

struct Shared {
    /// Incremented once per job; a worker looks for work when it sees a new value.
    epoch: AtomicU64,
    /// The latest job.
    current: Mutex<Option<Arc<Job>>>,
    /// Workers parked on `wake`.
    sleeping: AtomicUsize,
    /// How long an idle worker polls before it parks, in nanoseconds.
    spin_ns: AtomicU64,
    stop: AtomicBool,
    lock: Mutex<()>,
    wake: Condvar,
}

/// A pool of worker threads plus the calling thread.
pub struct Pool {
    shared: Arc<Shared>,
    handles: Vec<JoinHandle<()>>,
    tuner: Mutex<Tuner>,
}

/// Runs a job shared with the workers (parallel) or kept to the caller (serial).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Parallel,
    Serial,
}

/// Chooses between sharing jobs with the workers and running them on the caller alone.
///
/// Sharing a job only pays when the workers actually run: if another process keeps the
/// cores busy, a worker can be descheduled in the middle of a part, and the caller then
/// waits for it for a whole time slice (milliseconds, for a job of microseconds). So the
/// pool measures the wall time per part of both modes, in windows of at least [`WINDOW`]
/// and [`WINDOW_RUNS`] jobs (longer than a scheduler's time slice), and uses the faster.
/// Sharing is the mode a pool starts in, but it must pay to be kept: it must take less
/// than 1 / [`SERIAL_MARGIN`] of the caller's time alone (be more than 5% faster). Where the
/// two are closer (cores that another process keeps busy), the caller works alone, so two
/// threads cost about what one does (BENCHMARKS.md, 2026-12-23: the systematic loss of up
/// to a fifth went; single short runs on a shared host still vary that much); on free
/// cores sharing is 1.3-2x faster and stays. The first windows (thread start-up, first
/// page faults) are not measured. While sharing, the caller alone is tried for one window
/// every [`PROBE_EVERY`] windows (about 1% of the time uncontended); while alone, sharing
/// is tried again after a spell that starts at [`SPELL_MIN`] windows and doubles after
/// each failed trial up to [`PROBE_EVERY`]. Which thread runs which part never changes a
/// result, so all of this affects speed only. One pool should serve one kind of job (the
/// vector env and the learner each have theirs), since times per part are compared.
///
/// In a pool whose workers poll longer than [`SPIN`] ([`Pool::with_spin`]), a job's time
/// also counts the caller's work after it, up to the next job, for as long as the workers
/// poll: polling workers compete for the cores with that work, which costs nothing on free
/// cores and a lot when another process is busy on them (the caller's serial work then
/// waits for a core a polling worker holds). Timing only the jobs would hide that cost and
/// keep sharing where the caller alone is faster. (The default pool, whose jobs follow
/// each other closely, times its jobs only, as it did before the option existed.)
#[derive(Clone, Debug)]
struct Tuner {
    mode: Mode,
    /// Whether the current window is a trial of the other mode.
    probing: bool,
    /// Windows to skip before measuring (start-up).
    warmup: u32,
    /// Windows since the mode was chosen.
    windows: u32,
    /// Windows the caller stays alone before sharing is tried again.
    spell: u32,
    /// Start of the current window.
    since: Instant,
    /// Jobs, parts and wall nanoseconds in the current window.
    runs: u32,
    parts: f64,
    wall: f64,
    /// Latest wall nanoseconds per part of each mode (`[parallel, serial]`).
    mean: [Option<f64>; 2],
    /// Jobs of more than one part run in each mode so far (`[parallel, serial]`).
    jobs: [u64; 2],
    /// Whether a job's time includes the caller's work up to the next job (up to the
    /// workers' polling time); set by [`Pool::with_spin`].
    count_gaps: bool,
    /// The latest job, recorded when the next one starts.
    pending: Option<Pending>,
}

/// A finished job whose time is not recorded yet.
#[derive(Clone, Copy, Debug)]
struct Pending {
    mode: Mode,
    parts: usize,
    /// Wall nanoseconds of the job itself.
    wall: f64,
    end: Instant,
}

/// Shortest window over which a mode is timed.
const WINDOW: Duration = Duration::from_millis(20);
/// Fewest jobs in a window.
const WINDOW_RUNS: u32 = 16;
/// Windows sharing between two trials of the caller alone.
const PROBE_EVERY: u32 = 100;
/// Shortest spell of the caller alone, in windows.
const SPELL_MIN: u32 = 5;
/// The caller alone is chosen when it takes less than this multiple of the time sharing
/// takes: above 1, so that sharing is kept only where it is clearly faster. (It was 0.9,
/// which kept sharing up to 11% slower than the caller alone: two threads were 5-30%
/// slower than one under a competing process.)
const SERIAL_MARGIN: f64 = 1.05;
/// Windows not measured at the start.
const WARMUP_WINDOWS: u32 = 2;

fn slot(mode: Mode) -> usize {
    match mode {
        Mode::Parallel => 0,
        Mode::Serial => 1,
    }
}

fn other(mode: Mode) -> Mode {
    match mode {
        Mode::Parallel => Mode::Serial,
        Mode::Serial => Mode::Parallel,
    }
}

impl Tuner {
    fn new() -> Self {
        Self {
            mode: Mode::Parallel,
            probing: false,
            warmup: WARMUP_WINDOWS,
            windows: 0,
            spell: SPELL_MIN,
            since: Instant::now(),
            runs: 0,
            parts: 0.0,
            wall: 0.0,
            mean: [None, None],
            jobs: [0, 0],
            count_gaps: false,
            pending: None,
        }
    }

    /// A job starts at `now`: records the previous job, with the caller's work since it
    /// ended up to `spin` (how long the workers polled after it) where gaps are counted.
    fn start(&mut self, now: Instant, spin: Duration) {
        if let Some(p) = self.pending.take() {
            let gap = if self.count_gaps {
                now.saturating_duration_since(p.end).min(spin)
            } else {
                Duration::ZERO
            };
            self.record(p.mode, p.parts, p.wall + gap.as_nanos() as f64);
        }
    }

    /// A job of `parts` parts in `mode` ran from `start` to `end`.
    fn finish(&mut self, mode: Mode, parts: usize, start: Instant, end: Instant) {
        self.jobs[slot(mode)] += 1;
        let wall = end.saturating_duration_since(start).as_nanos() as f64;
        self.pending = Some(Pending {
            mode,
            parts,
            wall,
            end,
        });
    }

    /// Whether serial beats parallel by the margin, given both means.
    fn serial_wins(&self) -> Option<bool> {
        match (self.mean[0], self.mean[1]) {
            (Some(p), Some(s)) => Some(s < SERIAL_MARGIN * p),
            _ => None,
        }
    }

    /// Records a job of `parts` parts that took `wall` nanoseconds in `mode`.
    fn record(&mut self, mode: Mode, parts: usize, wall: f64) {
        if mode != self.mode {
            return; // a job that started before the last switch
        }
        self.runs += 1;
        self.parts += parts as f64;
        self.wall += wall;
        if self.runs < WINDOW_RUNS || self.since.elapsed() < WINDOW {
            return;
        }
        let mine = self.wall / self.parts;
        self.since = Instant::now();
        (self.runs, self.parts, self.wall) = (0, 0.0, 0.0);
        if self.warmup > 0 {
            self.warmup -= 1;
            return;
        }
        self.mean[slot(self.mode)] = Some(mine);
        let was = self.mode;
        let best = match self.serial_wins() {
            Some(true) => Mode::Serial,
            Some(false) => Mode::Parallel,
            None => was,
        };
        if self.probing {
            // A trial just ended: keep whichever mode won.
            self.probing = false;
            if best == Mode::Serial && was == Mode::Parallel {
                // Sharing failed its trial: stay alone longer before the next one.
                self.spell = (self.spell * 2).min(PROBE_EVERY);
            }
            if best == Mode::Parallel && was == Mode::Parallel {
                self.spell = SPELL_MIN;
            }
            self.mode = best;
            self.windows = 0;
            return;
        }
        self.windows += 1;
        let due = match self.mode {
            Mode::Parallel => PROBE_EVERY,
            Mode::Serial => self.spell,
        };
        if best != self.mode {
            self.mode = best; // the other mode's latest window was better
            self.windows = 0;
        } else if self.mean[slot(other(self.mode))].is_none() || self.windows >= due {
            self.mode = other(self.mode);
            self.probing = true;
        }
    }
}

/// The cores this process may use (cgroup limits included), at least 1.
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pool")
            .field("threads", &self.threads())
            .finish()
    }
}

impl Pool {
    /// A pool that runs jobs on `threads` threads, the caller included, but never more
    /// than [`available_cores`]: threads beyond the cores only compete for them, and a
    /// spinning one delays the others. `threads = 0` counts as 1.
    ///
    /// # Panics
    /// If the operating system cannot start a thread.
    pub fn new(threads: usize, name: &str) -> Self {
        Self::with_exact_threads(threads.min(available_cores()), name)
    }

    /// As [`Pool::new`] but starts `threads - 1` workers even on fewer cores (tests of
    /// oversubscription and of concurrency on small machines).
    pub fn with_exact_threads(threads: usize, name: &str) -> Self {
        let workers = threads.max(1) - 1;
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            current: Mutex::new(None),
            sleeping: AtomicUsize::new(0),
            spin_ns: AtomicU64::new(SPIN.as_nanos() as u64),
            stop: AtomicBool::new(false),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let handles = (1..=workers)
            .map(|index| {
                let s = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("{name}-{index}"))
                    .spawn(move || worker(&s))
                    .expect("could not start a pool thread")
            })
            .collect();
        Self {
            shared,
            handles,
            tuner: Mutex::new(Tuner::new()),
        }
    }

    /// Threads that run jobs: the workers and the caller.
    pub fn threads(&self) -> usize {
        self.handles.len() + 1
    }

    /// Jobs of more than one part this pool has run shared with its workers and on the
    /// caller alone, in that order (the tuner's choices; a diagnostic of how much the
    /// second core was used, printed by `reppo bench train --phases`).
    pub fn job_modes(&self) -> (u64, u64) {
        let t = self.tuner.lock().unwrap_or_else(|e| e.into_inner());
        (t.jobs[0], t.jobs[1])
    }

    /// Runs `f(0)`, ..., `f(parts - 1)`, each exactly once, on this thread and the
    /// workers; returns when all have finished.
    ///
    /// # Panics
    /// After every part has finished, re-raises the first panic of a part run on this
    /// thread, or panics if a part run on a worker panicked.
    pub fn run(&self, parts: usize, f: &(dyn Fn(usize) + Sync)) {
        if parts == 0 {
            return;
        }
        if self.handles.is_empty() || parts == 1 {
            (0..parts).for_each(f);
            return;
        }
        let t0 = Instant::now();
        let mode = {
            let mut t = self.tuner.lock().unwrap_or_else(|e| e.into_inner());
            t.start(t0, self.spin());
            t.mode
        };
        match mode {
            Mode::Serial => (0..parts).for_each(f),
            Mode::Parallel => self.run_shared(parts, f),
        }
        let t1 = Instant::now();
        self.tuner
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .finish(mode, parts, t0, t1);
    }

    /// How long idle workers poll for the next job before they park.
    pub fn spin(&self) -> Duration {
        Duration::from_nanos(self.shared.spin_ns.load(SeqCst))
    }

    /// This pool with workers that poll for `spin` before they park (default [`SPIN`]).
    ///
    /// For a caller whose jobs are separated by serial work longer than [`SPIN`] (the
    /// learner: between two minibatches' gradient shards, their sum, clipping and Adam,
    /// about a millisecond): a parked worker can take longer to wake than the next job
    /// lasts, and the caller then does that job alone. The tuner counts the serial work
    /// up to `spin` in each job's time, so where polling workers slow the caller (another
    /// process busy on the cores) the pool stops sharing instead. Speed only: which thread
    /// runs which part never changes a result.
    pub fn with_spin(self, spin: Duration) -> Self {
        self.shared
            .spin_ns
            .store(spin.as_nanos().min(u64::MAX as u128) as u64, SeqCst);
        self.tuner
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .count_gaps = true;
        self
    }

    /// [`Pool::run`] with the parts shared among all threads.
    fn run_shared(&self, parts: usize, f: &(dyn Fn(usize) + Sync)) {
        // SAFETY: only the lifetime is changed. The pointer is dereferenced for claimed
        // parts only, and this function returns only after all of them have finished
        // (the wait below runs on every path, panics of parts are caught), so every
        // dereference happens while `f` is borrowed.
        let f_static: ErasedFn = unsafe {
            std::mem::transmute::<*const (dyn Fn(usize) + Sync + '_), ErasedFn>(
                f as *const (dyn Fn(usize) + Sync),
            )
        };
        let job = Arc::new(Job {
            f: f_static,
            parts,
            next: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            caller: std::thread::current(),
        });
        let s = &*self.shared;
        *s.current.lock().unwrap_or_else(|e| e.into_inner()) = Some(Arc::clone(&job));
        s.epoch.fetch_add(1, SeqCst);
        if s.sleeping.load(SeqCst) > 0 {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        let mine = job.work();
        // Wait for the parts other threads claimed: spin briefly, then park (the thread
        // finishing the last part unparks us), which frees this core for that thread.
        let t0 = Instant::now();
        while job.done.load(SeqCst) < parts {
            if t0.elapsed() < WAIT_SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::park_timeout(Duration::from_millis(1));
            }
        }
        if let Some(p) = mine {
            resume_unwind(p);
        }
        if job.panicked.load(SeqCst) {
            panic!("a part of a reppo-pool job panicked on a worker thread");
        }
    }

    /// Runs `f(i, part)` for every part of `parts`, in parallel; each part is moved to
    /// exactly one call, so parts holding disjoint `&mut` slices give results that do not
    /// depend on the thread count.
    pub fn for_each<P: Send>(&self, parts: Vec<P>, f: impl Fn(usize, P) + Sync) {
        let slots: Vec<Mutex<Option<P>>> = parts.into_iter().map(|p| Mutex::new(Some(p))).collect();
        self.run(slots.len(), &|i| {
            let part = slots[i].lock().unwrap_or_else(|e| e.into_inner()).take();
            if let Some(p) = part {
                f(i, p);
            }
        });
    }
}

fn worker(s: &Shared) {
    let mut seen = 0u64;
    loop {
        // Spin, then park, until a new epoch (or stop).
        let t0 = Instant::now();
        let spin = Duration::from_nanos(s.spin_ns.load(SeqCst));
        let mut polls = 0u32;
        loop {
            if s.stop.load(SeqCst) {
                return;
            }
            if s.epoch.load(SeqCst) != seen {
                break;
            }
            polls = polls.wrapping_add(1);
            if polls.is_multiple_of(256) && t0.elapsed() >= spin {
                let mut g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
                s.sleeping.fetch_add(1, SeqCst);
                while s.epoch.load(SeqCst) == seen && !s.stop.load(SeqCst) {
                    g = s.wake.wait(g).unwrap_or_else(|e| e.into_inner());
                }
                s.sleeping.fetch_sub(1, SeqCst);
                break;
            }
            std::hint::spin_loop();
        }
        if s.stop.load(SeqCst) {
            return;
        }
        seen = s.epoch.load(SeqCst);
        let job = s.current.lock().unwrap_or_else(|e| e.into_inner()).clone();
        if let Some(job) = job {
            // A panic in a part is recorded in the job (the caller reports it).
            drop(job.work());
        }
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        self.shared.stop.store(true, SeqCst);
        {
            let _g = self.shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            self.shared.wake.notify_all();
        }
        for h in self.handles.drain(..) {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_part_runs_exactly_once_per_job() {
        let pool = Pool::with_exact_threads(4, "t");
        assert_eq!(pool.threads(), 4);
        let counts: Vec<AtomicUsize> = (0..7).map(|_| AtomicUsize::new(0)).collect();
        for _ in 0..20_000 {
            pool.run(7, &|i| {
                counts[i].fetch_add(1, SeqCst);
            });
        }
        for c in &counts {
            assert_eq!(c.load(SeqCst), 20_000);
        }
    }

    #[test]
    fn workers_that_poll_longer_still_park_and_wake() {
        let pool = Pool::with_exact_threads(2, "t").with_spin(Duration::from_millis(2));
        assert_eq!(pool.spin(), Duration::from_millis(2));
        let hits = AtomicUsize::new(0);
        for _ in 0..3 {
            std::thread::sleep(Duration::from_millis(20)); // past the polling: parked
            pool.run(2, &|i| {
                hits.fetch_add(i + 1, SeqCst);
            });
        }
        assert_eq!(hits.load(SeqCst), 3 * (1 + 2));
    }

    #[test]
    fn parked_workers_wake_for_the_next_job() {
        let pool = Pool::with_exact_threads(2, "t");
        let hits = AtomicUsize::new(0);
        for _ in 0..5 {
            std::thread::sleep(SPIN * 10); // long enough for the worker to park
            pool.run(2, &|i| {
                hits.fetch_add(i + 1, SeqCst);
            });
        }
        assert_eq!(hits.load(SeqCst), 5 * (1 + 2));
    }

    #[test]
    fn parts_may_write_disjoint_borrowed_slices() {
        let pool = Pool::with_exact_threads(2, "t");
        let mut data = vec![0u32; 1000];
        let parts: Vec<&mut [u32]> = data.chunks_mut(100).collect();
        pool.for_each(parts, |i, part| {
            part.iter_mut().for_each(|x| *x = i as u32 + 1)
        });
        for (i, c) in data.chunks(100).enumerate() {
            assert!(c.iter().all(|&x| x == i as u32 + 1));
        }
    }

    #[test]
    fn a_worker_panic_reaches_the_caller_and_the_pool_survives() {
        let pool = Pool::with_exact_threads(2, "t");
        for _ in 0..50 {
            let r = catch_unwind(AssertUnwindSafe(|| {
                pool.run(8, &|i| assert!(i != 5, "part 5 fails"));
            }));
            assert!(r.is_err());
        }
        let hits = AtomicUsize::new(0);
        pool.run(8, &|_| {
            hits.fetch_add(1, SeqCst);
        });
        assert_eq!(hits.load(SeqCst), 8);
    }

    #[test]
    fn a_caller_panic_waits_for_the_other_parts_first() {
        let pool = Pool::with_exact_threads(2, "t");
        let finished = AtomicUsize::new(0);
        let r = catch_unwind(AssertUnwindSafe(|| {
            pool.run(4, &|i| {
                if i == 0 {
                    panic!("first part fails");
                }
                std::thread::sleep(Duration::from_millis(5));
                finished.fetch_add(1, SeqCst);
            });
        }));
        assert!(r.is_err());
        assert_eq!(
            finished.load(SeqCst),
            3,
            "run returned before the other parts finished"
        );
    }

    /// The bug this pool replaces: `SpinPool::run(&self)` was reachable from two threads
    /// at once through `Sync` and raced on its single job slot. Here each call is its own
    /// job; hammer one pool from four threads and check every part ran exactly once.
    #[test]
    fn regression_concurrent_run_calls_from_several_threads_are_sound() {
        let pool = Pool::with_exact_threads(3, "t");
        std::thread::scope(|s| {
            for t in 0..4usize {
                let pool = &pool;
                s.spawn(move || {
                    for round in 0..2_000usize {
                        let parts = 1 + (t + round) % 9;
                        let hits: Vec<AtomicUsize> =
                            (0..parts).map(|_| AtomicUsize::new(0)).collect();
                        let local = vec![round; parts]; // borrowed from this thread's stack
                        pool.run(parts, &|i| {
                            assert_eq!(local[i], round);
                            hits[i].fetch_add(1, SeqCst);
                        });
                        assert!(hits.iter().all(|h| h.load(SeqCst) == 1));
                    }
                });
            }
        });
    }

    /// Feeds the tuner windows of given mean times per part (the logic only: windows are
    /// closed by faking their start time, nothing is timed).
    fn feed(t: &mut Tuner, parallel_ns: f64, serial_ns: f64, windows: usize) -> Vec<Mode> {
        let mut modes = Vec::new();
        for _ in 0..windows {
            let m = t.mode;
            modes.push(m);
            let ns = if m == Mode::Parallel {
                parallel_ns
            } else {
                serial_ns
            };
            for _ in 0..WINDOW_RUNS {
                t.since = Instant::now() - WINDOW;
                t.record(m, 1, ns);
            }
        }
        modes
    }

    /// Feeds the tuner jobs through `start` / `finish` with made-up instants: each job
    /// takes `job_ns` in its mode and the caller then works `tail_ns` before the next.
    fn feed_cycles(
        t: &mut Tuner,
        [parallel, serial]: [(u64, u64); 2],
        spin: Duration,
        windows: usize,
    ) -> Vec<Mode> {
        t.count_gaps = true;
        let mut modes = Vec::new();
        let mut now = Instant::now();
        for _ in 0..windows {
            let m = t.mode;
            modes.push(m);
            let (job, tail) = if m == Mode::Parallel {
                parallel
            } else {
                serial
            };
            for _ in 0..WINDOW_RUNS {
                t.since = Instant::now() - WINDOW;
                t.start(now, spin);
                let end = now + Duration::from_nanos(job);
                t.finish(m, 2, now, end);
                now = end + Duration::from_nanos(tail);
            }
        }
        modes
    }

    #[test]
    fn a_jobs_time_counts_the_callers_work_after_it_up_to_the_spin() {
        let mut t = Tuner::new();
        t.warmup = 0;
        t.count_gaps = true;
        let t0 = Instant::now();
        let ms = Duration::from_millis(1);
        t.finish(Mode::Parallel, 2, t0, t0 + ms);
        assert_eq!(t.runs, 0, "recorded only when the next job starts");
        t.start(t0 + 6 * ms, 2 * ms); // 5 ms of the caller's work, 2 ms of polling
        assert_eq!((t.runs, t.wall), (1, 3e6));
        t.finish(Mode::Parallel, 2, t0 + 6 * ms, t0 + 7 * ms);
        t.start(t0 + 7 * ms + ms / 2, 2 * ms);
        assert_eq!((t.runs, t.wall), (2, 3e6 + 1.5e6));
        assert_eq!(t.jobs, [2, 0]);
        // The default pool times the jobs alone.
        let mut t = Tuner::new();
        t.finish(Mode::Parallel, 2, t0, t0 + ms);
        t.start(t0 + 6 * ms, SPIN);
        assert_eq!((t.runs, t.wall), (1, 1e6));
        assert!(
            Pool::with_exact_threads(2, "t")
                .with_spin(ms)
                .tuner
                .lock()
                .unwrap()
                .count_gaps
        );
    }

    /// The longer polling tried for the learner (BENCHMARKS.md, 2026-12-21) made two
    /// threads slower than one under a busy process: the jobs got shorter, but polling
    /// workers slowed the caller's work between them, which the tuner did not time.
    #[test]
    fn regression_sharing_stops_when_polling_slows_the_callers_work_between_jobs() {
        // Windows (after the first 20 of 300) in `mode`, for cycles of (job, work after
        // it) in ns, shared and alone.
        let count = |cycles: [(u64, u64); 2], mode: Mode| {
            let modes = feed_cycles(&mut Tuner::new(), cycles, Duration::from_millis(3), 300);
            modes[20..].iter().filter(|m| **m == mode).count()
        };
        // Shared jobs are faster (1.0 against 1.6 ms) but the caller's 1 ms between them
        // takes 2 ms while a worker polls: 3.0 against 2.6 per cycle.
        let parallel = count(
            [(1_000_000, 2_000_000), (1_600_000, 1_000_000)],
            Mode::Parallel,
        );
        assert!(parallel <= 12, "{parallel} shared windows out of 280");
        // Free cores: the work between jobs takes as long either way, and sharing stays.
        let serial = count(
            [(1_000_000, 1_000_000), (1_600_000, 1_000_000)],
            Mode::Serial,
        );
        assert!(serial <= 6, "{serial} serial windows out of 280");
    }

    #[test]
    fn every_job_of_several_parts_is_counted_in_one_mode() {
        let pool = Pool::with_exact_threads(2, "t");
        for _ in 0..50 {
            pool.run(3, &|_| {});
        }
        pool.run(1, &|_| {}); // a single part is never shared, and not counted
        let (shared, alone) = pool.job_modes();
        assert_eq!(shared + alone, 50);
        assert_eq!(Pool::new(1, "t").job_modes(), (0, 0));
    }

    #[test]
    fn the_tuner_shares_when_sharing_pays_and_stops_when_it_does_not() {
        let mut t = Tuner::new();
        // Free cores: sharing takes half the time; the caller alone is tried about 1%.
        let modes = feed(&mut t, 1.0, 2.0, 1000);
        let serial = modes[100..].iter().filter(|m| **m == Mode::Serial).count();
        assert!(serial <= 12, "{serial} serial windows out of 900");
        assert_eq!(t.mode, Mode::Parallel);
        // Busy cores: sharing takes 1.6x longer; within a couple of windows the caller
        // works alone, and sharing trials become rare.
        let modes = feed(&mut t, 1.6, 1.0, 1000);
        let parallel = modes[10..].iter().filter(|m| **m == Mode::Parallel).count();
        assert!(parallel <= 25, "{parallel} parallel windows out of 990");
        // The cores free up again: sharing comes back after at most one spell.
        let modes = feed(&mut t, 1.0, 2.0, 300);
        let late = &modes[PROBE_EVERY as usize + 2..];
        assert!(
            late.iter().filter(|m| **m == Mode::Serial).count() <= 2,
            "{late:?}"
        );
        // Sharing that barely pays (3% faster) is not kept; sharing 20% faster is.
        let mut t = Tuner::new();
        feed(&mut t, 1.0, 1.03, 500);
        assert_eq!(t.mode, Mode::Serial);
        let mut t = Tuner::new();
        feed(&mut t, 1.0, 1.2, 500);
        assert_eq!(t.mode, Mode::Parallel);
    }

    /// Regression: with the old margin (0.9) sharing was kept while up to 11% slower than
    /// the caller alone, so two threads lost to one under a competing process.
    #[test]
    fn sharing_a_little_slower_than_the_caller_alone_is_not_kept() {
        let mut t = Tuner::new();
        let modes = feed(&mut t, 1.05, 1.0, 500);
        let parallel = modes[10..].iter().filter(|m| **m == Mode::Parallel).count();
        assert!(parallel <= 25, "{parallel} parallel windows out of 490");
        assert_eq!(t.mode, Mode::Serial);
    }

    #[test]
    fn more_threads_than_cores_are_not_started() {
        let pool = Pool::new(100_000, "t");
        assert!(pool.threads() <= available_cores());
        assert_eq!(Pool::new(0, "t").threads(), 1);
    }
}

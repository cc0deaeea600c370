//! A fork-join pool whose workers spin briefly between jobs instead of sleeping at once.
//!
//! Why not rayon: a vector-env step is 10-50 us of work, and on a virtual machine waking a
//! sleeping rayon worker and waking the caller back costs about 25 us per
//! `install` (`BENCHMARKS.md`), so two threads stepped 64 envs *slower* than one. Here
//! the workers poll an epoch counter for [`SPIN`] after each job (a hand-off then
//! costs well under a microsecond) and only then park on a condvar; a job wakes parked
//! workers. OpenMP runtimes make the same trade (`KMP_BLOCKTIME`).
//!
//! The pool runs one closure `f` as `f(0)` on the calling thread and `f(1)`, ...,
//! `f(workers)` on the workers, and returns when all have finished, so `f` may borrow
//! from the caller's stack. A panic in any part is re-raised in the caller after every
//! part has finished.

use std::cell::UnsafeCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle worker polls for the next job before it parks.
pub const SPIN: Duration = Duration::from_micros(200);

type Job = *const (dyn Fn(usize) + Sync);

struct Shared {
    /// Incremented once per job; a worker runs a job when it sees a new value.
    epoch: AtomicU64,
    /// Workers that have not finished the current job.
    remaining: AtomicUsize,
    /// Workers parked on `wake`.
    sleeping: AtomicUsize,
    stop: AtomicBool,
    panicked: AtomicBool,
    lock: Mutex<()>,
    wake: Condvar,
    /// The current job. Written by the caller only while no job runs (`remaining == 0`)
    /// and before the epoch store that publishes it; read by workers after they see it.
    job: UnsafeCell<Option<Job>>,
}

// SAFETY: `job` is written only while no worker reads it (see its doc); every other field
// is a synchronisation primitive.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// A pool of `workers` spinning threads plus the calling thread.
pub struct SpinPool {
    shared: Arc<Shared>,
    handles: Vec<JoinHandle<()>>,
}

impl SpinPool {
    /// Starts `workers` threads named `{name}-{i}`.
    ///
    /// # Panics
    /// If the operating system cannot start a thread.
    pub fn new(workers: usize, name: &str) -> Self {
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            remaining: AtomicUsize::new(0),
            sleeping: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            panicked: AtomicBool::new(false),
            lock: Mutex::new(()),
            wake: Condvar::new(),
            job: UnsafeCell::new(None),
        });
        let handles = (1..=workers)
            .map(|index| {
                let s = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("{name}-{index}"))
                    .spawn(move || worker(&s, index))
                    .expect("could not start a pool thread")
            })
            .collect();
        Self { shared, handles }
    }

    /// Threads that run a job: the workers and the caller.
    pub fn threads(&self) -> usize {
        self.handles.len() + 1
    }

    /// Runs `f(0)` here and `f(1..=workers)` on the workers; returns when all are done.
    ///
    /// # Panics
    /// Re-raises a panic of `f(0)`, or panics if a worker's part panicked.
    pub fn run(&self, f: &(dyn Fn(usize) + Sync)) {
        let s = &*self.shared;
        // SAFETY: the pointer is only dereferenced by workers while this call waits for
        // them (`Wait` below, also on unwind), so the borrow outlives every use.
        let job: Job = unsafe { std::mem::transmute::<*const (dyn Fn(usize) + Sync + '_), Job>(f) };
        // SAFETY: no job is running (the previous `run` waited for `remaining == 0`).
        unsafe { *s.job.get() = Some(job) };
        s.panicked.store(false, SeqCst);
        s.remaining.store(self.handles.len(), SeqCst);
        s.epoch.fetch_add(1, SeqCst);
        if s.sleeping.load(SeqCst) > 0 {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        let wait = Wait(s);
        f(0);
        drop(wait);
        if s.panicked.swap(false, SeqCst) {
            panic!("a SpinPool worker panicked");
        }
    }
}

/// Waits for the workers of the current job, also when the caller's part unwinds.
struct Wait<'a>(&'a Shared);

impl Drop for Wait<'_> {
    fn drop(&mut self) {
        let t0 = Instant::now();
        while self.0.remaining.load(SeqCst) > 0 {
            if t0.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }
}

fn worker(s: &Shared, index: usize) {
    let mut seen = 0u64;
    loop {
        // Spin, then park, until a new epoch (or stop).
        let t0 = Instant::now();
        let mut polls = 0u32;
        loop {
            if s.stop.load(SeqCst) {
                return;
            }
            if s.epoch.load(SeqCst) != seen {
                break;
            }
            polls = polls.wrapping_add(1);
            if polls.is_multiple_of(256) && t0.elapsed() >= SPIN {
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
        // SAFETY: published before the epoch store we observed; valid until `remaining`
        // reaches 0, which happens only after this call returns.
        let job = unsafe { (*s.job.get()).expect("a job is published with its epoch") };
        let f = unsafe { &*job };
        if catch_unwind(AssertUnwindSafe(|| f(index))).is_err() {
            s.panicked.store(true, SeqCst);
        }
        s.remaining.fetch_sub(1, SeqCst);
    }
}

impl Drop for SpinPool {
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
    fn every_part_runs_once_per_job() {
        let pool = SpinPool::new(3, "t");
        assert_eq!(pool.threads(), 4);
        let counts: Vec<AtomicUsize> = (0..4).map(|_| AtomicUsize::new(0)).collect();
        for _ in 0..20_000 {
            pool.run(&|i| {
                counts[i].fetch_add(1, SeqCst);
            });
        }
        for c in &counts {
            assert_eq!(c.load(SeqCst), 20_000);
        }
    }

    #[test]
    fn parked_workers_wake_for_the_next_job() {
        let pool = SpinPool::new(1, "t");
        let hits = AtomicUsize::new(0);
        for _ in 0..5 {
            std::thread::sleep(SPIN * 10); // long enough for the worker to park
            pool.run(&|i| {
                hits.fetch_add(i + 1, SeqCst);
            });
        }
        assert_eq!(hits.load(SeqCst), 5 * (1 + 2));
    }

    #[test]
    fn parts_may_write_disjoint_borrowed_slices() {
        let pool = SpinPool::new(1, "t");
        let mut data = vec![0u32; 1000];
        let (a, b) = data.split_at_mut(500);
        let parts = [Mutex::new(Some(a)), Mutex::new(Some(b))];
        pool.run(&|i| {
            let part = parts[i].lock().unwrap().take().unwrap();
            part.iter_mut().for_each(|x| *x = i as u32 + 1);
        });
        assert!(data[..500].iter().all(|&x| x == 1) && data[500..].iter().all(|&x| x == 2));
    }

    #[test]
    fn a_worker_panic_reaches_the_caller_and_the_pool_survives() {
        let pool = SpinPool::new(1, "t");
        let r = catch_unwind(AssertUnwindSafe(|| {
            pool.run(&|i| assert!(i == 0, "worker part fails"));
        }));
        assert!(r.is_err());
        let hits = AtomicUsize::new(0);
        pool.run(&|_| {
            hits.fetch_add(1, SeqCst);
        });
        assert_eq!(hits.load(SeqCst), 2);
    }

    #[test]
    fn a_caller_panic_waits_for_the_workers_first() {
        let pool = SpinPool::new(1, "t");
        let finished = AtomicBool::new(false);
        let r = catch_unwind(AssertUnwindSafe(|| {
            pool.run(&|i| {
                if i == 0 {
                    panic!("caller part fails");
                }
                std::thread::sleep(Duration::from_millis(20));
                finished.store(true, SeqCst);
            });
        }));
        assert!(r.is_err());
        assert!(
            finished.load(SeqCst),
            "run returned before the worker finished"
        );
    }
}

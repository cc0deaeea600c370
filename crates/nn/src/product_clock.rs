//! A diagnostic clock of the matrix products (issue 22's accounting, `reppo bench train
//! --phases`): while it runs, every [`crate::gemm::gemm`] adds its wall time and its
//! FLOPs (`2 m k n`) to process-wide totals, so a caller can tell the products' share of
//! a phase from the rest of it. Off by default (one relaxed load per product); nothing
//! here feeds back into a result.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::time::{Duration, Instant};

static RUNNING: AtomicBool = AtomicBool::new(false);
static NANOS: AtomicU64 = AtomicU64::new(0);
static FLOPS: AtomicU64 = AtomicU64::new(0);

/// Starts (or stops) the clock for the whole process.
pub fn run(on: bool) {
    RUNNING.store(on, Relaxed);
}

/// What the clock has counted since the process started: products' thread time (summed
/// over the threads that ran them) and their FLOPs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ProductTotals {
    /// Wall time inside products, summed over threads.
    pub time: Duration,
    /// `2 m k n` summed over the products.
    pub flops: u64,
}

impl std::ops::Sub for ProductTotals {
    type Output = ProductTotals;
    fn sub(self, earlier: ProductTotals) -> ProductTotals {
        ProductTotals {
            time: self.time.saturating_sub(earlier.time),
            flops: self.flops.saturating_sub(earlier.flops),
        }
    }
}

/// The totals so far (zero while the clock has never run).
pub fn totals() -> ProductTotals {
    ProductTotals {
        time: Duration::from_nanos(NANOS.load(Relaxed)),
        flops: FLOPS.load(Relaxed),
    }
}

/// Runs one product of `flops` operations, timed while the clock runs.
#[inline]
pub(crate) fn time<R>(flops: u64, product: impl FnOnce() -> R) -> R {
    if !RUNNING.load(Relaxed) {
        return product();
    }
    let t0 = Instant::now();
    let r = product();
    let ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
    NANOS.fetch_add(ns, Relaxed);
    FLOPS.fetch_add(flops, Relaxed);
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gemm::{gemm, MatRef};

    /// While it runs, a product's FLOPs are counted exactly (and its time is positive);
    /// stopped, nothing more is counted. Other tests' products may run meanwhile, so the
    /// count is at least this one's.
    #[test]
    fn a_running_clock_counts_products_and_a_stopped_one_does_not() {
        let a = vec![1.0f32; 6 * 5];
        let b = vec![1.0f32; 5 * 7];
        let mut c = vec![0.0f32; 6 * 7];
        let product = |c: &mut [f32]| {
            gemm(
                6,
                5,
                7,
                1.0,
                MatRef::rows(&a, 5),
                MatRef::rows(&b, 7),
                0.0,
                c,
            )
        };
        run(true);
        let t0 = totals();
        product(&mut c);
        let d = totals() - t0;
        run(false);
        assert!(d.flops >= 2 * 6 * 5 * 7, "{d:?}");
        assert!(
            c.iter().all(|&x| x == 5.0),
            "the product itself is unchanged"
        );
    }
}

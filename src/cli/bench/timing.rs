//! Medians of repeated timings: batches of repeated calls, each batch about `target` long.

use std::time::{Duration, Instant};

/// Median and minimum time per call [us].
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    pub median: f64,
    pub min: f64,
}

/// How long and how often to measure.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Wall time of one batch.
    pub batch: Duration,
    /// Batches per measurement (odd, so the median is one of them).
    pub batches: usize,
}

/// Times `call` (which must do one unit of work per call, and may carry state from one call
/// to the next): a warm-up batch of `budget.batch` counts the calls per batch (at least one),
/// then `budget.batches` batches of that many calls; the median and minimum of the time per
/// call. `call` returns `Err` to stop: the error is passed on.
pub fn time<F>(budget: Budget, mut call: F) -> Result<Timing, String>
where
    F: FnMut() -> Result<(), String>,
{
    let t0 = Instant::now();
    let mut per_batch = 0usize;
    while per_batch == 0 || t0.elapsed() < budget.batch {
        call()?;
        per_batch += 1;
    }
    let mut samples = Vec::with_capacity(budget.batches);
    for _ in 0..budget.batches {
        let t = Instant::now();
        for _ in 0..per_batch {
            call()?;
        }
        samples.push(t.elapsed().as_secs_f64() * 1e6 / per_batch as f64);
    }
    samples.sort_by(f64::total_cmp);
    Ok(Timing {
        median: samples[samples.len() / 2],
        min: samples[0],
    })
}

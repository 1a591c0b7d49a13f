//! What the benchmarks share: medians over batches of calls, robust against the slow
//! batches a shared, noisy host gives.

use std::time::Instant;

/// The median of the samples (the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median time per call over `batches` batches of `per_batch` calls, in nanoseconds; `f`
/// gets the running call count.
pub fn time_per_call(batches: usize, per_batch: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut k = 0;
    let samples = (0..batches)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..per_batch {
                f(k);
                k += 1;
            }
            start.elapsed().as_nanos() as f64 / per_batch as f64
        })
        .collect();
    median(samples)
}

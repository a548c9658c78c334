//! Training runs side by side: on a CPU with few cores, a small network's libtorch operators
//! spread over several threads spend much of their time synchronising, so K independent runs
//! on K OS threads with one libtorch thread each do more updates per second in aggregate
//! (`cargo bench -p learn --bench arrangement`, figures in `docs/benchmarks.md`). Each run's
//! arithmetic is then the same as training it alone with one thread, so its weights are too.

/// Runs `work` on every item, each on its own OS thread with one libtorch thread, and returns
/// the results in item order. libtorch's thread count is restored afterwards.
pub fn parallel_runs<T: Send, R: Send>(
    items: &mut [T],
    work: impl Fn(usize, &mut T) -> R + Sync,
) -> Vec<R> {
    let before = tch::get_num_threads();
    tch::set_num_threads(1);
    let results = std::thread::scope(|scope| {
        let work = &work;
        let handles: Vec<_> = items
            .iter_mut()
            .enumerate()
            .map(|(i, item)| {
                scope.spawn(move || {
                    // The OpenMP and MKL thread counts are per OS thread.
                    tch::set_num_threads(1);
                    work(i, item)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    });
    tch::set_num_threads(before);
    results
}

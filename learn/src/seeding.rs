//! Seeded weight initialisation. libtorch draws initial weights from one process-wide
//! generator, so two networks built at once on different threads would interleave their
//! draws and neither would get its seed's weights. Every constructor seeds and draws under
//! this one lock.

use std::sync::Mutex;

static GLOBAL_GENERATOR: Mutex<()> = Mutex::new(());

/// Runs `init` with libtorch's global generator seeded by `seed` and held by this thread.
pub fn with_seed<T>(seed: u64, init: impl FnOnce() -> T) -> T {
    let _held = GLOBAL_GENERATOR
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    tch::manual_seed(seed as i64);
    init()
}

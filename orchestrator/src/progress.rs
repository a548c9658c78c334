//! Progress bars and the interrupt flag: Ctrl-C asks the running stage to stop at a safe point
//! (training saves a checkpoint, featurization finishes its shard); running again resumes.

use std::sync::atomic::{AtomicBool, Ordering};

use indicatif::{ProgressBar, ProgressStyle};

pub static STOP: AtomicBool = AtomicBool::new(false);

/// Installs the Ctrl-C handler once.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: finishing the current step and saving; press Ctrl-C again to quit at once");
    });
}

pub fn stopped() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// A bar with a stage label, `done/total`, rate and ETA.
pub fn bar(label: &str, total: u64) -> ProgressBar {
    let pb = ProgressBar::new(total);
    let style = ProgressStyle::with_template(
        "{prefix:>12} [{bar:30}] {pos}/{len} {per_sec} eta {eta} {msg}",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .progress_chars("=> ");
    pb.set_style(style);
    pb.set_prefix(label.to_string());
    pb
}

//! Choosing the device: `auto` takes CUDA when present; asking for CUDA where there is none is an error.

use serde::{Deserialize, Serialize};
use tch::{Cuda, Device};

use crate::error::{LearnError, Result};

/// Where a run computes: `auto` takes CUDA when present (config `train.device`, `--device`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum DeviceChoice {
    /// CUDA when libtorch sees a device, the CPU otherwise.
    #[default]
    Auto,
    /// The CPU, even where CUDA is present.
    Cpu,
    /// CUDA device 0; an error where libtorch sees none.
    Cuda,
}

impl DeviceChoice {
    /// The name configs and the command line use.
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Cpu => "cpu",
            Self::Cuda => "cuda",
        }
    }
}

impl std::fmt::Display for DeviceChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Resolves a choice to a libtorch device (`Cuda` → `cuda:0`); [`LearnError::Device`] when
/// CUDA is requested and libtorch sees none.
pub fn select(requested: DeviceChoice) -> Result<Device> {
    match requested {
        DeviceChoice::Auto => Ok(Device::cuda_if_available()),
        DeviceChoice::Cpu => Ok(Device::Cpu),
        DeviceChoice::Cuda if Cuda::is_available() => Ok(Device::Cuda(0)),
        DeviceChoice::Cuda => Err(LearnError::Device {
            requested: requested.name().into(),
            reason: "libtorch sees no CUDA device (is the CUDA build of torch installed?)".into(),
        }),
    }
}

/// A short description of the device and libtorch build, for run records.
pub fn describe(device: Device) -> String {
    let threads = tch::get_num_threads();
    match device {
        Device::Cuda(i) => format!("cuda:{i} ({} CUDA devices)", Cuda::device_count()),
        _ => format!("cpu ({threads} threads)"),
    }
}

/// MKL's conditional numerical reproducibility: with the default code branch, strict mode
/// makes a matrix product's rows independent of the memory alignment and neighbours of the
/// batch they are computed in, so an episode evaluated in a part on another machine equals
/// the same episode of a one-process run (a few per cent slower products). A user's own
/// `MKL_CBWR` wins. Call before libtorch makes its first product (binaries call it first).
pub fn reproducible_math() {
    if std::env::var_os("MKL_CBWR").is_none() {
        std::env::set_var("MKL_CBWR", "AUTO,STRICT");
    }
}

/// Fixed glibc malloc thresholds, so the few-MB buffers of a batch (the tensors and gathered
/// observations of scout training and prediction) stay in the heap between batches. glibc maps every block over its mmap threshold (128 KiB until a
/// larger block is freed, which raises it) straight from the kernel and unmaps it on free,
/// so each batch was faulted in and zeroed anew: on 2,000 synthetic scenarios the score
/// stage spent 41 s of 75 in the kernel, where a process that had happened to free a large
/// block first spent 5 s (docs/benchmarks.md, growth). Blocks under 32 MiB come from the
/// heap, which keeps up to 64 MiB free at its top. No effect on results; a no-op off glibc.
pub fn keep_batch_buffers() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before other threads start.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
    }
}

//! Choosing the device: `auto` takes CUDA when present; asking for CUDA where there is none is an error.

use tch::{Cuda, Device};

use crate::error::{LearnError, Result};

pub fn select(requested: &str) -> Result<Device> {
    match requested {
        "auto" => Ok(Device::cuda_if_available()),
        "cpu" => Ok(Device::Cpu),
        "cuda" if Cuda::is_available() => Ok(Device::Cuda(0)),
        "cuda" => Err(LearnError::Device {
            requested: requested.into(),
            reason: "libtorch sees no CUDA device (is the CUDA build of torch installed?)".into(),
        }),
        other => Err(LearnError::Device {
            requested: other.into(),
            reason: "it is not one of auto, cpu, cuda".into(),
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

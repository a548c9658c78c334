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

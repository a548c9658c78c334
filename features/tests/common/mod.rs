//! Locating the shared data directory for tests: see [`features::testing::shared_file`].

#[allow(unused_imports)]
pub use features::testing::{read_one, shared_file};

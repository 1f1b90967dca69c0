//! The integration tests that need a GPU adapter.

mod gpu_consistency;

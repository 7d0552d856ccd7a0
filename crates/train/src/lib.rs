//! The `train` library: everything the `train` binary does, callable from tests.
//!
//! Modules compose the core crate's one-way data flow (readers → swing-twist → look-up map →
//! samples → discriminator); this crate adds the CPU trainer and the command-line jobs.

pub mod audit;
pub mod bench;
pub mod data;
pub mod eval;
pub mod maps;
pub mod mlp;
pub mod pipeline;
pub mod plot;
pub mod progress;
pub mod robust;
pub mod scan;

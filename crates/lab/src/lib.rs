//! Experiments: the paper's section-4 grid as independent, resumable runs on parallel
//! workers, two-level bootstrap statistics over seeds, and the generated report
//! (`reppo reproduce`).
#![warn(missing_docs)]

mod error;
pub mod grid;
pub mod paper;
pub mod report;
pub mod stats;

pub use error::LabError;
pub use grid::{grid, run_all, ReproduceConfig, RunSpec};
pub use report::{write_report, RunInfo};

//! Experiments: the paper's section-4 grid as independent, resumable runs on parallel
//! workers, two-level bootstrap statistics over seeds, and the generated report
//! (`reppo reproduce`).
#![warn(missing_docs)]

mod error;
pub mod grid;
pub mod options;
pub mod paper;
pub mod plan;
pub mod report;
mod report_reading;
pub mod rliable;
pub mod stats;
pub mod study;
mod study_ladder;
pub mod study_report;
pub mod study_sections;
pub mod zero_shot;

pub use error::LabError;
pub use grid::{grid, run_all, ReproduceConfig, RunSpec};
pub use options::GridOptions;
pub use plan::Grid;
pub use report::{write_report, RunInfo};
pub use study::{run_study, StudyConfig};
pub use study_report::{write_study_report, write_study_report_with};

//! What can go wrong in an experiment grid, each naming the run, file or setting.

use reppo_ppo::CheckpointError;
use reppo_run::RunError;
use reppo_sim::ConfigError;
use std::path::PathBuf;

/// Why a grid could not be run or reported.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// An invalid grid setting (the field is the setting's name, e.g. `seeds`).
    #[error("invalid grid setting: {0}")]
    Setting(#[from] ConfigError),
    /// The output folder holds a grid of other settings.
    #[error("{} holds a grid with other settings ({}); use another output folder", dir.display(), file.display())]
    SettingsChanged {
        /// The output folder.
        dir: PathBuf,
        /// Its settings file.
        file: PathBuf,
    },
    /// A driver asked for a run the grid does not have.
    #[error("the grid has no run named {name}")]
    UnknownRun {
        /// The name asked for.
        name: String,
    },
    /// One run of the grid failed.
    #[error("run {name} failed: {source}")]
    RunFailed {
        /// The run's folder name.
        name: String,
        /// Why.
        #[source]
        source: Box<LabError>,
    },
    /// A run folder operation failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A checkpoint could not be read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// A result could not be written.
    #[error(transparent)]
    Write(#[from] reppo_ppo::io::WriteError),
    /// A file could not be read or a folder made.
    #[error("{what} {}: {source}", path.display())]
    Io {
        /// What was being done.
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A result file is not what a run of the grid writes.
    #[error("{}: {source}", path.display())]
    BadResult {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        #[source]
        source: serde_json::Error,
    },
    /// A figure could not be drawn.
    #[error("drawing {}: {source}", path.display())]
    Picture {
        /// The figure.
        path: PathBuf,
        /// Why.
        #[source]
        source: reppo_viz::VizError,
    },
}

impl LabError {
    /// An I/O error with what was being done and on which path.
    pub fn io(
        what: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> LabError {
        let path = path.into();
        move |source| LabError::Io { what, path, source }
    }
}

//! What can go wrong with a run folder, each naming the folder or file.

use reppo_ppo::{CheckpointError, LearnerError};
use reppo_sim::ConfigError;
use std::path::PathBuf;

/// Why a run could not be created, resumed, advanced or finished.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The folder already holds a run.
    #[error("{} already holds a run ({} exists)", dir.display(), dir.join("config.toml").display())]
    Exists {
        /// The folder.
        dir: PathBuf,
    },
    /// The folder holds files a new run would overwrite.
    #[error("{} is not empty and holds no run ({}): a new run there would overwrite them", dir.display(), files.join(", "))]
    NotEmpty {
        /// The folder.
        dir: PathBuf,
        /// Some of what is there.
        files: Vec<String>,
    },
    /// The folder holds no run.
    #[error("{} holds no run ({} is missing)", dir.display(), missing.display())]
    NotARun {
        /// The folder.
        dir: PathBuf,
        /// What was looked for.
        missing: PathBuf,
    },
    /// Another process holds the folder's lock.
    #[error("{} is in use by another reppo process (lock {} is held)", dir.display(), dir.join(crate::LOCK_FILE).display())]
    Locked {
        /// The folder.
        dir: PathBuf,
    },
    /// A file or folder operation failed.
    #[error("{what} {}: {source}", path.display())]
    Io {
        /// What was being done (`cannot create`, `cannot read`, ...).
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The run's `config.toml` is invalid.
    #[error("{}: {source}", path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// The field error.
        #[source]
        source: ConfigError,
    },
    /// A log file of the run is not what the run wrote.
    #[error("{}: {reason}", path.display())]
    BadLog {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The checkpoint and the config disagree.
    #[error("{} does not belong to {}: {reason}", checkpoint.display(), config.display())]
    Mismatch {
        /// The checkpoint.
        checkpoint: PathBuf,
        /// The config.
        config: PathBuf,
        /// What differs.
        reason: String,
    },
    /// `init_from` names weights this run cannot start from.
    #[error("init_from = {}: {reason}", path.display())]
    InitFrom {
        /// The run folder or checkpoint it names.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Reading or writing a checkpoint failed.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The learner failed; `latest` is the newest checkpoint on disk, if any.
    #[error("{source}{}", latest.as_ref().map(|p| format!("; the latest checkpoint on disk is {}", p.display())).unwrap_or_default())]
    Learner {
        /// The learner's error.
        #[source]
        source: LearnerError,
        /// The newest checkpoint.
        latest: Option<PathBuf>,
    },
    /// Writing a result failed.
    #[error(transparent)]
    Write(#[from] reppo_ppo::io::WriteError),
    /// Drawing the curves failed.
    #[error("drawing {}: {source}", path.display())]
    Picture {
        /// The picture.
        path: PathBuf,
        /// Why.
        #[source]
        source: reppo_viz::VizError,
    },
    /// An output path would replace a file the run needs.
    #[error("refusing to write {}: {reason}", path.display())]
    Protected {
        /// The path.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

impl RunError {
    /// An I/O error with what was being done and on which path.
    pub fn io(
        what: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> RunError {
        let path = path.into();
        move |source| RunError::Io { what, path, source }
    }
}

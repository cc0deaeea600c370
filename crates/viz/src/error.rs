//! The crate's error type.

use std::path::PathBuf;

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The output file could not be created or written (e.g. its directory is missing).
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The output path.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Drawing or encoding failed (`target` is the output path or "in-memory buffer").
    #[error("drawing {target} failed: {message}")]
    Draw {
        /// The output path, or "in-memory buffer".
        target: String,
        /// What plotters reported.
        message: String,
    },
    /// The request makes no picture (zero size, no frames, no panels, wrong extension).
    #[error("invalid picture request: {0}")]
    Invalid(String),
}

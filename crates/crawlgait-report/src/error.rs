//! The report's one error type.

/// What can go wrong while writing a report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file of the run folder is malformed.
    #[error("{file}: {reason}")]
    BadFile {
        /// The file's name (e.g. `gait.json`).
        file: String,
        /// What is wrong with it, naming the field.
        reason: String,
    },
    /// A plot could not be drawn.
    #[error("drawing the plot {plot:?}: {reason}")]
    Plot {
        /// The plot's title.
        plot: String,
        /// The drawing backend's message.
        reason: String,
    },
    /// The library failed on the run's data.
    #[error(transparent)]
    Core(#[from] crawlgait_core::Error),
}

/// The report's result type.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A malformed file.
    pub fn bad_file(file: &str, reason: impl Into<String>) -> Self {
        Error::BadFile {
            file: file.to_string(),
            reason: reason.into(),
        }
    }
}

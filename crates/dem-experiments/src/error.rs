//! [`ExperimentError`]: every way an experiment program can fail, and the exit status each one maps to.

use std::fmt::Display;
use std::path::PathBuf;

/// Result with the crate's error type.
pub type Result<T, E = ExperimentError> = std::result::Result<T, E>;

/// Why an experiment program stops without a report.
///
/// The contract (`CONTRACT.md`) fixes two failure exit statuses, returned by [`ExperimentError::exit_code`]:
/// - 2: a flag or value wrong on its own ([`ExperimentError::BadFlag`]);
/// - 1: inputs each valid but together impossible ([`ExperimentError::Impossible`]), or a run that fails
///   (every other variant).
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A flag or value wrong on its own: an unparsable number, a negative radius, a restitution outside (0, 1].
    /// Exit status 2.
    #[error("invalid value '{value}' for '{flag}': {reason}")]
    BadFlag {
        /// The flag as typed on the command line, with its dashes: `--radius`.
        flag: String,
        /// The value as given.
        value: String,
        /// What is wrong with it: `must be positive`.
        reason: String,
    },
    /// Inputs each valid but together impossible, e.g. a time step above the stable limit; the message names
    /// both numbers. Exit status 1.
    #[error("impossible inputs: {0}")]
    Impossible(String),
    /// A run that failed: non-finite state, runaway overlap, an error from the simulation crates. Exit status 1.
    #[error("run failed: {0}")]
    RunFailed(String),
    /// Reading or writing a file failed. Exit status 1.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A metric was missing, or not of the kind an operation needs (e.g. a reference to an array metric), or not
    /// finite when the report was written. Exit status 1.
    #[error("metric '{name}': {reason}")]
    Metric {
        /// The metric's name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// Drawing a plot failed. Exit status 1.
    #[error("plot {path}: {reason}")]
    Plot {
        /// The PNG file concerned.
        path: PathBuf,
        /// The drawing backend's message.
        reason: String,
    },
    /// The rayon thread pool could not be set up. Exit status 1.
    #[error("thread pool: {0}")]
    ThreadPool(String),
}

impl ExperimentError {
    /// A [`ExperimentError::BadFlag`]: `flag` with its dashes, the `value` as given, and the `reason`.
    pub fn bad_flag(
        flag: impl Into<String>,
        value: impl Display,
        reason: impl Into<String>,
    ) -> Self {
        Self::BadFlag {
            flag: flag.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// An [`ExperimentError::Impossible`] with the given cause.
    pub fn impossible(cause: impl Display) -> Self {
        Self::Impossible(cause.to_string())
    }

    /// A [`ExperimentError::RunFailed`] with the given cause.
    pub fn run_failed(cause: impl Display) -> Self {
        Self::RunFailed(cause.to_string())
    }

    /// An [`ExperimentError::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }

    /// The process exit status of the contract: 2 for [`ExperimentError::BadFlag`], 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::BadFlag { .. } => 2,
            _ => 1,
        }
    }
}

/// A failed VTK write: a file error keeps its path ([`ExperimentError::Io`]); anything else is a failed run.
impl From<dem_io::IoError> for ExperimentError {
    fn from(e: dem_io::IoError) -> Self {
        match e {
            dem_io::IoError::File { path, source } => Self::Io { path, source },
            other => Self::RunFailed(other.to_string()),
        }
    }
}

impl From<Box<dyn std::error::Error + Send + Sync>> for ExperimentError {
    fn from(e: Box<dyn std::error::Error + Send + Sync>) -> Self {
        Self::RunFailed(e.to_string())
    }
}

impl From<Box<dyn std::error::Error>> for ExperimentError {
    fn from(e: Box<dyn std::error::Error>) -> Self {
        Self::RunFailed(e.to_string())
    }
}

/// Turns any displayable error of another crate into an [`ExperimentError`] with context, so that
/// `world.step()?`-style calls read `world.step().run_failed("step")?`.
pub trait ResultExt<T> {
    /// Maps the error to [`ExperimentError::RunFailed`], as `"{context}: {error}"`.
    fn run_failed(self, context: &str) -> Result<T>;
    /// Maps the error to [`ExperimentError::Impossible`], as `"{context}: {error}"`.
    fn impossible(self, context: &str) -> Result<T>;
}

impl<T, E: Display> ResultExt<T> for std::result::Result<T, E> {
    fn run_failed(self, context: &str) -> Result<T> {
        self.map_err(|e| ExperimentError::RunFailed(format!("{context}: {e}")))
    }

    fn impossible(self, context: &str) -> Result<T> {
        self.map_err(|e| ExperimentError::Impossible(format!("{context}: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_flag_exits_2_and_names_flag_and_value() {
        let e = ExperimentError::bad_flag("--radius", -1.0, "must be positive");
        assert_eq!(e.exit_code(), 2);
        let msg = e.to_string();
        assert!(
            msg.contains("--radius") && msg.contains("-1") && msg.contains("positive"),
            "{msg}"
        );
    }

    #[test]
    fn other_errors_exit_1() {
        assert_eq!(
            ExperimentError::impossible("dt 1e-3 s > limit 1e-4 s").exit_code(),
            1
        );
        assert_eq!(ExperimentError::run_failed("NaN").exit_code(), 1);
        let boxed: Box<dyn std::error::Error + Send + Sync> = "boom".into();
        let e: ExperimentError = boxed.into();
        assert!(matches!(e, ExperimentError::RunFailed(ref m) if m == "boom"));
        assert_eq!(e.exit_code(), 1);
    }

    #[test]
    fn result_ext_adds_context() {
        let r: std::result::Result<(), &str> = Err("overlap too large");
        let e = r.run_failed("step 12").unwrap_err();
        assert_eq!(e.to_string(), "run failed: step 12: overlap too large");
    }
}

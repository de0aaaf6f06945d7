//! Errors of the output crate.

use std::path::PathBuf;
use thiserror::Error;

/// Why writing an output file failed, or what was wrong with what was asked to be written.
#[derive(Debug, Error)]
pub enum IoError {
    /// A rejected input value (names the field and the value).
    #[error(transparent)]
    Core(#[from] dem_core::CoreError),
    /// Creating, writing or renaming a file failed.
    #[error("{path}: {source}")]
    File {
        /// The file or directory concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The VTK encoder refused the data set (a bug of this crate if it ever shows: the data sets are
    /// built consistent).
    #[error("{path}: VTK encoding failed: {reason}")]
    Vtk {
        /// The file concerned.
        path: PathBuf,
        /// The encoder's message.
        reason: String,
    },
    /// A cell that names a vertex the mesh does not have.
    #[error("{what} {index} uses vertex {vertex}, but only {count} vertices were given")]
    VertexOutOfRange {
        /// `triangle`, `segment` or `polygon`.
        what: &'static str,
        /// The index of the offending cell in the list given.
        index: usize,
        /// The vertex index it names.
        vertex: u32,
        /// How many vertices were given.
        count: usize,
    },
    /// A polygon with fewer than 3 corners.
    #[error("a polygon needs at least 3 corners, got {corners}")]
    DegeneratePolygon {
        /// How many were given.
        corners: usize,
    },
    /// A series name that is empty or contains a path separator.
    #[error("invalid series name {name:?}: must be non-empty, without '/' or '\\'")]
    BadName {
        /// The name given.
        name: String,
    },
}

impl IoError {
    /// An [`IoError::File`] for `path`.
    pub fn file(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::File {
            path: path.into(),
            source,
        }
    }
}

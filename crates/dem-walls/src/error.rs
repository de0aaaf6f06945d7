//! Errors of the walls crate.

use dem_core::CoreError;
use thiserror::Error;

/// A rejected wall definition, mesh or STL file. Every variant names the problem and where it
/// is; none is a panic.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WallError {
    /// A field out of range (wraps the core validator's message).
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A plane normal of zero length.
    #[error("invalid {field}: a zero-length vector has no direction")]
    ZeroLength {
        /// The field.
        field: &'static str,
    },
    /// A segment whose end points coincide.
    #[error("degenerate segment: a = b = {point:?}")]
    DegenerateSegment {
        /// The repeated point.
        point: Vec<f64>,
    },
    /// A mesh without a single triangle or segment.
    #[error("empty mesh: no triangles or segments")]
    EmptyMesh,
    /// A vertex with a NaN or infinite coordinate.
    #[error("mesh vertex {vertex} is not finite: {value:?}")]
    NonFiniteVertex {
        /// Vertex index.
        vertex: usize,
        /// Its coordinates, m.
        value: Vec<f64>,
    },
    /// A triangle or segment that refers to a vertex that does not exist.
    #[error("mesh element {element} uses vertex {index}, but there are {vertices} vertices")]
    IndexOutOfRange {
        /// Element index.
        element: usize,
        /// The bad vertex index.
        index: usize,
        /// Number of vertices.
        vertices: usize,
    },
    /// A zero-area triangle (area below 1e-12 x its longest edge squared) or zero-length segment.
    #[error("degenerate mesh element {element}: area or length {measure:e}")]
    DegenerateElement {
        /// Element (triangle / segment) index; for an STL file, the triangle's place in the file.
        element: usize,
        /// Its area, m^2 (triangle), or length, m (segment).
        measure: f64,
    },
    /// A mesh of the wrong dimension for the world (a triangle mesh in 2D, a polyline in 3D).
    #[error("a {mesh}D mesh cannot be a wall of a {world}D world")]
    DimensionMismatch {
        /// Dimension of the mesh.
        mesh: usize,
        /// Dimension of the world.
        world: usize,
    },
    /// A file shorter than the 84-byte header of a binary STL, and not ASCII STL.
    #[error("STL too short: {len} bytes, a binary STL has at least 84")]
    StlTooShort {
        /// File length, bytes.
        len: usize,
    },
    /// A binary STL whose triangle records stop in the middle of a record.
    #[error("truncated binary STL: {len} bytes, but 84 + 50 x {count} = {expected} expected")]
    StlTruncated {
        /// File length, bytes.
        len: usize,
        /// Triangle count in the header.
        count: u32,
        /// Length the header implies, bytes.
        expected: usize,
    },
    /// A binary STL whose header count disagrees with the number of whole records in the file.
    #[error("binary STL header says {header} triangles, the file holds {data}")]
    StlCountMismatch {
        /// Triangle count in the header.
        header: u32,
        /// Whole 50-byte records in the file.
        data: usize,
    },
    /// Text that is not an STL file (does not start with `solid`).
    #[error("not an STL file: text that does not start with `solid` ({start:?}...)")]
    StlNotStl {
        /// The first characters.
        start: String,
    },
    /// An ASCII STL with a syntax error.
    #[error("ASCII STL syntax error: {message}")]
    StlSyntax {
        /// The parser's message.
        message: String,
    },
    /// A triangle of an STL file with a NaN or infinite coordinate.
    #[error("STL triangle {triangle} corner {corner} is not finite: {value:?}")]
    StlNonFinite {
        /// Triangle index in the file.
        triangle: usize,
        /// Corner 0, 1 or 2.
        corner: usize,
        /// Its coordinates as read.
        value: Vec<f64>,
    },
    /// A procedural geometry's parameter out of its range.
    #[error("invalid {field} = {value}: must be {expected}")]
    OutOfRange {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The range it must be in.
        expected: &'static str,
    },
    /// A file that could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
}

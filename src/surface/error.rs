//! Errors from reading, writing and checking surface files. Every variant
//! names the file and, where it applies, the place in it (a line of a text
//! file, a triangle and byte offset of a binary one) and what is wrong.

use std::fmt;

/// Where in a file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A 1-based line of a text file.
    Line(usize),
    /// A 0-based triangle of a binary STL and the byte offset of its record.
    Triangle { index: u64, offset: u64 },
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Triangle { index, offset } => {
                write!(f, "triangle {index} (byte {offset})")
            }
        }
    }
}

/// What can go wrong with a surface file.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: cannot write: {source}")]
    Write {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: corrupt gzip data: {source}")]
    Gzip {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: the file is empty")]
    Empty { file: String },
    #[error(
        "{file}: unknown surface format {ext:?}: expected .stl or .obj, optionally gzipped (.stl.gz, .obj.gz)"
    )]
    UnknownFormat { file: String, ext: String },
    #[error(
        "{file}: truncated binary STL: the header declares {declared} triangles ({expected} bytes) but the file has {actual} bytes; {at} is incomplete"
    )]
    TruncatedBinary {
        file: String,
        declared: u64,
        expected: u64,
        actual: u64,
        at: Location,
    },
    #[error(
        "{file}: binary STL with more data than its header says: the header declares {declared} triangles ({expected} bytes) but the file has {actual} bytes, room for {whole} more whole triangles that would be left unread (a hole in the surface); fix the count in bytes 80-83 (or re-export the file)"
    )]
    ExtraBinary {
        file: String,
        declared: u64,
        expected: u64,
        actual: u64,
        whole: u64,
    },
    #[error(
        "{file}: not an STL file: {actual} bytes is too short for a binary STL (84-byte header) and it does not start with \"solid\""
    )]
    NotStl { file: String, actual: u64 },
    #[error("{file}: {at}: coordinate {value} is not a finite number")]
    NonFinite {
        file: String,
        at: Location,
        value: String,
    },
    #[error("{file}: {at}: {message}")]
    Syntax {
        file: String,
        at: Location,
        message: String,
    },
    #[error(
        "{file}: line {line}: vertex index {index} is out of range ({count} vertices defined before this line; OBJ indices start at 1, negative ones count back from the last vertex)"
    )]
    IndexOutOfRange {
        file: String,
        line: usize,
        index: i64,
        count: usize,
    },
    #[error("{file}: no triangles{detail}")]
    NoTriangles { file: String, detail: String },
}

impl SurfaceError {
    /// Shorthand for a syntax error at a line.
    pub(crate) fn syntax(file: &str, line: usize, message: impl Into<String>) -> SurfaceError {
        SurfaceError::Syntax {
            file: file.to_string(),
            at: Location::Line(line),
            message: message.into(),
        }
    }
}

//! Writers and readers: OpenFOAM polyMesh (written and read), VTU for
//! ParaView, and the output folder they are staged in (`case_dir`).

pub mod case_dir;
pub mod openfoam;
pub mod openfoam_read;
pub mod vtu;

use std::path::{Path, PathBuf};

/// What a writer wrote and how long it took (the files' bytes, and
/// seconds including the flush or fsync the writer does).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WriteFigures {
    pub bytes: u64,
    pub seconds: f64,
}

impl WriteFigures {
    /// Megabytes (10^6 bytes) a second.
    pub fn mb_per_s(&self) -> f64 {
        self.bytes as f64 / 1e6 / self.seconds.max(1e-9)
    }

    /// Both writes' bytes and seconds added up.
    pub fn plus(self, other: WriteFigures) -> WriteFigures {
        WriteFigures {
            bytes: self.bytes + other.bytes,
            seconds: self.seconds + other.seconds,
        }
    }
}

/// Why a file could not be written or read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {msg}")]
    Parse { path: PathBuf, msg: String },
    #[error("{0} already exists (allow overwriting to replace it)")]
    Exists(PathBuf),
    #[error("{0}")]
    Invalid(String),
}

impl IoError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> IoError {
        IoError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

//! Writers and readers: OpenFOAM polyMesh, VTU for ParaView, JSON report.

pub mod case_dir;
pub mod openfoam;
pub mod openfoam_read;
pub mod vtu;

use std::path::{Path, PathBuf};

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

//! What the user sees at the end of a run: the ten-second table and
//! `report.json` ([`json`]), the warnings that matter ([`warnings`]), and a
//! picture of the mesh cut by a plane ([`slice`], drawn with [`font`]'s
//! bitmap letters).

pub mod font;
pub mod json;
pub mod slice;
pub mod warnings;

pub use json::RunReport;
pub use slice::{render_slice, Axis, Plane, SliceStats};
pub use warnings::warnings;

use std::path::PathBuf;
use thiserror::Error;

/// Why a report or picture could not be made.
#[derive(Debug, Error)]
pub enum ReportError {
    #[error("bad slice plane `{0}`: expected `x=VALUE`, `y=VALUE` or `z=VALUE`")]
    BadPlane(String),
    #[error("bad view window {0:?}: expected [umin, vmin, umax, vmax] with umin < umax and vmin < vmax, all finite")]
    BadWindow([f64; 4]),
    #[error("bad image size: {0}")]
    BadSize(String),
    #[error(
        "the plane {plane} cuts no cell of the mesh (the mesh spans {lo} to {hi} along {axis})"
    )]
    NothingCut {
        plane: String,
        axis: char,
        lo: f64,
        hi: f64,
    },
    #[error("writing {path}: {msg}")]
    Write { path: PathBuf, msg: String },
}

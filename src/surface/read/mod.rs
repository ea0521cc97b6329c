//! Reading and writing surface files: STL (ascii and binary), OBJ, either
//! optionally gzipped. The format comes from the file name (`.stl`, `.obj`,
//! with or without `.gz`); gzip is also recognised by its magic bytes. What
//! a reader returns is repaired (coincident vertices merged, degenerate
//! triangles dropped) before it is handed out, and the report says so.

mod obj;
mod polygon;
mod stl;

pub use stl::{write_stl_ascii, write_stl_binary};

use super::error::SurfaceError;
use super::repair::{self, RepairReport, DEFAULT_MERGE_TOLERANCE};
use super::Surface;
use std::io::Read;
use std::path::Path;

/// The file format a surface was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    StlAscii,
    StlBinary,
    Obj,
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Format::StlAscii => "ascii STL",
            Format::StlBinary => "binary STL",
            Format::Obj => "Wavefront OBJ",
        })
    }
}

/// Options for reading.
#[derive(Clone, Copy, Debug)]
pub struct ReadOptions {
    /// Vertices closer than this fraction of the bounding-box diagonal are
    /// merged; 0 merges only identical coordinates.
    pub merge_tolerance: f64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            merge_tolerance: DEFAULT_MERGE_TOLERANCE,
        }
    }
}

/// What reading a file found and did.
#[derive(Clone, Debug)]
pub struct ReadReport {
    pub format: Format,
    pub gzipped: bool,
    /// Triangles in the file (after polygon triangulation), before repair.
    pub triangles_read: usize,
    /// Vertices in the file (three per facet for STL), before repair.
    pub vertices_read: usize,
    /// Patches found (STL solids, OBJ groups with faces).
    pub patches: usize,
    pub repair: RepairReport,
}

impl ReadReport {
    /// Vertices merged into another within tolerance.
    pub fn vertices_merged(&self) -> usize {
        self.repair.vertices_merged
    }

    /// Degenerate triangles dropped (repeated vertex or collinear).
    pub fn degenerate_dropped(&self) -> usize {
        self.repair.degenerate_dropped()
    }
}

/// Reads a surface file (STL ascii/binary or OBJ, optionally gzipped) with
/// default options, merging coincident vertices and dropping degenerate
/// triangles. Returns the surface and what was done.
pub fn read_surface(path: &Path) -> Result<(Surface, ReadReport), SurfaceError> {
    read_surface_with(path, &ReadOptions::default())
}

/// [`read_surface`] with explicit options.
pub fn read_surface_with(
    path: &Path,
    options: &ReadOptions,
) -> Result<(Surface, ReadReport), SurfaceError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| SurfaceError::Io {
        file: name.clone(),
        source,
    })?;
    read_surface_bytes_with(&bytes, &name, options)
}

/// Reads a surface from memory. `name_hint` is the file name: its extension
/// selects the format and it names the file in errors and unnamed patches.
pub fn read_surface_bytes(
    bytes: &[u8],
    name_hint: &str,
) -> Result<(Surface, ReadReport), SurfaceError> {
    read_surface_bytes_with(bytes, name_hint, &ReadOptions::default())
}

/// [`read_surface_bytes`] with explicit options.
pub fn read_surface_bytes_with(
    bytes: &[u8],
    name_hint: &str,
    options: &ReadOptions,
) -> Result<(Surface, ReadReport), SurfaceError> {
    let file = name_hint;
    let gzipped = bytes.len() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b;
    let inflated;
    let data: &[u8] = if gzipped {
        let mut out = Vec::with_capacity(bytes.len() * 4);
        flate2::read::MultiGzDecoder::new(bytes)
            .read_to_end(&mut out)
            .map_err(|source| SurfaceError::Gzip {
                file: file.to_string(),
                source,
            })?;
        inflated = out;
        &inflated
    } else {
        bytes
    };
    // A UTF-8 byte-order mark would otherwise glue onto the first keyword.
    let data = data.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(data);
    if data.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(SurfaceError::Empty {
            file: file.to_string(),
        });
    }
    let (base, ext) = split_name(name_hint);
    let (mut surface, format) = match ext.as_str() {
        "stl" => stl::read(data, file, &base)?,
        "obj" => (obj::read(data, file, &base)?, Format::Obj),
        _ => {
            return Err(SurfaceError::UnknownFormat {
                file: file.to_string(),
                ext,
            })
        }
    };
    let triangles_read = surface.triangles.len();
    let vertices_read = surface.points.len();
    if triangles_read == 0 {
        return Err(SurfaceError::NoTriangles {
            file: file.to_string(),
            detail: String::new(),
        });
    }
    let report = repair::repair(&mut surface, options.merge_tolerance);
    if surface.triangles.is_empty() {
        return Err(SurfaceError::NoTriangles {
            file: file.to_string(),
            detail: format!(
                ": all {triangles_read} triangles are degenerate ({} with a repeated vertex, {} collinear)",
                report.repeated_vertex_dropped, report.collinear_dropped
            ),
        });
    }
    let patches = surface.patch_names.len();
    Ok((
        surface,
        ReadReport {
            format,
            gzipped,
            triangles_read,
            vertices_read,
            patches,
            repair: report,
        },
    ))
}

/// The file stem (without directories and extensions) and the lower-case
/// format extension with any `.gz` removed.
fn split_name(name: &str) -> (String, String) {
    let file = name.rsplit(['/', '\\']).next().unwrap_or(name);
    let lower = file.to_ascii_lowercase();
    let trimmed = lower.strip_suffix(".gz").unwrap_or(&lower);
    let (stem_len, ext) = match trimmed.rfind('.') {
        Some(i) => (i, trimmed[i + 1..].to_string()),
        None => (trimmed.len(), String::new()),
    };
    let stem = file[..stem_len].to_string();
    (
        if stem.is_empty() {
            "surface".into()
        } else {
            stem
        },
        ext,
    )
}

/// The patch name hexdom meshes under for a name as read from a file
/// (STL solid, OBJ group): OpenFOAM patch names take letters, digits and
/// `_` and do not start with a digit, so anything else becomes `_`
/// (`chain%40` → `chain_40`), a leading digit gets a `_` before it, and an
/// empty name becomes `patch`: the one rule of `config::valid_name`. `hexdom info` shows these beside the originals,
/// and the config's `[patches.NAME]` takes them.
pub fn patch_name(raw: &str) -> String {
    let s: String = raw
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "patch".into()
    } else if s.starts_with(|c: char| c.is_ascii_digit()) {
        format!("_{s}")
    } else {
        s
    }
}

/// Patch table used while reading: names to indices, first come first served.
pub(super) struct PatchTable {
    pub names: Vec<String>,
}

impl PatchTable {
    pub fn new() -> Self {
        PatchTable { names: Vec::new() }
    }

    /// Index of the patch called `name`, added if new.
    pub fn index(&mut self, name: &str) -> u32 {
        if let Some(i) = self.names.iter().position(|n| n == name) {
            return i as u32;
        }
        self.names.push(name.to_string());
        (self.names.len() - 1) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_split() {
        assert_eq!(
            split_name("/a/b/Blob.STL.gz"),
            ("Blob".to_string(), "stl".to_string())
        );
        assert_eq!(split_name("x.obj"), ("x".to_string(), "obj".to_string()));
        assert_eq!(split_name("noext"), ("noext".to_string(), String::new()));
    }

    #[test]
    fn patch_names_are_cleaned_for_openfoam() {
        assert_eq!(patch_name("chain%40"), "chain_40");
        assert_eq!(patch_name("wall_1"), "wall_1");
        assert_eq!(patch_name("a b.c-d"), "a_b_c_d");
        assert_eq!(patch_name(""), "patch");
    }
}

//! Wavefront OBJ: `v` lines (extra w or colour values ignored), `f` polygons
//! (`i`, `i/t`, `i//n`, `i/t/n`, negative indices counting back), and `g`/`o`
//! names that start a new patch. Polygons are ear-clipped into triangles.
//! Everything else (normals, texture coordinates, materials, lines) is
//! skipped: only the wall geometry matters here.

use super::polygon::triangulate;
use super::PatchTable;
use crate::surface::error::{Location, SurfaceError};
use crate::surface::Surface;
use glam::DVec3;

/// Parses OBJ bytes (already inflated). `stem` names faces before any group.
pub(super) fn read(data: &[u8], file: &str, stem: &str) -> Result<Surface, SurfaceError> {
    let mut surface = Surface::default();
    let mut patches = PatchTable::new();
    let mut group: String = stem.to_string();
    let mut current: Option<u32> = None;
    let mut poly: Vec<u32> = Vec::with_capacity(8);
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(8);
    for (ln, raw) in data.split(|&b| b == b'\n').enumerate() {
        let line_no = ln + 1;
        let line = raw.trim_ascii();
        if line.is_empty() || line[0] == b'#' {
            continue;
        }
        let mut words = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty());
        let key = words.next().unwrap_or_default();
        match key {
            b"v" => {
                let mut p = [0.0f64; 3];
                for v in &mut p {
                    let Some(w) = words.next() else {
                        return Err(SurfaceError::syntax(
                            file,
                            line_no,
                            "a vertex needs three coordinates",
                        ));
                    };
                    *v = coordinate(w, file, line_no)?;
                }
                surface.points.push(DVec3::from_array(p));
            }
            b"f" => {
                poly.clear();
                let count = surface.points.len();
                for w in words {
                    let idx = w.split(|&b| b == b'/').next().unwrap_or_default();
                    let i: i64 = std::str::from_utf8(idx)
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| {
                            SurfaceError::syntax(
                                file,
                                line_no,
                                format!(
                                    "expected a vertex index, found '{}'",
                                    String::from_utf8_lossy(w)
                                ),
                            )
                        })?;
                    let resolved = if i > 0 { i - 1 } else { count as i64 + i };
                    if i == 0 || resolved < 0 || resolved >= count as i64 {
                        return Err(SurfaceError::IndexOutOfRange {
                            file: file.to_string(),
                            line: line_no,
                            index: i,
                            count,
                        });
                    }
                    poly.push(resolved as u32);
                }
                if poly.len() < 3 {
                    return Err(SurfaceError::syntax(
                        file,
                        line_no,
                        format!(
                            "a face needs at least 3 vertices, this one has {}",
                            poly.len()
                        ),
                    ));
                }
                let patch = *current.get_or_insert_with(|| patches.index(&group));
                tris.clear();
                triangulate(&poly, &surface.points, &mut tris);
                for t in &tris {
                    surface.triangles.push(*t);
                    surface.patch.push(patch);
                }
            }
            b"g" | b"o" => {
                // Several group names on one line make one patch name.
                let names: Vec<String> = words
                    .map(|w| String::from_utf8_lossy(w).into_owned())
                    .collect();
                group = if names.is_empty() {
                    stem.to_string()
                } else {
                    names.join("_")
                };
                // The patch is created with its first face, so that an `o`
                // directly followed by a `g` yields only the group.
                current = None;
            }
            _ => {}
        }
    }
    surface.patch_names = patches.names;
    Ok(surface)
}

fn coordinate(w: &[u8], file: &str, line: usize) -> Result<f64, SurfaceError> {
    match std::str::from_utf8(w)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
    {
        Some(v) if v.is_finite() => Ok(v),
        Some(_) => Err(SurfaceError::NonFinite {
            file: file.to_string(),
            at: Location::Line(line),
            value: String::from_utf8_lossy(w).into_owned(),
        }),
        None => Err(SurfaceError::syntax(
            file,
            line,
            format!("expected a number, found '{}'", String::from_utf8_lossy(w)),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_negative_indices_and_quads() {
        let text = "o thing\ng top\nv 0 0 0 1.0\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\ng bottom\nf 1/1/1 3/3/3 2/2/2\n";
        let s = read(text.as_bytes(), "x.obj", "x").unwrap();
        assert_eq!(s.patch_names, vec!["top", "bottom"]);
        assert_eq!(s.triangles.len(), 3);
        assert_eq!(s.patch, vec![0, 0, 1]);
        assert_eq!(s.triangles[2], [0, 2, 1]);
    }

    #[test]
    fn index_out_of_range_names_the_line() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n";
        let e = read(text.as_bytes(), "x.obj", "x").unwrap_err();
        assert!(matches!(
            e,
            SurfaceError::IndexOutOfRange {
                line: 4,
                index: 4,
                count: 3,
                ..
            }
        ));
    }
}

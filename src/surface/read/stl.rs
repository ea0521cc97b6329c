//! STL, ascii and binary: an own reader that keeps coordinates as f64 (the
//! ascii text is parsed straight to f64, binary f32 values widen exactly),
//! and writers for round trips. In ascii each `solid NAME` block is a patch;
//! blocks with the same name join one patch.

use super::{Format, PatchTable};
use crate::geom::Incidence;
use crate::surface::error::{Location, SurfaceError};
use crate::surface::Surface;
use glam::DVec3;
use std::io::Write;
use std::path::Path;

/// Parses STL bytes (already inflated). `stem` names unnamed solids.
///
/// Ascii when the text starts with `solid` and facets follow; otherwise
/// binary when the size is exactly 84 + 50·n for the declared n; otherwise
/// ascii again if it reads as STL text (some writers omit `solid`), else
/// binary, which then reports the truncation.
pub(super) fn read(data: &[u8], file: &str, stem: &str) -> Result<(Surface, Format), SurfaceError> {
    let text = looks_like_text(data);
    if text && starts_with_solid(data) {
        return Ok((read_ascii(data, file, stem)?, Format::StlAscii));
    }
    if data.len() >= 84 {
        let n = u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as u64;
        if data.len() as u64 == 84 + 50 * n || !text {
            return Ok((read_binary(data, file, stem)?, Format::StlBinary));
        }
    }
    if text {
        return Ok((read_ascii(data, file, stem)?, Format::StlAscii));
    }
    Err(SurfaceError::NotStl {
        file: file.to_string(),
        actual: data.len() as u64,
    })
}

fn starts_with_solid(data: &[u8]) -> bool {
    let start = data
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(data.len());
    data[start..]
        .get(..5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"))
}

/// True when the first kilobyte is text holding STL keywords. Binary files
/// may start with "solid" in their free-form header, but their triangle
/// count and float records are not text.
fn looks_like_text(data: &[u8]) -> bool {
    let window = &data[..data.len().min(1024)];
    let text = window
        .iter()
        .all(|&b| b >= 0x20 || b == b'\n' || b == b'\r' || b == b'\t');
    let has = |w: &[u8]| window.windows(w.len()).any(|x| x.eq_ignore_ascii_case(w));
    text && (has(b"facet") || has(b"endsolid") || (data.len() < 84 && has(b"solid")))
}

/// The keywords of ascii STL, matched without regard to case.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Key {
    Vertex,
    Facet,
    Outer,
    EndLoop,
    EndFacet,
    Solid,
    EndSolid,
    Other,
}

fn keyword(tok: &[u8]) -> Key {
    // Most tokens are "vertex"; test it first.
    for (k, w) in [
        (Key::Vertex, &b"vertex"[..]),
        (Key::Facet, b"facet"),
        (Key::Outer, b"outer"),
        (Key::EndLoop, b"endloop"),
        (Key::EndFacet, b"endfacet"),
        (Key::Solid, b"solid"),
        (Key::EndSolid, b"endsolid"),
    ] {
        if tok.eq_ignore_ascii_case(w) {
            return k;
        }
    }
    Key::Other
}

fn is_word(tok: Option<&[u8]>, w: &[u8]) -> bool {
    tok.is_some_and(|t| t.eq_ignore_ascii_case(w))
}

/// Whitespace tokenizer over bytes that tracks the line number.
struct Tokens<'a> {
    b: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    /// A syntax error in `file` at the current line.
    fn error(&self, file: &str, message: impl Into<String>) -> SurfaceError {
        SurfaceError::syntax(file, self.line, message)
    }

    /// Takes the next token, which must be the word `w` (any case), the
    /// second word of the keyword `after`.
    fn expect(&mut self, file: &str, w: &str, after: &str) -> Result<(), SurfaceError> {
        if is_word(self.next_token(), w.as_bytes()) {
            Ok(())
        } else {
            Err(self.error(file, format!("expected '{w}' after '{after}'")))
        }
    }

    fn next_token(&mut self) -> Option<&'a [u8]> {
        let b = self.b;
        let mut i = self.pos;
        while i < b.len() && b[i].is_ascii_whitespace() {
            if b[i] == b'\n' {
                self.line += 1;
            }
            i += 1;
        }
        if i == b.len() {
            self.pos = i;
            return None;
        }
        let s = i;
        while i < b.len() && !b[i].is_ascii_whitespace() {
            i += 1;
        }
        self.pos = i;
        Some(&b[s..i])
    }

    /// The rest of the current line, trimmed; moves past it.
    fn rest_of_line(&mut self) -> &'a [u8] {
        let b = self.b;
        let s = self.pos;
        let mut i = s;
        while i < b.len() && b[i] != b'\n' {
            i += 1;
        }
        self.pos = i;
        b[s..i].trim_ascii()
    }
}

fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    if s.len() > 40 {
        format!("{}...", &s[..s.floor_char_boundary_compat(40)])
    } else {
        s.into_owned()
    }
}

/// `str::floor_char_boundary` is unstable; a small stand-in.
trait FloorBoundary {
    fn floor_char_boundary_compat(&self, i: usize) -> usize;
}

impl FloorBoundary for str {
    fn floor_char_boundary_compat(&self, mut i: usize) -> usize {
        while !self.is_char_boundary(i) {
            i -= 1;
        }
        i
    }
}

fn read_ascii(data: &[u8], file: &str, stem: &str) -> Result<Surface, SurfaceError> {
    let mut t = Tokens {
        b: data,
        pos: 0,
        line: 1,
    };
    let mut patches = PatchTable::new();
    let mut surface = Surface::default();
    // Rough size guess: ~250 bytes per facet.
    surface.points.reserve(data.len() / 80);
    surface.triangles.reserve(data.len() / 250);
    surface.patch.reserve(data.len() / 250);
    let mut current: Option<u32> = None;
    let mut in_loop = false;
    let mut loop_start = 0usize;
    while let Some(tok) = t.next_token() {
        match keyword(tok) {
            Key::Vertex => {
                if !in_loop {
                    return Err(t.error(file, "'vertex' outside an 'outer loop'"));
                }
                let mut p = [0.0f64; 3];
                for v in &mut p {
                    *v = number(&mut t, file)?;
                }
                surface.points.push(DVec3::from_array(p));
            }
            Key::Facet => {
                t.expect(file, "normal", "facet")?;
                // The stored normal is not trusted (orientation comes from
                // the vertex order); it may even be "nan" in some exporters.
                for _ in 0..3 {
                    if t.next_token().is_none() {
                        return Err(t.error(file, "file ends inside a facet normal"));
                    }
                }
                if current.is_none() {
                    current = Some(patches.index(stem));
                }
            }
            Key::Outer => {
                t.expect(file, "loop", "outer")?;
                in_loop = true;
                loop_start = surface.points.len();
            }
            Key::EndLoop => {
                if !in_loop {
                    return Err(t.error(file, "'endloop' without 'outer loop'"));
                }
                in_loop = false;
                let n = surface.points.len() - loop_start;
                if n < 3 {
                    return Err(
                        t.error(file, format!("a facet needs 3 vertices, this one has {n}"))
                    );
                }
                let patch = current.unwrap_or_else(|| patches.index(stem));
                current = Some(patch);
                // Facets with more than three vertices are fanned.
                let s = loop_start as u32;
                for k in 1..n as u32 - 1 {
                    surface.triangles.push([s, s + k, s + k + 1]);
                    surface.patch.push(patch);
                }
            }
            Key::EndFacet => {}
            Key::Solid => {
                let name = String::from_utf8_lossy(t.rest_of_line()).into_owned();
                let name = if name.is_empty() {
                    stem.to_string()
                } else {
                    name
                };
                current = Some(patches.index(&name));
            }
            Key::EndSolid => {
                t.rest_of_line();
                current = None;
            }
            Key::Other => {
                return Err(t.error(file, format!("unexpected '{}' in ascii STL", show(tok))));
            }
        }
    }
    if in_loop {
        return Err(t.error(file, "file ends inside a facet (truncated?)"));
    }
    surface.patch_names = patches.names;
    Ok(surface)
}

/// The next token as a finite f64.
fn number(t: &mut Tokens, file: &str) -> Result<f64, SurfaceError> {
    let Some(tok) = t.next_token() else {
        return Err(t.error(file, "file ends inside a vertex"));
    };
    let v = std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<f64>().ok());
    match v {
        Some(v) if v.is_finite() => Ok(v),
        Some(_) => Err(SurfaceError::NonFinite {
            file: file.to_string(),
            at: Location::Line(t.line),
            value: show(tok),
        }),
        None => Err(SurfaceError::syntax(
            file,
            t.line,
            format!("expected a number, found '{}'", show(tok)),
        )),
    }
}

fn read_binary(data: &[u8], file: &str, stem: &str) -> Result<Surface, SurfaceError> {
    let n = u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as u64;
    let expected = 84 + 50 * n;
    let actual = data.len() as u64;
    if actual < expected {
        let index = (actual - 84) / 50;
        return Err(SurfaceError::TruncatedBinary {
            file: file.to_string(),
            declared: n,
            expected,
            actual,
            at: Location::Triangle {
                index,
                offset: 84 + 50 * index,
            },
        });
    }
    // Some exporters pad the file with a few bytes, which are ignored; a
    // whole triangle record or more past the declared count is data the
    // count leaves out, and reading on would leave a hole.
    let extra = actual - expected;
    if extra >= 50 {
        return Err(SurfaceError::ExtraBinary {
            file: file.to_string(),
            declared: n,
            expected,
            actual,
            whole: extra / 50,
        });
    }
    let n = n as usize;
    let mut surface = Surface {
        points: Vec::with_capacity(3 * n),
        triangles: Vec::with_capacity(n),
        patch: vec![0; n],
        patch_names: vec![stem.to_string()],
    };
    for (i, rec) in data[84..84 + 50 * n].chunks_exact(50).enumerate() {
        for k in 0..3 {
            let mut p = [0.0f64; 3];
            for (j, v) in p.iter_mut().enumerate() {
                let o = 12 + 12 * k + 4 * j;
                let f = f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]);
                if !f.is_finite() {
                    return Err(SurfaceError::NonFinite {
                        file: file.to_string(),
                        at: Location::Triangle {
                            index: i as u64,
                            offset: 84 + 50 * i as u64,
                        },
                        value: f.to_string(),
                    });
                }
                *v = f as f64;
            }
            surface.points.push(DVec3::from_array(p));
        }
        let s = 3 * i as u32;
        surface.triangles.push([s, s + 1, s + 2]);
    }
    Ok(surface)
}

fn writer(path: &Path) -> Result<Box<dyn Write>, SurfaceError> {
    let f = std::fs::File::create(path).map_err(|source| SurfaceError::Write {
        file: path.display().to_string(),
        source,
    })?;
    let buf = std::io::BufWriter::with_capacity(1 << 16, f);
    let gz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    Ok(if gz {
        Box::new(flate2::write::GzEncoder::new(
            buf,
            flate2::Compression::default(),
        ))
    } else {
        Box::new(buf)
    })
}

/// Writes `surface` as ascii STL, one `solid` per non-empty patch, with
/// coordinates in shortest round-trip form (reading back gives the same
/// f64 values). A path ending in `.gz` is gzipped.
pub fn write_stl_ascii(surface: &Surface, path: &Path) -> Result<(), SurfaceError> {
    let werr = |source| SurfaceError::Write {
        file: path.display().to_string(),
        source,
    };
    let mut w = writer(path)?;
    let n_patches = surface.n_patches();
    let by_patch = Incidence::from_pairs(n_patches, || {
        surface.patch.iter().enumerate().map(|(t, &p)| (p, t))
    });
    for p in 0..n_patches {
        let tris = by_patch.row(p);
        if tris.is_empty() {
            continue;
        }
        let name = surface
            .patch_names
            .get(p)
            .cloned()
            .unwrap_or_else(|| format!("patch{p}"));
        writeln!(w, "solid {name}").map_err(werr)?;
        for &t in tris {
            let [a, b, c] = surface.corners(t);
            let n = crate::geom::triangle::normal(a, b, c);
            writeln!(w, "  facet normal {} {} {}", n.x, n.y, n.z).map_err(werr)?;
            writeln!(w, "    outer loop").map_err(werr)?;
            for v in [a, b, c] {
                writeln!(w, "      vertex {} {} {}", v.x, v.y, v.z).map_err(werr)?;
            }
            writeln!(w, "    endloop").map_err(werr)?;
            writeln!(w, "  endfacet").map_err(werr)?;
        }
        writeln!(w, "endsolid {name}").map_err(werr)?;
    }
    w.flush().map_err(werr)
}

/// Writes `surface` as binary STL (coordinates rounded to f32; patches are
/// not kept, binary STL has no place for them). A path ending in `.gz` is
/// gzipped.
pub fn write_stl_binary(surface: &Surface, path: &Path) -> Result<(), SurfaceError> {
    let werr = |source| SurfaceError::Write {
        file: path.display().to_string(),
        source,
    };
    let mut w = writer(path)?;
    let mut header = [b' '; 80];
    // Not starting with "solid", so that no reader mistakes it for ascii.
    let text = b"binary STL written by hexdom";
    header[..text.len()].copy_from_slice(text);
    w.write_all(&header).map_err(werr)?;
    w.write_all(&(surface.triangles.len() as u32).to_le_bytes())
        .map_err(werr)?;
    let mut rec = [0u8; 50];
    for t in 0..surface.triangles.len() {
        let [a, b, c] = surface.corners(t);
        let n = crate::geom::triangle::normal(a, b, c);
        for (k, v) in [n, a, b, c].iter().enumerate() {
            for j in 0..3 {
                let o = 12 * k + 4 * j;
                rec[o..o + 4].copy_from_slice(&(v[j] as f32).to_le_bytes());
            }
        }
        w.write_all(&rec).map_err(werr)?;
    }
    w.flush().map_err(werr)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TET: &str = "solid a\n facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 0 1 0\n   vertex 1 0 0\n  endloop\n endfacet\nendsolid a\nsolid b\n facet normal 0 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 0 1\n  endloop\n endfacet\nendsolid b\n";

    #[test]
    fn ascii_two_solids() {
        let (s, f) = read(TET.as_bytes(), "t.stl", "t").unwrap();
        assert_eq!(f, Format::StlAscii);
        assert_eq!(s.triangles.len(), 2);
        assert_eq!(s.patch, vec![0, 1]);
        assert_eq!(s.patch_names, vec!["a", "b"]);
    }

    #[test]
    fn ascii_errors_name_the_line() {
        let bad = TET.replace("vertex 0 1 0", "vertex 0 nan 0");
        let e = read(bad.as_bytes(), "t.stl", "t").unwrap_err();
        assert!(matches!(
            e,
            SurfaceError::NonFinite {
                at: Location::Line(5),
                ..
            }
        ));
        let bad = TET.replace("vertex 0 1 0", "vertex 0 x 0");
        let e = read(bad.as_bytes(), "t.stl", "t").unwrap_err();
        assert!(e.to_string().contains("line 5"), "{e}");
    }

    #[test]
    fn binary_header_starting_with_solid_is_binary() {
        let mut d = vec![b' '; 84];
        d[..5].copy_from_slice(b"solid");
        d[80..84].copy_from_slice(&1u32.to_le_bytes());
        let mut rec = [0u8; 50];
        for (k, v) in [1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0].iter().enumerate() {
            rec[24 + 4 * k..28 + 4 * k].copy_from_slice(&v.to_le_bytes());
        }
        d.extend_from_slice(&rec);
        let (s, f) = read(&d, "b.stl", "b").unwrap();
        assert_eq!(f, Format::StlBinary);
        assert_eq!(s.points[1], DVec3::X);
    }
}

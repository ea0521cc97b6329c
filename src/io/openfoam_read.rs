//! OpenFOAM polyMesh reader, ascii and binary (`faceList` and
//! `faceCompactList`), for `hexdom check` and round-trip tests.
//!
//! A small tokenizer reads the dictionary parts; binary lists are taken as
//! raw little-endian bytes of the widths the header's `arch` declares.

use super::IoError;
use crate::mesh::polymesh::{CellZone, FaceZone, Patch, PatchKind, PolyMesh};
use glam::DVec3;
use std::path::{Path, PathBuf};

/// Reads `case_dir/constant/polyMesh`.
pub fn read_polymesh(case_dir: &Path) -> Result<PolyMesh, IoError> {
    read_polymesh_dir(&case_dir.join("constant/polyMesh"))
}

/// Reads region `region` of a multi-region case (`constant/<region>/polyMesh`).
pub fn read_polymesh_region(case_dir: &Path, region: &str) -> Result<PolyMesh, IoError> {
    read_polymesh_dir(&case_dir.join("constant").join(region).join("polyMesh"))
}

/// Reads a polyMesh directory (holding points, faces, owner, ...).
pub fn read_polymesh_dir(dir: &Path) -> Result<PolyMesh, IoError> {
    let points = {
        let mut f = FoamFile::open(&dir.join("points"))?;
        // A point takes at least `(0 0 0)` in ascii, three scalars in binary.
        let n = if f.binary {
            f.lex.count_within(3 * f.scalar_bytes, "points")?
        } else {
            f.lex.count_within(7, "points")?
        };
        let mut pts = Vec::with_capacity(n);
        if f.binary {
            let r = f.lex.raw_list(n * 3 * f.scalar_bytes)?;
            let mut vals = raw_scalars(&f.lex.buf[r], f.scalar_bytes);
            for _ in 0..n {
                let x = vals.next().unwrap();
                let y = vals.next().unwrap();
                let z = vals.next().unwrap();
                pts.push(DVec3::new(x, y, z));
            }
        } else {
            f.lex.expect(b'(')?;
            for _ in 0..n {
                f.lex.expect(b'(')?;
                let x = f.lex.number()?;
                let y = f.lex.number()?;
                let z = f.lex.number()?;
                f.lex.expect(b')')?;
                pts.push(DVec3::new(x, y, z));
            }
            f.lex.expect(b')')?;
        }
        pts
    };

    let (face_offsets, face_verts) = {
        let mut f = FoamFile::open(&dir.join("faces"))?;
        if f.class == "faceCompactList" {
            let offsets = f.labels(usize::MAX)?;
            let verts = f.labels(usize::MAX)?;
            if offsets.first().is_some_and(|&o| o != 0) {
                return Err(f.lex.error("the first face offset is not 0"));
            }
            (offsets, verts)
        } else {
            // A face takes at least `3(0 0 0)`; a vertex label two bytes.
            let n = f.lex.count_within(8, "faces")?;
            let mut offsets = Vec::with_capacity(n + 1);
            let mut verts = Vec::with_capacity(3 * n);
            offsets.push(0u32);
            f.lex.expect(b'(')?;
            for _ in 0..n {
                let k = f.lex.count_within(2, "face vertices")?;
                f.lex.expect(b'(')?;
                for _ in 0..k {
                    verts.push(f.lex.label()?);
                }
                f.lex.expect(b')')?;
                offsets.push(verts.len() as u32);
            }
            f.lex.expect(b')')?;
            (offsets, verts)
        }
    };
    let n_faces = face_offsets.len().saturating_sub(1);
    // Owner and neighbour lists are no longer than the face list (a
    // uniform `N{v}` list costs nothing in the file but N in memory).
    let owner = FoamFile::open(&dir.join("owner"))?.labels(n_faces)?;
    let neighbour = FoamFile::open(&dir.join("neighbour"))?.labels(n_faces)?;
    let err = |file: &str, msg: String| IoError::Parse {
        path: dir.join(file),
        msg,
    };
    if owner.len() != n_faces {
        return Err(err(
            "owner",
            format!("{} owners for {} faces", owner.len(), n_faces),
        ));
    }
    if neighbour.len() > n_faces {
        return Err(err(
            "neighbour",
            format!("{} neighbours for {} faces", neighbour.len(), n_faces),
        ));
    }
    if face_offsets.windows(2).any(|w| w[0] > w[1])
        || face_offsets.last().map_or(0, |&l| l as usize) != face_verts.len()
    {
        return Err(err("faces", "face offsets are not consistent".into()));
    }
    if let Some(&v) = face_verts.iter().find(|&&v| v as usize >= points.len()) {
        return Err(err(
            "faces",
            format!("vertex {v} out of range ({} points)", points.len()),
        ));
    }
    let n_cells = owner
        .iter()
        .chain(neighbour.iter())
        .map(|&c| c as usize + 1)
        .max()
        .unwrap_or(0);
    // Every cell has at least four faces, each face one owner and at most
    // one neighbour: a larger cell label is a corrupt file, not a mesh.
    let most = (owner.len() + neighbour.len()) / 4;
    if n_cells > most {
        let file = if owner.iter().any(|&c| c as usize + 1 == n_cells) {
            "owner"
        } else {
            "neighbour"
        };
        return Err(err(
            file,
            format!(
                "cell label {} is out of range: {n_faces} faces ({} internal) bound at most {most} cells",
                n_cells - 1,
                neighbour.len()
            ),
        ));
    }

    let patches = read_boundary(&dir.join("boundary"))?;
    check_patch_ranges(&dir.join("boundary"), &patches, neighbour.len(), n_faces)?;
    let cell_zones = read_zones(&dir.join("cellZones"), "cellLabels", n_cells)?
        .into_iter()
        .map(|(name, cells, _)| CellZone { name, cells })
        .collect();
    let face_zones = read_zones(&dir.join("faceZones"), "faceLabels", n_faces)?
        .into_iter()
        .map(|(name, faces, flip)| {
            let flip = flip.unwrap_or_else(|| vec![false; faces.len()]);
            FaceZone { name, faces, flip }
        })
        .collect();
    Ok(PolyMesh {
        points,
        face_offsets,
        face_verts,
        owner,
        neighbour,
        n_cells,
        patches,
        cell_zones,
        face_zones,
    })
}

fn raw_scalars(raw: &[u8], width: usize) -> impl Iterator<Item = f64> + '_ {
    raw.chunks_exact(width).map(move |c| {
        if width == 8 {
            f64::from_le_bytes(c.try_into().unwrap())
        } else {
            f32::from_le_bytes(c.try_into().unwrap()) as f64
        }
    })
}

/// The patches must follow the internal faces in order, each starting where
/// the one before ends, the last ending at the last face (OpenFOAM's own
/// layout; checkMesh crashes on a `boundary` that claims more faces).
fn check_patch_ranges(
    path: &Path,
    patches: &[Patch],
    n_internal: usize,
    n_faces: usize,
) -> Result<(), IoError> {
    let err = |msg: String| IoError::Parse {
        path: path.to_path_buf(),
        msg,
    };
    let mut next = n_internal;
    for p in patches {
        if p.start != next {
            return Err(err(format!(
                "patch {}: startFace {} should be {next} (where the {} before it end)",
                p.name,
                p.start,
                if next == n_internal {
                    "internal faces"
                } else {
                    "patches"
                }
            )));
        }
        next = p
            .start
            .checked_add(p.size)
            .filter(|&e| e <= n_faces)
            .ok_or_else(|| {
                err(format!(
                    "patch {}: startFace {} + nFaces {} runs past the {n_faces} faces the mesh has",
                    p.name, p.start, p.size
                ))
            })?;
    }
    if next != n_faces {
        return Err(err(format!(
            "the patches cover faces {n_internal}..{next}, but the mesh has {n_faces} faces ({} boundary faces in no patch)",
            n_faces - next
        )));
    }
    Ok(())
}

/// The entries of a list of named dictionaries (`boundary`, the zone
/// files): `entry` reads each from just after its name, given the name.
/// Each takes at least `a{}` in the file, which bounds the count.
fn read_named_entries<T>(
    path: &Path,
    what: &str,
    mut entry: impl FnMut(&mut FoamFile, String) -> Result<T, IoError>,
) -> Result<Vec<T>, IoError> {
    let mut f = FoamFile::open(path)?;
    let n = f.lex.count_within(3, what)?;
    f.lex.expect(b'(')?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let name = f.lex.word()?;
        out.push(entry(&mut f, name)?);
    }
    Ok(out)
}

fn read_boundary(path: &Path) -> Result<Vec<Patch>, IoError> {
    read_named_entries(path, "patches", |f, name| {
        let dict = f.lex.dict()?;
        let get = |k: &str| dict.iter().find(|(key, _)| key == k).map(|(_, v)| v);
        let scalar_entry = |k: &str| -> Result<usize, IoError> {
            get(k)
                .and_then(|v| v.first())
                .and_then(|t| t.parse().ok())
                .ok_or_else(|| f.lex.error(&format!("patch {name}: missing or bad '{k}'")))
        };
        let word_entry = |k: &str| get(k).and_then(|v| v.first()).cloned().unwrap_or_default();
        let ty = word_entry("type");
        let kind = match ty.as_str() {
            "wall" => PatchKind::Wall,
            "patch" => PatchKind::Patch,
            "symmetryPlane" => PatchKind::SymmetryPlane,
            "symmetry" => PatchKind::Symmetry,
            "empty" => PatchKind::Empty,
            "mappedWall" => PatchKind::MappedWall {
                sample_region: word_entry("sampleRegion"),
                sample_patch: word_entry("samplePatch"),
            },
            other => {
                return Err(f.lex.error(&format!(
                    "patch {name}: type '{other}' is not one hexdom handles"
                )))
            }
        };
        // inGroups is `[List<word>] N(a b ...)`: keep the words inside.
        let in_groups = get("inGroups")
            .map(|v| {
                let open = v.iter().position(|t| t == "(").map_or(0, |i| i + 1);
                v[open..]
                    .iter()
                    .take_while(|t| *t != ")")
                    .cloned()
                    .collect()
            })
            .unwrap_or_default();
        Ok(Patch {
            size: scalar_entry("nFaces")?,
            start: scalar_entry("startFace")?,
            name,
            kind,
            in_groups,
        })
    })
}

type Zone = (String, Vec<u32>, Option<Vec<bool>>);

/// Reads a cellZones or faceZones file; a missing file means no zones.
/// Labels must be below `n_items` (cells or faces).
fn read_zones(path: &Path, labels_key: &str, n_items: usize) -> Result<Vec<Zone>, IoError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    read_named_entries(path, "zones", |f, name| {
        f.lex.expect(b'{')?;
        let mut labels = Vec::new();
        let mut flip: Option<Vec<bool>> = None;
        loop {
            if f.lex.peek() == Some(b'}') {
                f.lex.expect(b'}')?;
                break;
            }
            let key = f.lex.word()?;
            if key == labels_key || key == "flipMap" {
                if f.lex.peek_is_alpha() {
                    f.lex.word()?; // List<label> / List<bool>
                }
                let w = if key == "flipMap" { 1 } else { f.label_bytes };
                let v = f.labels_of_width(w, n_items)?;
                f.lex.expect(b';')?;
                if key != "flipMap" {
                    if let Some(&bad) = v.iter().find(|&&x| x as usize >= n_items) {
                        return Err(f.lex.error(&format!(
                            "zone {name}: label {bad} out of range ({n_items} {})",
                            if labels_key == "cellLabels" {
                                "cells"
                            } else {
                                "faces"
                            }
                        )));
                    }
                }
                if key == "flipMap" {
                    flip = Some(v.into_iter().map(|x| x != 0).collect());
                } else {
                    labels = v;
                }
            } else {
                f.lex.skip_entry()?;
            }
        }
        if flip.as_ref().is_some_and(|f| f.len() != labels.len()) {
            return Err(f.lex.error(&format!(
                "zone {name}: flipMap has {} entries for {} faces",
                flip.map_or(0, |f| f.len()),
                labels.len()
            )));
        }
        Ok((name, labels, flip))
    })
}

/// An open OpenFOAM file positioned after its `FoamFile` header.
struct FoamFile {
    lex: Lexer,
    binary: bool,
    class: String,
    label_bytes: usize,
    scalar_bytes: usize,
}

impl FoamFile {
    fn open(path: &Path) -> Result<FoamFile, IoError> {
        let buf = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
        let mut lex = Lexer {
            buf,
            pos: 0,
            path: path.to_path_buf(),
        };
        let w = lex.word()?;
        if w != "FoamFile" {
            return Err(lex.error("no FoamFile header"));
        }
        let dict = lex.dict()?;
        let get = |k: &str| {
            dict.iter()
                .find(|(key, _)| key == k)
                .and_then(|(_, v)| v.first())
                .cloned()
                .unwrap_or_default()
        };
        let binary = get("format") == "binary";
        let arch = get("arch");
        let width = |key: &str, default: usize| {
            arch.split(';')
                .find_map(|p| p.strip_prefix(key))
                .and_then(|v| v.parse::<usize>().ok())
                .map_or(default, |bits| bits / 8)
        };
        let label_bytes = width("label=", 4);
        let scalar_bytes = width("scalar=", 8);
        if binary && (![4, 8].contains(&label_bytes) || ![4, 8].contains(&scalar_bytes)) {
            return Err(lex.error(&format!("unsupported arch '{arch}'")));
        }
        Ok(FoamFile {
            lex,
            binary,
            class: get("class"),
            label_bytes,
            scalar_bytes,
        })
    }

    /// Reads a label list: ascii `N(...)`, uniform `N{v}`, or binary; a
    /// uniform list may hold at most `max` items (lists written out in full
    /// are bounded by the file's size).
    fn labels(&mut self, max: usize) -> Result<Vec<u32>, IoError> {
        self.labels_of_width(self.label_bytes, max)
    }

    /// [`Self::labels`] with binary items `w` bytes wide (1 for bools).
    fn labels_of_width(&mut self, w: usize, max: usize) -> Result<Vec<u32>, IoError> {
        let n = self.lex.count()?;
        if self.lex.peek() == Some(b'{') {
            if n > max {
                return Err(self.lex.error(&format!(
                    "uniform list of {n} items, but at most {max} are possible here"
                )));
            }
            self.lex.expect(b'{')?;
            let v = self.lex.label()?;
            self.lex.expect(b'}')?;
            return Ok(vec![v; n]);
        }
        if self.binary {
            if n == 0 {
                // OpenFOAM writes an empty binary list as the bare count,
                // but accept "0()" too.
                if self.lex.peek() == Some(b'(') {
                    self.lex.expect(b'(')?;
                    self.lex.expect(b')')?;
                }
                return Ok(Vec::new());
            }
            let bytes = n
                .checked_mul(w)
                .ok_or_else(|| self.lex.error(&format!("list of {n} items is too long")))?;
            let r = self.lex.raw_list(bytes)?;
            let mut out = Vec::with_capacity(n);
            for c in self.lex.buf[r].chunks_exact(w) {
                let v = match w {
                    1 => c[0] as i64,
                    4 => i32::from_le_bytes(c.try_into().unwrap()) as i64,
                    _ => i64::from_le_bytes(c.try_into().unwrap()),
                };
                match u32::try_from(v) {
                    Ok(x) => out.push(x),
                    Err(_) => return Err(self.lex.error(&format!("label {v} out of range"))),
                }
            }
            Ok(out)
        } else {
            self.lex.check_room(n, 2, "labels")?;
            self.lex.expect(b'(')?;
            let mut out = Vec::with_capacity(n);
            for _ in 0..n {
                out.push(self.lex.label()?);
            }
            self.lex.expect(b')')?;
            Ok(out)
        }
    }
}

struct Lexer {
    buf: Vec<u8>,
    pos: usize,
    path: PathBuf,
}

fn is_punct(c: u8) -> bool {
    matches!(c, b'(' | b')' | b'{' | b'}' | b';' | b'[' | b']')
}

impl Lexer {
    fn error(&self, msg: &str) -> IoError {
        let line = 1 + self.buf[..self.pos.min(self.buf.len())]
            .iter()
            .filter(|&&c| c == b'\n')
            .count();
        IoError::Parse {
            path: self.path.clone(),
            msg: format!("line {line}: {msg}"),
        }
    }

    fn skip_ws(&mut self) {
        loop {
            while self.pos < self.buf.len() && self.buf[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.buf[self.pos..].starts_with(b"//") {
                while self.pos < self.buf.len() && self.buf[self.pos] != b'\n' {
                    self.pos += 1;
                }
            } else if self.buf[self.pos..].starts_with(b"/*") {
                match self.buf[self.pos + 2..].windows(2).position(|w| w == b"*/") {
                    Some(i) => self.pos += 2 + i + 2,
                    None => self.pos = self.buf.len(),
                }
            } else {
                return;
            }
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.buf.get(self.pos).copied()
    }

    fn peek_is_alpha(&mut self) -> bool {
        self.peek().is_some_and(|c| c.is_ascii_alphabetic())
    }

    fn expect(&mut self, c: u8) -> Result<(), IoError> {
        match self.peek() {
            Some(x) if x == c => {
                self.pos += 1;
                Ok(())
            }
            Some(x) => Err(self.error(&format!("expected '{}', found '{}'", c as char, x as char))),
            None => Err(self.error(&format!("expected '{}', found end of file", c as char))),
        }
    }

    /// A word, number or quoted string (quotes removed), or one punctuation mark.
    fn token(&mut self) -> Result<String, IoError> {
        let Some(c) = self.peek() else {
            return Err(self.error("unexpected end of file"));
        };
        if is_punct(c) {
            self.pos += 1;
            return Ok((c as char).to_string());
        }
        if c == b'"' {
            let start = self.pos + 1;
            let end = self.buf[start..]
                .iter()
                .position(|&x| x == b'"')
                .ok_or_else(|| self.error("unterminated string"))?;
            self.pos = start + end + 1;
            return Ok(String::from_utf8_lossy(&self.buf[start..start + end]).into_owned());
        }
        let start = self.pos;
        while self.pos < self.buf.len()
            && !self.buf[self.pos].is_ascii_whitespace()
            && !is_punct(self.buf[self.pos])
        {
            self.pos += 1;
        }
        Ok(String::from_utf8_lossy(&self.buf[start..self.pos]).into_owned())
    }

    fn word(&mut self) -> Result<String, IoError> {
        let t = self.token()?;
        if t.len() == 1 && is_punct(t.as_bytes()[0]) {
            return Err(self.error(&format!("expected a word, found '{t}'")));
        }
        Ok(t)
    }

    fn number(&mut self) -> Result<f64, IoError> {
        let t = self.token()?;
        t.parse()
            .map_err(|_| self.error(&format!("expected a number, found '{t}'")))
    }

    fn label(&mut self) -> Result<u32, IoError> {
        let t = self.token()?;
        t.parse()
            .map_err(|_| self.error(&format!("expected a non-negative label, found '{t}'")))
    }

    fn count(&mut self) -> Result<usize, IoError> {
        Ok(self.label()? as usize)
    }

    /// A list's count, refused when the rest of the file cannot hold that
    /// many items of at least `min_bytes` each (so a corrupt count never
    /// turns into a huge allocation).
    fn count_within(&mut self, min_bytes: usize, what: &str) -> Result<usize, IoError> {
        let n = self.count()?;
        self.check_room(n, min_bytes, what)?;
        Ok(n)
    }

    fn check_room(&self, n: usize, min_bytes: usize, what: &str) -> Result<(), IoError> {
        let left = self.buf.len().saturating_sub(self.pos);
        if n.checked_mul(min_bytes).is_none_or(|b| b > left) {
            return Err(self.error(&format!(
                "a list of {n} {what} cannot fit in the {left} bytes left in the file (a wrong count?)"
            )));
        }
        Ok(())
    }

    /// After a binary list's count: `(` then `n` raw bytes then `)`.
    fn raw_list(&mut self, n: usize) -> Result<std::ops::Range<usize>, IoError> {
        self.expect(b'(')?;
        let start = self.pos;
        if n >= self.buf.len().saturating_sub(start) || self.buf[start + n] != b')' {
            return Err(self.error(&format!("binary list of {n} bytes is truncated")));
        }
        self.pos = start + n + 1;
        Ok(start..start + n)
    }

    /// A `{ key value...; ... }` dictionary as (key, tokens) pairs;
    /// sub-dictionaries are skipped.
    fn dict(&mut self) -> Result<Vec<(String, Vec<String>)>, IoError> {
        self.expect(b'{')?;
        let mut out = Vec::new();
        loop {
            if self.peek() == Some(b'}') {
                self.pos += 1;
                return Ok(out);
            }
            let key = self.word()?;
            if self.peek() == Some(b'{') {
                self.skip_block()?;
                continue;
            }
            let mut vals = Vec::new();
            let mut depth = 0;
            loop {
                let t = self.token()?;
                match t.as_str() {
                    ";" if depth == 0 => break,
                    "(" => depth += 1,
                    ")" => depth -= 1,
                    _ => {}
                }
                vals.push(t);
            }
            out.push((key, vals));
        }
    }

    fn skip_block(&mut self) -> Result<(), IoError> {
        self.expect(b'{')?;
        let mut depth = 1;
        while depth > 0 {
            match self.token()?.as_str() {
                "{" => depth += 1,
                "}" => depth -= 1,
                _ => {}
            }
        }
        Ok(())
    }

    /// Skips the rest of an entry whose key was read: up to `;` or a block.
    fn skip_entry(&mut self) -> Result<(), IoError> {
        if self.peek() == Some(b'{') {
            return self.skip_block();
        }
        let mut depth = 0;
        loop {
            match self.token()?.as_str() {
                ";" if depth == 0 => return Ok(()),
                "(" => depth += 1,
                ")" => depth -= 1,
                _ => {}
            }
        }
    }
}

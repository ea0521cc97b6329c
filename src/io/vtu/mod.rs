//! VTU (VTK XML unstructured grid) writer for ParaView.
//!
//! Cells that are exactly a hexahedron, wedge (prism), pyramid or
//! tetrahedron are written as those VTK types, their vertices ordered as
//! VTK's cell models require (checked face by face against the model);
//! every other cell is a `VTK_POLYHEDRON` with its face stream. Data are
//! binary: raw appended, or base64 inline.

mod shape;

use super::{IoError, WriteFigures};
use crate::geom::Incidence;
use crate::mesh::polymesh::PolyMesh;
use crate::mesh::quality::QualityReport;
use rayon::prelude::*;
use shape::{vtk_shape, CellFaces, MeshCell, VTK_POLYHEDRON};
use std::borrow::Cow;
use std::io::Write;
use std::path::Path;

/// How binary data are stored in the file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// One `<AppendedData encoding="raw">` block (smallest, fastest).
    #[default]
    Raw,
    /// Base64 inside each `<DataArray>` (plain-text safe).
    Base64,
}

/// Values of one cell data array.
#[derive(Clone, Debug)]
pub enum CellValues {
    F64(Vec<f64>),
    I32(Vec<i32>),
}

/// A named cell data array; it must have one value per cell.
#[derive(Clone, Debug)]
pub struct CellArray {
    pub name: String,
    pub values: CellValues,
}

/// The usual cell data: OpenFOAM shape code (0 hex, 1 prism, 2 wedge,
/// 3 pyramid, 4 tet-wedge, 5 tet, 6 polyhedron), region (cell zone index
/// or -1), volume, non-orthogonality (max over the cell's faces, degrees),
/// skewness (max) and aspect ratio; from `quality`, the report of `mesh`.
pub fn standard_cell_arrays(mesh: &PolyMesh, quality: &QualityReport) -> Vec<CellArray> {
    let shapes: Vec<i32> = quality
        .cell_shapes
        .iter()
        .map(|s| s.code() as i32)
        .collect();
    let mut region = vec![-1i32; mesh.n_cells];
    for (z, zone) in mesh.cell_zones.iter().enumerate() {
        for &c in &zone.cells {
            region[c as usize] = z as i32;
        }
    }
    let m = &quality.metrics;
    // Two passes over the faces, each on one thread, side by side.
    let (non_ortho, skewness) =
        rayon::join(|| m.cell_non_ortho_deg(mesh), || m.cell_skewness(mesh));
    vec![
        CellArray {
            name: "cellShape".into(),
            values: CellValues::I32(shapes),
        },
        CellArray {
            name: "region".into(),
            values: CellValues::I32(region),
        },
        CellArray {
            name: "volume".into(),
            values: CellValues::F64(m.cell_volumes.clone()),
        },
        CellArray {
            name: "nonOrthogonality".into(),
            values: CellValues::F64(non_ortho),
        },
        CellArray {
            name: "skewness".into(),
            values: CellValues::F64(skewness),
        },
        CellArray {
            name: "aspectRatio".into(),
            values: CellValues::F64(m.aspect_ratio.clone()),
        },
    ]
}

/// Bytes of the file buffer in [`write_vtu`].
const WRITE_BUFFER: usize = 1 << 16;

/// Fewest and most cells numbered as one run in [`write_vtu`]: runs of
/// about an eighth of a thread's share, so that the threads stay evenly
/// loaded while each run's vectors are few and long.
const MIN_RUN: usize = 1 << 12;
const MAX_RUN: usize = 1 << 16;

/// A run's face-offset entry for a cell of a VTK shape (VTK's -1).
const NO_FACES: u32 = u32::MAX;

/// The VTK cell streams of a run of cells, as 32-bit values: point ids,
/// counts, and ends counted from the run's own start (moved past the runs
/// before only as they are written, [`Data::Ends`]).
struct CellStreams {
    connectivity: Vec<u32>,
    offsets: Vec<u32>,
    types: Vec<u8>,
    face_stream: Vec<u32>,
    /// [`NO_FACES`] for a cell of a VTK shape, else the end of its faces
    /// in `face_stream`.
    face_offsets: Vec<u32>,
    any_poly: bool,
    /// Scratch: the faces of the polyhedron being written.
    scratch: CellFaces,
    /// Scratch: a polyhedron's vertices, sorted.
    verts: Vec<u32>,
}

impl CellStreams {
    fn with_capacity(n_cells: usize) -> CellStreams {
        CellStreams {
            connectivity: Vec::with_capacity(n_cells * 8),
            offsets: Vec::with_capacity(n_cells),
            types: Vec::with_capacity(n_cells),
            face_stream: Vec::new(),
            face_offsets: Vec::with_capacity(n_cells),
            any_poly: false,
            scratch: CellFaces::default(),
            verts: Vec::new(),
        }
    }

    /// Adds the cell of faces `faces` (its row of [`cell_face_lists`]): a
    /// VTK shape by its numbering, any other cell as a polyhedron with its
    /// outward faces.
    fn push_cell(&mut self, mesh: &PolyMesh, faces: &[u32]) {
        match vtk_shape(&MeshCell { mesh, row: faces }) {
            Some(numbered) => {
                self.connectivity.extend_from_slice(numbered.verts());
                self.types.push(numbered.ty);
                self.face_offsets.push(NO_FACES);
            }
            None => {
                self.any_poly = true;
                let cell = &mut self.scratch;
                cell.fill(mesh, faces);
                let verts = &mut self.verts;
                verts.clear();
                verts.extend_from_slice(&cell.verts);
                verts.sort_unstable();
                let n = dedup_sorted(verts);
                self.connectivity.extend_from_slice(&verts[..n]);
                self.types.push(VTK_POLYHEDRON);
                self.face_stream.push(cell.len() as u32);
                for f in cell.iter() {
                    self.face_stream.push(f.len() as u32);
                    self.face_stream.extend_from_slice(f);
                }
                self.face_offsets.push(self.face_stream.len() as u32);
            }
        }
        self.offsets.push(self.connectivity.len() as u32);
    }
}

/// Moves the distinct values of the sorted `v` to its front; returns
/// their count.
fn dedup_sorted(v: &mut [u32]) -> usize {
    let mut n = 0;
    for i in 0..v.len() {
        if n == 0 || v[i] != v[n - 1] {
            v[n] = v[i];
            n += 1;
        }
    }
    n
}

/// The data of one array, borrowed from where it already is (the cell
/// streams as the runs' pieces, one after another): written little-endian
/// straight into the file, never copied whole.
enum Data<'a> {
    Points(&'a [crate::geom::DVec3]),
    /// Point ids and counts: `Int32` (their bytes as they are), or widened
    /// to `Int64` when `wide`.
    Ids {
        parts: Vec<&'a [u32]>,
        wide: bool,
    },
    /// Run-local ends, each run's moved on by its `u64` (the lengths of
    /// the runs before), [`NO_FACES`] written as -1: `Int32` or `Int64`.
    Ends {
        parts: Vec<(&'a [u32], u64)>,
        wide: bool,
    },
    U8(Vec<&'a [u8]>),
    F64(&'a [f64]),
    I32(&'a [i32]),
}

impl Data<'_> {
    fn n_bytes(&self) -> usize {
        let width = |wide: bool| if wide { 8 } else { 4 };
        match self {
            Data::Points(v) => v.len() * 24,
            Data::Ids { parts, wide } => {
                parts.iter().map(|v| v.len()).sum::<usize>() * width(*wide)
            }
            Data::Ends { parts, wide } => {
                parts.iter().map(|(v, _)| v.len()).sum::<usize>() * width(*wide)
            }
            Data::U8(parts) => parts.iter().map(|v| v.len()).sum(),
            Data::F64(v) => v.len() * 8,
            Data::I32(v) => v.len() * 4,
        }
    }

    /// The VTK type the values are written as.
    fn vtk_type(&self) -> &'static str {
        match self {
            Data::Points(_) | Data::F64(_) => "Float64",
            Data::Ids { wide: true, .. } | Data::Ends { wide: true, .. } => "Int64",
            Data::Ids { .. } | Data::Ends { .. } | Data::I32(_) => "Int32",
            Data::U8(_) => "UInt8",
        }
    }

    /// Writes the values' little-endian bytes to `w`: the points through
    /// one small buffer used again and again (no copy of them all, whose
    /// fresh pages cost more than the copy), the rest as [`Data::le_bytes`]
    /// gives them.
    fn write_le(&self, w: &mut impl Write) -> std::io::Result<()> {
        match self {
            Data::Points(v) => {
                const RUN: usize = 1 << 12;
                let mut b = Vec::with_capacity(24 * RUN);
                for pts in v.chunks(RUN) {
                    b.clear();
                    for p in pts {
                        b.extend_from_slice(&p.x.to_le_bytes());
                        b.extend_from_slice(&p.y.to_le_bytes());
                        b.extend_from_slice(&p.z.to_le_bytes());
                    }
                    w.write_all(&b)?;
                }
                Ok(())
            }
            _ => {
                for piece in self.le_bytes() {
                    w.write_all(&piece)?;
                }
                Ok(())
            }
        }
    }

    /// The values as little-endian bytes, in pieces that follow one
    /// another: borrowed as they are on a little-endian machine (points
    /// copied out of their vectors, ends moved on, each on all threads),
    /// converted on a big-endian one.
    fn le_bytes(&self) -> Vec<Cow<'_, [u8]>> {
        fn le<T: bytemuck::Pod, const N: usize>(
            v: &[T],
            to_le: impl Fn(T) -> [u8; N] + Sync,
        ) -> Cow<'_, [u8]> {
            if cfg!(target_endian = "little") {
                Cow::Borrowed(bytemuck::cast_slice(v))
            } else {
                Cow::Owned(v.iter().flat_map(|&x| to_le(x)).collect())
            }
        }
        match self {
            Data::Points(v) => {
                const RUN: usize = 1 << 12;
                let mut b = vec![0u8; 24 * v.len()];
                b.par_chunks_mut(24 * RUN)
                    .zip(v.par_chunks(RUN))
                    .for_each(|(out, pts)| {
                        for (o, p) in out.chunks_exact_mut(24).zip(pts) {
                            o[..8].copy_from_slice(&p.x.to_le_bytes());
                            o[8..16].copy_from_slice(&p.y.to_le_bytes());
                            o[16..].copy_from_slice(&p.z.to_le_bytes());
                        }
                    });
                vec![Cow::Owned(b)]
            }
            Data::Ids { parts, wide: false } => {
                parts.iter().map(|v| le(v, u32::to_le_bytes)).collect()
            }
            Data::Ids { parts, wide: true } => parts
                .par_iter()
                .map(|v| Cow::Owned(le_values(v, |x| i64::from(x).to_le_bytes())))
                .collect(),
            Data::Ends { parts, wide } => parts
                .par_iter()
                .map(|&(v, base)| {
                    let value = |x: u32| {
                        if x == NO_FACES {
                            -1
                        } else {
                            (u64::from(x) + base) as i64
                        }
                    };
                    Cow::Owned(if *wide {
                        le_values(v, |x| value(x).to_le_bytes())
                    } else {
                        le_values(v, |x| (value(x) as i32).to_le_bytes())
                    })
                })
                .collect(),
            Data::U8(parts) => parts.iter().map(|&v| Cow::Borrowed(v)).collect(),
            Data::F64(v) => vec![le(v, f64::to_le_bytes)],
            Data::I32(v) => vec![le(v, i32::to_le_bytes)],
        }
    }
}

/// The little-endian bytes `to_le` gives each of `v`, one after another.
fn le_values<const N: usize>(v: &[u32], to_le: impl Fn(u32) -> [u8; N]) -> Vec<u8> {
    let mut out = Vec::with_capacity(v.len() * N);
    for &x in v {
        out.extend_from_slice(&to_le(x));
    }
    out
}

/// Input bytes base64-encoded per task, and per write: multiples of 3, so
/// that every piece but the last encodes to whole groups without padding
/// and the pieces join into the one stream a single encoder would give.
const B64_PIECE: usize = 3 << 15;
const B64_WINDOW: usize = 3 << 20;

/// Writes `header` then `data` as one base64 stream (standard alphabet,
/// padded at its end, no line breaks), the data encoded a window at a time
/// in pieces on all threads.
fn write_base64(w: &mut impl Write, header: [u8; 8], data: &[u8]) -> std::io::Result<()> {
    use base64::Engine as _;
    let engine = &base64::engine::general_purpose::STANDARD;
    // The header and the first data byte make 9 bytes: whole groups, after
    // which the data start on a group boundary.
    let k = data.len().min(1);
    let mut first = [0u8; 9];
    first[..8].copy_from_slice(&header);
    first[8..8 + k].copy_from_slice(&data[..k]);
    w.write_all(engine.encode(&first[..8 + k]).as_bytes())?;
    let mut out = Vec::new();
    for window in data[k..].chunks(B64_WINDOW) {
        let n = base64::encoded_len(window.len(), true).expect("window length fits usize");
        out.resize(n, 0);
        window
            .par_chunks(B64_PIECE)
            .zip(out.par_chunks_mut(B64_PIECE / 3 * 4))
            .for_each(|(input, output)| {
                let n = engine
                    .encode_slice(input, output)
                    .expect("output sized for its input");
                debug_assert_eq!(n, output.len());
            });
        w.write_all(&out)?;
    }
    Ok(())
}

/// One `<DataArray>`: VTK type, name, components, data.
struct Array<'a> {
    name: String,
    ncomp: usize,
    data: Data<'a>,
}

/// Writes the `<DataArray>` elements of one section. Base64: the data
/// inline, encoded as they stream out. Raw: a reference into the appended
/// block, whose running length `appended` grows by each array's block.
fn write_arrays(
    w: &mut impl Write,
    arrays: &[Array],
    enc: Encoding,
    appended: &mut usize,
) -> std::io::Result<()> {
    for a in arrays {
        let comp = if a.ncomp > 1 {
            format!(" NumberOfComponents=\"{}\"", a.ncomp)
        } else {
            String::new()
        };
        match enc {
            Encoding::Raw => {
                writeln!(
                    w,
                    "        <DataArray type=\"{}\" Name=\"{}\"{comp} format=\"appended\" offset=\"{appended}\"/>",
                    a.data.vtk_type(),
                    a.name
                )?;
                *appended += 8 + a.data.n_bytes();
            }
            Encoding::Base64 => {
                write!(
                    w,
                    "        <DataArray type=\"{}\" Name=\"{}\"{comp} format=\"binary\">\n          ",
                    a.data.vtk_type(),
                    a.name
                )?;
                // One base64 stream over the length header and the data, as
                // VTK reads it.
                let header = (a.data.n_bytes() as u64).to_le_bytes();
                let pieces = a.data.le_bytes();
                let data = match pieces.as_slice() {
                    [one] => Cow::Borrowed(&one[..]),
                    _ => Cow::Owned(pieces.concat()),
                };
                write_base64(&mut *w, header, &data)?;
                writeln!(w, "\n        </DataArray>")?;
            }
        }
    }
    Ok(())
}

/// Marks a face in [`cell_face_lists`]'s rows as one the cell is the
/// neighbour of (so it is turned to face out of the cell): numbering the
/// cell then needs no look at the face's owner.
pub(super) const NEIGHBOUR_SIDE: u32 = 1 << 31;

/// Each cell's faces in increasing face order (as
/// `PolyMesh::cell_faces` lists them), those it is the neighbour of
/// marked with [`NEIGHBOUR_SIDE`]. The cells are cut into one range per
/// thread, each filling its own rows in one pass over the faces, so the
/// rows need no joining. Precondition: fewer faces than the mark.
fn cell_face_lists(mesh: &PolyMesh) -> Incidence<u32> {
    let (n_cells, n_internal) = (mesh.n_cells, mesh.neighbour.len());
    let mut start = vec![0u32; n_cells + 1];
    for &c in mesh.owner.iter().chain(&mesh.neighbour) {
        start[c as usize + 1] += 1;
    }
    for c in 0..n_cells {
        start[c + 1] += start[c];
    }
    let mut items = vec![0u32; start[n_cells] as usize];
    let n_ranges = rayon::current_num_threads().clamp(1, 8);
    let mut rest: &mut [u32] = &mut items;
    let mut ranges = Vec::with_capacity(n_ranges);
    for k in 0..n_ranges {
        let (lo, hi) = (k * n_cells / n_ranges, (k + 1) * n_cells / n_ranges);
        let (here, after) = rest.split_at_mut((start[hi] - start[lo]) as usize);
        ranges.push((lo as u32, hi as u32, here));
        rest = after;
    }
    ranges.into_par_iter().for_each(|(lo, hi, out)| {
        let base = start[lo as usize];
        let mut fill: Vec<u32> = start[lo as usize..hi as usize]
            .iter()
            .map(|&s| s - base)
            .collect();
        let mut put = |c: u32, f: u32| {
            if (lo..hi).contains(&c) {
                let k = &mut fill[(c - lo) as usize];
                out[*k as usize] = f;
                *k += 1;
            }
        };
        for (f, &o) in mesh.owner.iter().enumerate() {
            put(o, f as u32);
            if f < n_internal {
                put(mesh.neighbour[f], f as u32 | NEIGHBOUR_SIDE);
            }
        }
    });
    Incidence { start, items }
}

/// Writes `mesh` as a `.vtu` file at `path` with the given cell data
/// arrays (each with one value per cell). Returns the file's bytes and the
/// time taken (logged at debug level too, with the cell numbering's share).
///
/// The cell streams are `Int32` (half the bytes of `Int64`, and VTK turns
/// either into its own ids); a pair of them (connectivity and offsets,
/// faces and faceoffsets, each pair of one type as VTK's reader requires)
/// goes `Int64` only where its values pass `i32::MAX`.
pub fn write_vtu(
    path: &Path,
    mesh: &PolyMesh,
    cell_data: &[CellArray],
    enc: Encoding,
) -> Result<WriteFigures, IoError> {
    write_vtu_narrow_to(path, mesh, cell_data, enc, i32::MAX as u64)
}

/// [`write_vtu`], its cell streams `Int32` while their values are at most
/// `narrow_max` (a test sets it low to write the `Int64` form).
fn write_vtu_narrow_to(
    path: &Path,
    mesh: &PolyMesh,
    cell_data: &[CellArray],
    enc: Encoding,
    narrow_max: u64,
) -> Result<WriteFigures, IoError> {
    for a in cell_data {
        let n = match &a.values {
            CellValues::F64(v) => v.len(),
            CellValues::I32(v) => v.len(),
        };
        if n != mesh.n_cells {
            return Err(IoError::Invalid(format!(
                "cell data '{}' has {n} values for {} cells",
                a.name, mesh.n_cells
            )));
        }
    }
    if mesh.n_faces() >= NEIGHBOUR_SIDE as usize {
        return Err(IoError::Invalid(format!(
            "{} faces: the VTU writer takes fewer than {NEIGHBOUR_SIDE}",
            mesh.n_faces()
        )));
    }
    let t0 = std::time::Instant::now();
    let cell_faces = cell_face_lists(mesh);
    let t_faces = t0.elapsed().as_secs_f64();
    // The cells are numbered in runs on all threads and the runs written
    // one after another, each run's ends moved past the runs before as
    // they go out: the same bytes as one thread's streams.
    let run = (mesh.n_cells / (8 * rayon::current_num_threads().max(1))).clamp(MIN_RUN, MAX_RUN);
    let runs: Vec<CellStreams> = (0..mesh.n_cells)
        .step_by(run)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|first| {
            let last = (first + run).min(mesh.n_cells);
            let mut part = CellStreams::with_capacity(last - first);
            for c in first..last {
                part.push_cell(mesh, cell_faces.row(c));
            }
            part
        })
        .collect();
    drop(cell_faces);
    let mut before = Vec::with_capacity(runs.len());
    let (mut conn, mut face) = (0u64, 0u64);
    for part in &runs {
        before.push((conn, face));
        conn += part.connectivity.len() as u64;
        face += part.face_stream.len() as u64;
    }
    // Point ids, and counts of faces and face vertices, are below the
    // point count or the stream lengths.
    let n_points = mesh.points.len() as u64;
    let wide_cells = conn.max(n_points) > narrow_max;
    let wide_faces = face.max(n_points) > narrow_max;
    let any_poly = runs.iter().any(|p| p.any_poly);
    let ids = |f: fn(&CellStreams) -> &[u32]| runs.iter().map(f).collect::<Vec<_>>();
    let ends = |f: fn(&CellStreams) -> &[u32], by: fn((u64, u64)) -> u64| {
        runs.iter()
            .zip(&before)
            .map(|(p, &b)| (f(p), by(b)))
            .collect::<Vec<_>>()
    };
    let types: Vec<&[u8]> = runs.iter().map(|p| &p.types[..]).collect();

    let point_arrays = [Array {
        name: "Points".into(),
        ncomp: 3,
        data: Data::Points(&mesh.points),
    }];
    let mut cell_arrays = vec![
        Array {
            name: "connectivity".into(),
            ncomp: 1,
            data: Data::Ids {
                parts: ids(|p| &p.connectivity),
                wide: wide_cells,
            },
        },
        Array {
            name: "offsets".into(),
            ncomp: 1,
            data: Data::Ends {
                parts: ends(|p| &p.offsets, |b| b.0),
                wide: wide_cells,
            },
        },
        Array {
            name: "types".into(),
            ncomp: 1,
            data: Data::U8(types),
        },
    ];
    if any_poly {
        cell_arrays.push(Array {
            name: "faces".into(),
            ncomp: 1,
            data: Data::Ids {
                parts: ids(|p| &p.face_stream),
                wide: wide_faces,
            },
        });
        cell_arrays.push(Array {
            name: "faceoffsets".into(),
            ncomp: 1,
            data: Data::Ends {
                parts: ends(|p| &p.face_offsets, |b| b.1),
                wide: wide_faces,
            },
        });
    }
    let data_arrays: Vec<Array> = cell_data
        .iter()
        .map(|a| match &a.values {
            CellValues::F64(v) => Array {
                name: a.name.clone(),
                ncomp: 1,
                data: Data::F64(v),
            },
            CellValues::I32(v) => Array {
                name: a.name.clone(),
                ncomp: 1,
                data: Data::I32(v),
            },
        })
        .collect();

    let t_cells = t0.elapsed().as_secs_f64();
    let file = std::fs::File::create(path).map_err(|e| IoError::io(path, e))?;
    // A small buffer: the XML and the length headers gather in it, while
    // the data pieces (most of the bytes, mostly larger than the buffer)
    // go to the file as they are instead of being copied into it first.
    let mut w = std::io::BufWriter::with_capacity(WRITE_BUFFER, file);
    let mut body = || -> std::io::Result<()> {
        w.write_all(b"<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n")?;
        writeln!(
            w,
            "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            mesh.points.len(),
            mesh.n_cells
        )?;
        let mut appended = 0usize;
        w.write_all(b"      <Points>\n")?;
        write_arrays(&mut w, &point_arrays, enc, &mut appended)?;
        w.write_all(b"      </Points>\n      <Cells>\n")?;
        write_arrays(&mut w, &cell_arrays, enc, &mut appended)?;
        w.write_all(b"      </Cells>\n      <CellData>\n")?;
        write_arrays(&mut w, &data_arrays, enc, &mut appended)?;
        w.write_all(b"      </CellData>\n    </Piece>\n  </UnstructuredGrid>\n")?;
        if enc == Encoding::Raw {
            w.write_all(b"  <AppendedData encoding=\"raw\">\n   _")?;
            for a in point_arrays.iter().chain(&cell_arrays).chain(&data_arrays) {
                w.write_all(&(a.data.n_bytes() as u64).to_le_bytes())?;
                a.data.write_le(&mut w)?;
            }
            w.write_all(b"\n  </AppendedData>\n")?;
        }
        w.write_all(b"</VTKFile>\n")?;
        w.flush()
    };
    body().map_err(|e| IoError::io(path, e))?;
    let fig = WriteFigures {
        bytes: std::fs::metadata(path)
            .map_err(|e| IoError::io(path, e))?
            .len(),
        seconds: t0.elapsed().as_secs_f64(),
    };
    tracing::debug!(
        ?enc,
        bytes = fig.bytes,
        faces_secs = t_faces,
        cells_secs = t_cells,
        secs = fig.seconds,
        mb_per_s = fig.mb_per_s(),
        "write_vtu"
    );
    Ok(fig)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pieces and windows join into the stream one encoder gives, for
    /// data lengths round every boundary (empty, one byte, a piece, a
    /// window, and one past each).
    #[test]
    fn parallel_base64_is_one_stream() {
        let mut lens = vec![0, 1, 2, 3, 4, 5, 100];
        for b in [B64_PIECE, B64_WINDOW, B64_WINDOW + B64_PIECE] {
            lens.extend([b - 2, b - 1, b, b + 1, b + 2]);
        }
        for n in lens {
            let data: Vec<u8> = (0..n).map(|i| (i * 7 + i / 251) as u8).collect();
            let header = (n as u64).to_le_bytes();
            let mut ours = Vec::new();
            write_base64(&mut ours, header, &data).unwrap();
            let mut one = Vec::new();
            {
                let mut enc = base64::write::EncoderWriter::new(
                    &mut one,
                    &base64::engine::general_purpose::STANDARD,
                );
                enc.write_all(&header).unwrap();
                enc.write_all(&data).unwrap();
                enc.finish().unwrap();
            }
            assert!(ours == one, "{n} bytes: the streams differ");
        }
    }

    /// Two cells apart: a unit cube (a VTK hexahedron) and a cube beside
    /// it with one face split in two triangles (a polyhedron).
    fn hex_and_polyhedron() -> PolyMesh {
        let cube = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut mesh = PolyMesh::default();
        for (c, dx) in [(0u32, 0.0), (1, 2.0)] {
            for i in 0..8u32 {
                let b = |k: u32| f64::from((i >> k) & 1);
                mesh.points
                    .push(crate::geom::DVec3::new(b(0) + dx, b(1), b(2)));
            }
            let mut faces: Vec<Vec<u32>> = cube.iter().map(|f| f.to_vec()).collect();
            if c == 1 {
                faces[0] = vec![0, 2, 3];
                faces.push(vec![0, 3, 1]);
            }
            for f in faces {
                mesh.face_verts.extend(f.iter().map(|&v| v + 8 * c));
                mesh.face_offsets.push(mesh.face_verts.len() as u32);
                mesh.owner.push(c);
            }
        }
        mesh.face_offsets.insert(0, 0);
        mesh.n_cells = 2;
        mesh
    }

    /// Each `<DataArray>` of a base64 file: its type, name and values
    /// (integers widened to i64).
    fn int_arrays(xml: &str) -> Vec<(String, String, Vec<i64>)> {
        use base64::Engine as _;
        let mut out = vec![];
        for tag in xml.split("<DataArray ").skip(1) {
            let attr = |k: &str| {
                let at = tag.find(&format!("{k}=\"")).unwrap() + k.len() + 2;
                tag[at..at + tag[at..].find('"').unwrap()].to_string()
            };
            let (ty, name) = (attr("type"), attr("Name"));
            let body = &tag[tag.find('>').unwrap() + 1..tag.find("</DataArray>").unwrap()];
            let raw = base64::engine::general_purpose::STANDARD
                .decode(body.trim())
                .unwrap();
            let data = &raw[8..];
            let values = match ty.as_str() {
                "Int32" => data
                    .chunks_exact(4)
                    .map(|c| i64::from(i32::from_le_bytes(c.try_into().unwrap())))
                    .collect(),
                "Int64" => data
                    .chunks_exact(8)
                    .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
                    .collect(),
                "UInt8" => data.iter().map(|&b| i64::from(b)).collect(),
                _ => vec![],
            };
            out.push((ty, name, values));
        }
        out
    }

    /// The cell streams written `Int64` (as past `i32::MAX`) hold the
    /// values of the `Int32` ones, each pair of streams of one type.
    #[test]
    fn wide_cell_streams_hold_the_narrow_values() {
        let mesh = hex_and_polyhedron();
        let dir = tempfile::tempdir().unwrap();
        let read = |narrow_max: u64| {
            let path = dir.path().join(format!("m{narrow_max}.vtu"));
            write_vtu_narrow_to(&path, &mesh, &[], Encoding::Base64, narrow_max).unwrap();
            int_arrays(&std::fs::read_to_string(&path).unwrap())
        };
        let (narrow, wide) = (read(i32::MAX as u64), read(0));
        let cells = ["connectivity", "offsets", "faces", "faceoffsets"];
        for (n, w) in narrow.iter().zip(&wide) {
            assert_eq!(n.1, w.1);
            assert_eq!(n.2, w.2, "{}", n.1);
            if cells.contains(&n.1.as_str()) {
                assert_eq!((n.0.as_str(), w.0.as_str()), ("Int32", "Int64"), "{}", n.1);
            }
        }
        let values = |name: &str| &narrow.iter().find(|a| a.1 == name).unwrap().2;
        assert_eq!(values("types"), &vec![12, 42]);
        assert_eq!(values("offsets"), &vec![8, 16]);
        assert_eq!(values("faceoffsets"), &vec![-1, 1 + 5 * 5 + 2 * 4]);
    }
}

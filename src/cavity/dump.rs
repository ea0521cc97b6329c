//! A tiny ASCII legacy-VTK writer for debugging a cavity: the offending
//! triangles and their neighbours, viewable in ParaView.

use std::io::Write;
use std::path::Path;

use glam::DVec3;
use rustc_hash::FxHashMap;

/// Writes `tris` (ids into `points`) as a legacy-VTK POLYDATA file at `path`,
/// with one integer cell field `flag` per triangle (e.g. 1 = offending,
/// 0 = neighbour). Only the points the triangles use are written.
pub fn write_vtk(
    path: &Path,
    points: &[DVec3],
    tris: &[[u32; 3]],
    flag: &[i32],
) -> std::io::Result<()> {
    let mut local: FxHashMap<u32, u32> = FxHashMap::default();
    let mut used = Vec::new();
    for t in tris {
        for &v in t {
            local.entry(v).or_insert_with(|| {
                used.push(v);
                (used.len() - 1) as u32
            });
        }
    }
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "hexdom cavity debug dump")?;
    writeln!(w, "ASCII")?;
    writeln!(w, "DATASET POLYDATA")?;
    writeln!(w, "POINTS {} double", used.len())?;
    for &v in &used {
        let p = points[v as usize];
        writeln!(w, "{:.17e} {:.17e} {:.17e}", p.x, p.y, p.z)?;
    }
    writeln!(w, "POLYGONS {} {}", tris.len(), 4 * tris.len())?;
    for t in tris {
        writeln!(w, "3 {} {} {}", local[&t[0]], local[&t[1]], local[&t[2]])?;
    }
    writeln!(w, "CELL_DATA {}", tris.len())?;
    writeln!(w, "SCALARS flag int 1")?;
    writeln!(w, "LOOKUP_TABLE default")?;
    for i in 0..tris.len() {
        writeln!(w, "{}", flag.get(i).copied().unwrap_or(0))?;
    }
    // Global point ids let the dump be matched back to the input.
    writeln!(w, "POINT_DATA {}", used.len())?;
    writeln!(w, "SCALARS point_id int 1")?;
    writeln!(w, "LOOKUP_TABLE default")?;
    for &v in &used {
        writeln!(w, "{v}")?;
    }
    w.flush()
}

/// The offending triangles plus every triangle sharing a vertex with one of
/// them, with flags 1 (offending) and 0 (neighbour), in input order.
pub fn with_neighbours(tris: &[[u32; 3]], offending: &[u32]) -> (Vec<[u32; 3]>, Vec<i32>) {
    let mut bad = vec![false; tris.len()];
    let mut near: rustc_hash::FxHashSet<u32> = Default::default();
    for &t in offending {
        bad[t as usize] = true;
        near.extend(tris[t as usize]);
    }
    let mut out = Vec::new();
    let mut flag = Vec::new();
    for (i, t) in tris.iter().enumerate() {
        if bad[i] || t.iter().any(|v| near.contains(v)) {
            out.push(*t);
            flag.push(bad[i] as i32);
        }
    }
    (out, flag)
}

//! Debug writers for the tetra stage: a stuck front as legacy VTK, to look
//! at in ParaView without the VTU writer, and the fill problem itself
//! written for replay (`HEXDOM_TETRA_DUMP`).

use glam::DVec3;
use std::io::Write;
use std::path::Path;

/// Write triangles (given by their corners) as a legacy-VTK polydata file.
pub fn write_vtk_triangles(path: &Path, tris: &[[DVec3; 3]]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        w,
        "# vtk DataFile Version 3.0\nhexdom tetra front\nASCII\nDATASET POLYDATA"
    )?;
    writeln!(w, "POINTS {} double", 3 * tris.len())?;
    for t in tris {
        for p in t {
            writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
        }
    }
    writeln!(w, "POLYGONS {} {}", tris.len(), 4 * tris.len())?;
    for i in 0..tris.len() {
        writeln!(w, "3 {} {} {}", 3 * i, 3 * i + 1, 3 * i + 2)?;
    }
    w.flush()
}

/// Write a cavity (only the points its triangles use, renumbered), with the
/// size field sampled at those points and the outer cell centres of its
/// triangles (empty or one per triangle), as a little-endian binary file
/// that [`read_cavity`] loads: a fill problem from the pipeline, replayable
/// in a test or the benchmark without the stages before it.
pub fn write_cavity(
    path: &Path,
    points: &[DVec3],
    boundary: &[[u32; 3]],
    outer_centres: &[DVec3],
    size: &dyn Fn(DVec3) -> f64,
) -> std::io::Result<()> {
    let mut remap = vec![u32::MAX; points.len()];
    let mut used = Vec::new();
    for t in boundary {
        for &p in t {
            if remap[p as usize] == u32::MAX {
                remap[p as usize] = used.len() as u32;
                used.push(points[p as usize]);
            }
        }
    }
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    w.write_all(&(used.len() as u64).to_le_bytes())?;
    for p in &used {
        for x in [p.x, p.y, p.z, size(*p)] {
            w.write_all(&x.to_le_bytes())?;
        }
    }
    w.write_all(&(boundary.len() as u64).to_le_bytes())?;
    for t in boundary {
        for &p in t {
            w.write_all(&remap[p as usize].to_le_bytes())?;
        }
    }
    // Appended section (older dumps end before it): the outer centres.
    w.write_all(&(outer_centres.len() as u64).to_le_bytes())?;
    for c in outer_centres {
        for x in [c.x, c.y, c.z] {
            w.write_all(&x.to_le_bytes())?;
        }
    }
    w.flush()
}

/// A cavity read back by [`read_cavity`]: points, the size at each point,
/// the boundary triangles, and the outer cell centres (empty or one per
/// triangle, NaN where no cell).
pub struct CavityDump {
    pub points: Vec<DVec3>,
    pub sizes: Vec<f64>,
    pub boundary: Vec<[u32; 3]>,
    pub outer_centres: Vec<DVec3>,
}

/// Read a cavity written by [`write_cavity`]; fails on a short or
/// malformed file.
pub fn read_cavity(path: &Path) -> std::io::Result<CavityDump> {
    let bytes = std::fs::read(path)?;
    let bad = || std::io::Error::new(std::io::ErrorKind::InvalidData, "truncated cavity dump");
    let mut rest: &[u8] = &bytes;
    let mut take = |n: usize| -> std::io::Result<&[u8]> {
        if rest.len() < n {
            return Err(bad());
        }
        let (s, r) = rest.split_at(n);
        rest = r;
        Ok(s)
    };
    let np = u64::from_le_bytes(take(8)?.try_into().unwrap()) as usize;
    let mut points = Vec::with_capacity(np.min(1 << 24));
    let mut sizes = Vec::with_capacity(np.min(1 << 24));
    for _ in 0..np {
        let mut v = [0.0; 4];
        for x in v.iter_mut() {
            *x = f64::from_le_bytes(take(8)?.try_into().unwrap());
        }
        points.push(DVec3::new(v[0], v[1], v[2]));
        sizes.push(v[3]);
    }
    let nt = u64::from_le_bytes(take(8)?.try_into().unwrap()) as usize;
    let mut boundary = Vec::with_capacity(nt.min(1 << 24));
    for _ in 0..nt {
        let mut t = [0u32; 3];
        for x in t.iter_mut() {
            *x = u32::from_le_bytes(take(4)?.try_into().unwrap());
            if *x as usize >= np {
                return Err(bad());
            }
        }
        boundary.push(t);
    }
    let mut outer_centres = Vec::new();
    // Older dumps end here; a newer one has the outer-centre count next.
    if let Ok(n) = take(8) {
        let n = u64::from_le_bytes(n.try_into().unwrap()) as usize;
        if n != 0 && n != nt {
            return Err(bad());
        }
        for _ in 0..n {
            let mut v = [0.0; 3];
            for x in v.iter_mut() {
                *x = f64::from_le_bytes(take(8)?.try_into().unwrap());
            }
            outer_centres.push(DVec3::from_array(v));
        }
    }
    Ok(CavityDump {
        points,
        sizes,
        boundary,
        outer_centres,
    })
}

//! Tiny debug writers for the tetra stage (legacy VTK, OBJ), so a stuck
//! front or a fill can be looked at in ParaView without the VTU writer.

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

/// Write triangles as a Wavefront OBJ file.
pub fn write_obj_triangles(path: &Path, tris: &[[DVec3; 3]]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    for t in tris {
        for p in t {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
        }
    }
    for i in 0..tris.len() {
        writeln!(w, "f {} {} {}", 3 * i + 1, 3 * i + 2, 3 * i + 3)?;
    }
    w.flush()
}

/// Write tetrahedra as a legacy-VTK unstructured grid (cell type 10).
pub fn write_vtk_tets(path: &Path, points: &[DVec3], tets: &[[u32; 4]]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        w,
        "# vtk DataFile Version 3.0\nhexdom tetra fill\nASCII\nDATASET UNSTRUCTURED_GRID"
    )?;
    writeln!(w, "POINTS {} double", points.len())?;
    for p in points {
        writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
    }
    writeln!(w, "CELLS {} {}", tets.len(), 5 * tets.len())?;
    for t in tets {
        writeln!(w, "4 {} {} {} {}", t[0], t[1], t[2], t[3])?;
    }
    writeln!(w, "CELL_TYPES {}", tets.len())?;
    for _ in tets {
        writeln!(w, "10")?;
    }
    w.flush()
}

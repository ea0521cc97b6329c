//! VTU output read back: VTK cells have the orientation OpenFOAM's own
//! foamToVTK gives them (hex, pyramid and tet bases facing their apex or
//! top, the wedge base facing away), polyhedra have closed outward face
//! streams, and the cell types follow the shapes.

mod mesh_support;

use base64::Engine as _;
use glam::DVec3;
use hexdom::io::vtu::{standard_cell_arrays, write_vtu, Encoding};
use hexdom::mesh::quality::QualityReport;
use hexdom::mesh::zip::zip_soup;
use hexdom::mesh::{build_polymesh, CellSoup, PatchSpec};
use mesh_support::*;

/// Decodes the base64 `<DataArray Name="name">` (after its 8-byte header).
fn array(xml: &str, name: &str) -> Vec<u8> {
    let tag = format!("Name=\"{name}\"");
    let at = xml.find(&tag).unwrap_or_else(|| panic!("no array {name}"));
    let body = &xml[at..];
    let start = body.find('>').unwrap() + 1;
    let end = body.find("</DataArray>").unwrap();
    let raw = base64::engine::general_purpose::STANDARD
        .decode(body[start..end].trim())
        .unwrap();
    let n = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(raw.len(), 8 + n, "{name}: header length");
    raw[8..].to_vec()
}

/// The declared `type` of the `<DataArray Name="name">`.
fn array_type(xml: &str, name: &str) -> String {
    let at = xml.find(&format!("Name=\"{name}\"")).unwrap();
    let tag = &xml[xml[..at].rfind("<DataArray").unwrap()..at];
    let ty = &tag[tag.find("type=\"").unwrap() + 6..];
    ty[..ty.find('"').unwrap()].to_string()
}

/// The integer `<DataArray Name="name">` as its declared type says,
/// widened to i64.
fn ints(xml: &str, name: &str) -> Vec<i64> {
    let b = array(xml, name);
    match array_type(xml, name).as_str() {
        "Int32" => b
            .chunks_exact(4)
            .map(|c| i64::from(i32::from_le_bytes(c.try_into().unwrap())))
            .collect(),
        "Int64" => b
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect(),
        t => panic!("{name}: {t} is no integer type of a cell stream"),
    }
}

fn check(name: &str, mut soup: CellSoup, patches: &[PatchSpec]) {
    zip_soup(&mut soup);
    let mesh = build_polymesh(&soup, patches, &[]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.vtu");
    write_vtu(
        &path,
        &mesh,
        &standard_cell_arrays(&mesh, &hexdom::mesh::quality::QualityReport::new(&mesh)),
        Encoding::Base64,
    )
    .unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();
    let pts: Vec<DVec3> = array(&xml, "Points")
        .chunks_exact(24)
        .map(|c| {
            let f = |i: usize| f64::from_le_bytes(c[8 * i..8 * i + 8].try_into().unwrap());
            DVec3::new(f(0), f(1), f(2))
        })
        .collect();
    assert_eq!(pts, mesh.points);
    // VTK's reader takes the offsets only of the connectivity's type; a
    // mesh this small is written Int32 (half of Int64's bytes).
    assert_eq!(array_type(&xml, "connectivity"), "Int32", "{name}");
    assert_eq!(array_type(&xml, "offsets"), "Int32", "{name}");
    assert_eq!(array_type(&xml, "types"), "UInt8", "{name}");
    let conn = ints(&xml, "connectivity");
    let offs = ints(&xml, "offsets");
    let types = array(&xml, "types");
    assert_eq!((offs.len(), types.len()), (mesh.n_cells, mesh.n_cells));
    let (faces, face_offs) = if xml.contains("Name=\"faces\"") {
        assert_eq!(array_type(&xml, "faces"), "Int32", "{name}");
        assert_eq!(array_type(&xml, "faceoffsets"), "Int32", "{name}");
        (ints(&xml, "faces"), ints(&xml, "faceoffsets"))
    } else {
        (Vec::new(), vec![-1; mesh.n_cells])
    };
    let report = QualityReport::new(&mesh);
    let s = report.shapes;
    let count = |t: u8| types.iter().filter(|&&x| x == t).count();
    assert_eq!(count(12), s.hex, "{name}");
    assert_eq!(count(13), s.prism, "{name}");
    assert_eq!(count(14), s.pyramid, "{name}");
    assert_eq!(count(10), s.tet, "{name}");
    assert_eq!(count(42), s.polyhedron + s.wedge + s.tet_wedge, "{name}");
    let triple = |a: DVec3, b: DVec3, c: DVec3, d: DVec3| (b - a).cross(c - a).dot(d - a);
    let mut prev_face_end = 0usize;
    for c in 0..mesh.n_cells {
        let start = if c == 0 { 0 } else { offs[c - 1] as usize };
        let v: Vec<DVec3> = conn[start..offs[c] as usize]
            .iter()
            .map(|&i| pts[i as usize])
            .collect();
        match types[c] {
            12 => assert!(triple(v[0], v[1], v[3], v[4]) > 0.0, "{name}: hex {c}"),
            // VTK's parametric wedge: 0-1-2 turns toward 3-4-5 (its
            // volume filter gives the other turn a negative volume).
            13 => assert!(triple(v[0], v[1], v[2], v[3]) > 0.0, "{name}: wedge {c}"),
            14 => assert!(triple(v[0], v[1], v[3], v[4]) > 0.0, "{name}: pyramid {c}"),
            10 => assert!(triple(v[0], v[1], v[2], v[3]) > 0.0, "{name}: tet {c}"),
            42 => {
                // Face stream: closed edge-wise, outward (positive volume).
                let end = face_offs[c] as usize;
                let stream = &faces[prev_face_end..end];
                prev_face_end = end;
                let nf = stream[0] as usize;
                let mut k = 1;
                let mut edges = Vec::new();
                let mut vol = 0.0;
                for _ in 0..nf {
                    let n = stream[k] as usize;
                    let f = &stream[k + 1..k + 1 + n];
                    for i in 0..n {
                        edges.push((f[i], f[(i + 1) % n]));
                    }
                    for i in 1..n - 1 {
                        let p = |j: usize| pts[f[j] as usize];
                        vol += p(0).dot(p(i).cross(p(i + 1))) / 6.0;
                    }
                    k += 1 + n;
                }
                assert_eq!(k, stream.len());
                for &(a, b) in &edges {
                    assert_eq!(
                        edges.iter().filter(|&&e| e == (b, a)).count(),
                        1,
                        "{name}: polyhedron {c} open"
                    );
                }
                assert!(vol > 0.0, "{name}: polyhedron {c} inward");
            }
            t => panic!("{name}: unexpected VTK type {t}"),
        }
        if types[c] != 42 {
            assert_eq!(face_offs[c], -1);
        }
    }
}

#[test]
fn vtu_cells_match_vtk_conventions() {
    check("block", block_2x2x2(), &box_patch_specs());
    check("hanging", hanging(), &box_patch_specs());
    check("prisms", prism_stack(), &wall_top_sides_specs());
    check("pyramid", pyramid_with_tets(), &wall_top_sides_specs());
    check("splitface", hex_split_face_tets(), &wall_top_sides_specs());
}

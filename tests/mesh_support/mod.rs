//! Hand-built cell soups for the mesh tests, and running OpenFOAM's
//! `checkMesh` on a written case.
#![allow(dead_code)]

use glam::DVec3;
use hexdom::mesh::{CellSoup, PatchKind, PatchSpec, NO_PATCH};
use rustc_hash::FxHashMap;
use std::path::Path;
use std::process::Command;

/// Points on a lattice of spacing `h`, deduplicated by integer coordinates.
pub struct Lattice {
    pub h: f64,
    ids: FxHashMap<[i64; 3], u32>,
}

impl Lattice {
    pub fn new(h: f64) -> Self {
        Lattice {
            h,
            ids: FxHashMap::default(),
        }
    }
    pub fn point(&mut self, soup: &mut CellSoup, c: [i64; 3]) -> u32 {
        let h = self.h;
        *self.ids.entry(c).or_insert_with(|| {
            soup.add_point(DVec3::new(
                c[0] as f64 * h,
                c[1] as f64 * h,
                c[2] as f64 * h,
            ))
        })
    }
}

/// The six sides of an axis-aligned box cell, as (axis, high side).
const SIDES: [(usize, bool); 6] = [
    (0, false),
    (0, true),
    (1, false),
    (1, true),
    (2, false),
    (2, true),
];

/// Adds an axis-aligned box cell `lo..hi` (lattice coordinates) whose sides
/// listed in `split` are divided 2x2 (they face four smaller cells).
/// Boundary patches: the side's plane decides via `patch_of`.
pub fn add_box(
    soup: &mut CellSoup,
    lat: &mut Lattice,
    lo: [i64; 3],
    hi: [i64; 3],
    split: &[(usize, bool)],
    patch_of: &dyn Fn(usize, bool, i64) -> u32,
    zone: u32,
) {
    let mut faces: Vec<(Vec<u32>, u32)> = Vec::new();
    for &(axis, high) in &SIDES {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let w = if high { hi[axis] } else { lo[axis] };
        let patch = patch_of(axis, high, w);
        let mut quad = |a: [i64; 2], b: [i64; 2]| {
            // Corners in (u, v); counter-clockwise in (u, v) gives normal +axis.
            let mk = |pu: i64, pv: i64| {
                let mut c = [0i64; 3];
                c[axis] = w;
                c[u] = pu;
                c[v] = pv;
                c
            };
            let mut q = vec![
                mk(a[0], a[1]),
                mk(b[0], a[1]),
                mk(b[0], b[1]),
                mk(a[0], b[1]),
            ];
            if !high {
                q.reverse();
            }
            let ids: Vec<u32> = q.into_iter().map(|c| lat.point(soup, c)).collect();
            faces.push((ids, patch));
        };
        if split.contains(&(axis, high)) {
            let mu = (lo[u] + hi[u]) / 2;
            let mv = (lo[v] + hi[v]) / 2;
            for (a0, b0) in [(lo[u], mu), (mu, hi[u])] {
                for (a1, b1) in [(lo[v], mv), (mv, hi[v])] {
                    quad([a0, a1], [b0, b1]);
                }
            }
        } else {
            quad([lo[u], lo[v]], [hi[u], hi[v]]);
        }
    }
    soup.add_cell(faces.iter().map(|(v, p)| (v.as_slice(), *p)), zone);
}

/// Patch labels of a box domain `lo..hi`: 0 inlet (x low), 1 outlet (x
/// high), 2 walls; interior faces NO_PATCH.
pub fn box_patches(lo: [i64; 3], hi: [i64; 3]) -> impl Fn(usize, bool, i64) -> u32 {
    move |axis, high, w| {
        let on = if high { w == hi[axis] } else { w == lo[axis] };
        match (on, axis, high) {
            (false, _, _) => NO_PATCH,
            (true, 0, false) => 0,
            (true, 0, true) => 1,
            _ => 2,
        }
    }
}

pub fn box_patch_specs() -> Vec<PatchSpec> {
    vec![
        PatchSpec::new("inlet", PatchKind::Patch),
        PatchSpec::new("outlet", PatchKind::Patch),
        PatchSpec::new("walls", PatchKind::Wall),
    ]
}

/// A 2x2x2 block of unit hexes.
pub fn block_2x2x2() -> CellSoup {
    let mut soup = CellSoup::new();
    let mut lat = Lattice::new(1.0);
    let pf = box_patches([0; 3], [2; 3]);
    for k in 0..2 {
        for j in 0..2 {
            for i in 0..2 {
                add_box(
                    &mut soup,
                    &mut lat,
                    [i, j, k],
                    [i + 1, j + 1, k + 1],
                    &[],
                    &pf,
                    0,
                );
            }
        }
    }
    soup
}

/// Big cells of size 1 beside half-size ones (lattice spacing 0.5):
/// B1 = [0,1]^3 faces the 2x2x2 small block [1,2]x[0,1]x[0,1] on x = 1;
/// B2 = [0,1]x[0,1]x[1,2] sits on B1 and touches the small block only along
/// an edge (hanging nodes on its edges); B3 = [1,2]x[0,1]x[1,2] covers the
/// small block (split bottom). Domain [0,2]x[0,1]x[0,2], volume 4.
/// Not zipped: run `zip_soup` before building.
pub fn hanging() -> CellSoup {
    let mut soup = CellSoup::new();
    let mut lat = Lattice::new(0.5);
    let pf = box_patches([0, 0, 0], [4, 2, 4]);
    add_box(
        &mut soup,
        &mut lat,
        [0, 0, 0],
        [2, 2, 2],
        &[(0, true)],
        &pf,
        0,
    );
    add_box(&mut soup, &mut lat, [0, 0, 2], [2, 2, 4], &[], &pf, 0);
    add_box(
        &mut soup,
        &mut lat,
        [2, 0, 2],
        [4, 2, 4],
        &[(2, false)],
        &pf,
        0,
    );
    for k in 0..2 {
        for j in 0..2 {
            for i in 2..4 {
                add_box(
                    &mut soup,
                    &mut lat,
                    [i, j, k],
                    [i + 1, j + 1, k + 1],
                    &[],
                    &pf,
                    0,
                );
            }
        }
    }
    soup
}

/// Three prisms stacked on the triangle (0,0) (1,0) (0,1), layers 0.5 high.
/// Patches: 0 bottom (wall), 1 top (patch), 2 sides (wall). Volume 0.75.
pub fn prism_stack() -> CellSoup {
    let mut soup = CellSoup::new();
    let mut ids = Vec::new();
    for k in 0..4 {
        let z = 0.5 * k as f64;
        ids.push([
            soup.add_point(DVec3::new(0.0, 0.0, z)),
            soup.add_point(DVec3::new(1.0, 0.0, z)),
            soup.add_point(DVec3::new(0.0, 1.0, z)),
        ]);
    }
    for k in 0..3 {
        let (b, t) = (ids[k], ids[k + 1]);
        let bottom = if k == 0 { 0 } else { NO_PATCH };
        let top = if k == 2 { 1 } else { NO_PATCH };
        let faces: Vec<(Vec<u32>, u32)> = vec![
            (vec![b[0], b[2], b[1]], bottom),
            (vec![t[0], t[1], t[2]], top),
            (vec![b[0], b[1], t[1], t[0]], 2),
            (vec![b[1], b[2], t[2], t[1]], 2),
            (vec![b[2], b[0], t[0], t[2]], 2),
        ];
        soup.add_cell(faces.iter().map(|(v, p)| (v.as_slice(), *p)), 0);
    }
    soup
}

pub fn wall_top_sides_specs() -> Vec<PatchSpec> {
    vec![
        PatchSpec::new("bottom", PatchKind::Wall),
        PatchSpec::new("top", PatchKind::Patch),
        PatchSpec::new("sides", PatchKind::Wall),
    ]
}

/// Outward faces of the unit hex with corners `c` (vertex i at offsets
/// (i&1, (i>>1)&1, i>>2)), in the order -x +x -y +y -z +z.
pub fn hex_faces(c: &[u32; 8]) -> [[u32; 4]; 6] {
    [
        [c[0], c[4], c[6], c[2]],
        [c[1], c[3], c[7], c[5]],
        [c[0], c[1], c[5], c[4]],
        [c[2], c[6], c[7], c[3]],
        [c[0], c[2], c[3], c[1]],
        [c[4], c[5], c[7], c[6]],
    ]
}

fn unit_hex_points(soup: &mut CellSoup) -> [u32; 8] {
    let mut c = [0u32; 8];
    for (i, id) in c.iter_mut().enumerate() {
        *id = soup.add_point(DVec3::new(
            (i & 1) as f64,
            ((i >> 1) & 1) as f64,
            (i >> 2) as f64,
        ));
    }
    c
}

/// Adds a tet from an outward-facing base triangle and an apex; the base
/// gets patch `base_patch`, the other faces `side_patch`.
fn add_tet(soup: &mut CellSoup, base: [u32; 3], apex: u32, base_patch: u32, side: [u32; 3]) {
    let [a, b, c] = base;
    let faces: Vec<(Vec<u32>, u32)> = vec![
        (vec![a, b, c], base_patch),
        (vec![a, apex, b], side[0]),
        (vec![b, apex, c], side[1]),
        (vec![c, apex, a], side[2]),
    ];
    soup.add_cell(faces.iter().map(|(v, p)| (v.as_slice(), *p)), 0);
}

/// The unit hex with a pyramid (apex (0.5, 0.5, 1.5)) on its top face and
/// a tet on each of the pyramid's four triangles. Patches: 0 bottom
/// (z = 0), 1 top (the tets' outer faces), 2 sides (the hex's sides).
/// Volume 1 + 1/6 + 4 * tet volumes (checked by the test).
pub fn pyramid_with_tets() -> CellSoup {
    let mut soup = CellSoup::new();
    let c = unit_hex_points(&mut soup);
    let apex = soup.add_point(DVec3::new(0.5, 0.5, 1.5));
    let hf = hex_faces(&c);
    let hex: Vec<(&[u32], u32)> = vec![
        (&hf[0], 2),
        (&hf[1], 2),
        (&hf[2], 2),
        (&hf[3], 2),
        (&hf[4], 0),
        (&hf[5], NO_PATCH),
    ];
    soup.add_cell(hex, 0);
    // Pyramid: base is the hex top reversed; triangles go round the top.
    let top = hf[5];
    let mut faces: Vec<(Vec<u32>, u32)> = vec![(top.iter().rev().copied().collect(), NO_PATCH)];
    for i in 0..4 {
        faces.push((vec![top[i], top[(i + 1) % 4], apex], NO_PATCH));
    }
    soup.add_cell(faces.iter().map(|(v, p)| (v.as_slice(), *p)), 0);
    // A tet on each pyramid triangle, its tip pushed outwards.
    let outward = [
        DVec3::new(0.5, -0.5, 1.3),
        DVec3::new(1.5, 0.5, 1.3),
        DVec3::new(0.5, 1.5, 1.3),
        DVec3::new(-0.5, 0.5, 1.3),
    ];
    // top = [c4, c5, c7, c6]: triangle i spans top[i], top[i+1]; sides
    // -y, +x, +y, -x in that order.
    for i in 0..4 {
        let tip = soup.add_point(outward[i]);
        // The tet's base is the pyramid triangle reversed (outward from the tet).
        add_tet(
            &mut soup,
            [top[(i + 1) % 4], top[i], apex],
            tip,
            NO_PATCH,
            [1, 1, 1],
        );
    }
    soup
}

/// The unit hex whose top face is split along a diagonal into two
/// triangles, each the base of a tet; the tets share apex (0.5, 0.5, 1.5)
/// and the face over the diagonal. Patches: 0 bottom, 1 top, 2 sides.
/// Volume 1 + 1/6.
pub fn hex_split_face_tets() -> CellSoup {
    let mut soup = CellSoup::new();
    let c = unit_hex_points(&mut soup);
    let apex = soup.add_point(DVec3::new(0.5, 0.5, 1.5));
    let hf = hex_faces(&c);
    let top = hf[5]; // [c4, c5, c7, c6]
    let t1 = [top[0], top[1], top[2]];
    let t2 = [top[0], top[2], top[3]];
    let hex: Vec<(&[u32], u32)> = vec![
        (&hf[0], 2),
        (&hf[1], 2),
        (&hf[2], 2),
        (&hf[3], 2),
        (&hf[4], 0),
        (&t1, NO_PATCH),
        (&t2, NO_PATCH),
    ];
    soup.add_cell(hex, 0);
    // Tet over t1: base reversed, sides: (c4,c5) outer, (c5,c7) outer,
    // (c7,c4) shared with the other tet.
    let faces1: Vec<(Vec<u32>, u32)> = vec![
        (vec![t1[2], t1[1], t1[0]], NO_PATCH),
        (vec![t1[0], t1[1], apex], 1),
        (vec![t1[1], t1[2], apex], 1),
        (vec![t1[2], t1[0], apex], NO_PATCH),
    ];
    soup.add_cell(faces1.iter().map(|(v, p)| (v.as_slice(), *p)), 0);
    let faces2: Vec<(Vec<u32>, u32)> = vec![
        (vec![t2[2], t2[1], t2[0]], NO_PATCH),
        (vec![t2[0], t2[1], apex], NO_PATCH),
        (vec![t2[1], t2[2], apex], 1),
        (vec![t2[2], t2[0], apex], 1),
    ];
    soup.add_cell(faces2.iter().map(|(v, p)| (v.as_slice(), *p)), 0);
    soup
}

/// Runs OpenFOAM's checkMesh on `case` (optionally one region) and returns
/// its standard output. Panics, failing the test, when checkMesh is not
/// installed: the end-to-end tests must not pass without it.
pub fn check_mesh(case: &Path, region: Option<&str>) -> String {
    let mut cmd = Command::new("checkMesh");
    cmd.arg("-case").arg(case);
    if let Some(r) = region {
        cmd.arg("-region").arg(r);
    }
    if std::env::var_os("WM_PROJECT_DIR").is_none() {
        cmd.env("WM_PROJECT_DIR", "/usr/share/openfoam");
    }
    let out = match cmd.output() {
        Ok(o) => o,
        Err(e) => panic!(
            "could not run OpenFOAM's checkMesh ({e}): install Debian's `openfoam` package \
             (apt-get install openfoam; CI installs it) — this test does not pass without it"
        ),
    };
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "checkMesh failed on {}:\n{stdout}\n{stderr}",
        case.display()
    );
    stdout
}

/// The figures of checkMesh's output that hexdom compares against.
#[derive(Debug, Default)]
pub struct CheckMeshFigures {
    pub counts: FxHashMap<String, usize>,
    pub max_non_ortho: Option<f64>,
    pub avg_non_ortho: Option<f64>,
    pub max_skewness: Option<f64>,
    pub mesh_ok: bool,
}

pub fn parse_check_mesh(out: &str) -> CheckMeshFigures {
    let mut f = CheckMeshFigures::default();
    for line in out.lines() {
        let t = line.trim().trim_start_matches('*');
        for key in [
            "hexahedra",
            "prisms",
            "wedges",
            "pyramids",
            "tet wedges",
            "tetrahedra",
            "polyhedra",
        ] {
            if let Some(rest) = t.strip_prefix(&format!("{key}:")) {
                if let Ok(n) = rest.trim().parse() {
                    f.counts.insert(key.to_string(), n);
                }
            }
        }
        if let Some(rest) = t.strip_prefix("Mesh non-orthogonality Max:") {
            let mut it = rest.split_whitespace();
            f.max_non_ortho = it.next().and_then(|x| x.parse().ok());
            f.avg_non_ortho = it.nth(1).and_then(|x| x.parse().ok());
        }
        if let Some(rest) = t.strip_prefix("Max skewness =") {
            f.max_skewness = rest
                .split(|c: char| c == ',' || c.is_whitespace())
                .find(|s| !s.is_empty())
                .and_then(|x| x.parse().ok());
        }
        if t == "Mesh OK." {
            f.mesh_ok = true;
        }
    }
    f
}

//! Shared helpers for the octree tests: a local icosphere, an exact
//! parity point-in-shell test, and mesh checks on a `CellSoup`.
#![allow(dead_code)]

use hexdom::geom::intersect::{segment_triangle, SegTri};
use hexdom::geom::DVec3;
use hexdom::mesh::cells::{CellSoup, NO_PATCH};
use hexdom::surface::Surface;
use rustc_hash::FxHashMap;

/// An icosphere of `radius` around `centre`, `level` subdivisions,
/// outward-oriented, one patch.
pub fn icosphere(centre: DVec3, radius: f64, level: u32) -> Surface {
    hexdom::surface::shapes::icosphere_levels(centre, radius, level, "wall")
}

/// Exact parity test: is `p` inside the closed surface `s`? Casts segments
/// to far points in several directions until one meets no triangle
/// degenerately, and counts proper crossings.
pub fn inside_parity(s: &Surface, p: DVec3) -> bool {
    let far = 1e3 * s.points.iter().map(|q| q.length()).fold(1.0, f64::max);
    let dirs = [
        DVec3::new(0.5773, 0.3511, 0.7371),
        DVec3::new(-0.2913, 0.8123, 0.5053),
        DVec3::new(0.6101, -0.6833, 0.4011),
        DVec3::new(-0.7211, -0.2417, -0.6493),
    ];
    'dir: for d in dirs {
        let q = p + far * d.normalize();
        let mut n = 0;
        for t in 0..s.triangles.len() {
            let [a, b, c] = s.corners(t);
            match segment_triangle(p, q, a, b, c) {
                SegTri::Disjoint => {}
                SegTri::Proper => n += 1,
                _ => continue 'dir,
            }
        }
        return n % 2 == 1;
    }
    panic!("no clean ray from {p}");
}

/// Volume of cell `c` of `soup` by the divergence theorem (faces
/// triangulated around their vertex centroid).
pub fn cell_volume(soup: &CellSoup, c: usize) -> f64 {
    let mut v = 0.0;
    for f in soup.cell_faces(c) {
        let vs = soup.face(f);
        let ctr = vs.iter().map(|&i| soup.points[i as usize]).sum::<DVec3>() / vs.len() as f64;
        for k in 0..vs.len() {
            let a = soup.points[vs[k] as usize];
            let b = soup.points[vs[(k + 1) % vs.len()] as usize];
            v += ctr.dot((a - ctr).cross(b - ctr)) / 6.0;
        }
    }
    v
}

/// Asserts every cell is closed: each directed edge of its faces is used
/// once and matched by the reverse edge in another of its faces.
pub fn assert_cells_closed(soup: &CellSoup) {
    for c in 0..soup.n_cells() {
        let mut count: FxHashMap<(u32, u32), i32> = FxHashMap::default();
        for f in soup.cell_faces(c) {
            let vs = soup.face(f);
            for k in 0..vs.len() {
                *count.entry((vs[k], vs[(k + 1) % vs.len()])).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &count {
            assert_eq!(n, 1, "cell {c}: edge {a}-{b} used {n} times");
            assert_eq!(
                count.get(&(b, a)),
                Some(&1),
                "cell {c}: edge {a}-{b} unmatched"
            );
        }
    }
}

fn canon(vs: &[u32]) -> Vec<u32> {
    let k = (0..vs.len()).min_by_key(|&k| vs[k]).unwrap();
    vs[k..].iter().chain(&vs[..k]).copied().collect()
}

/// Asserts every `NO_PATCH` face appears once and its reverse (same vertex
/// cycle, opposite direction) exactly once, from another cell.
pub fn assert_internal_faces_match(soup: &CellSoup) {
    let mut seen: FxHashMap<Vec<u32>, (usize, usize)> = FxHashMap::default();
    for c in 0..soup.n_cells() {
        for f in soup.cell_faces(c) {
            if soup.face_patch[f] == NO_PATCH {
                let e = seen.entry(canon(soup.face(f))).or_insert((0, c));
                e.0 += 1;
            }
        }
    }
    for (key, &(n, c)) in &seen {
        assert_eq!(n, 1, "face {key:?} of cell {c} appears {n} times");
        let mut rev = key.clone();
        rev.reverse();
        let (m, c2) = seen
            .get(&canon(&rev))
            .copied()
            .unwrap_or_else(|| panic!("face {key:?} of cell {c} has no partner"));
        assert_eq!(m, 1);
        assert_ne!(c, c2, "face {key:?} matched within one cell");
    }
}

/// Asserts the polygons form a closed 2-manifold: every directed edge is
/// used once and its reverse once, and the faces around every vertex form
/// a single fan.
pub fn assert_manifold(faces: &[Vec<u32>]) {
    let mut dir: FxHashMap<(u32, u32), usize> = FxHashMap::default();
    for (fi, vs) in faces.iter().enumerate() {
        for k in 0..vs.len() {
            let e = (vs[k], vs[(k + 1) % vs.len()]);
            assert!(
                dir.insert(e, fi).is_none(),
                "directed edge {e:?} used twice"
            );
        }
    }
    for &(a, b) in dir.keys() {
        assert!(dir.contains_key(&(b, a)), "edge {a}-{b} is a border edge");
    }
    let mut out_edge: FxHashMap<(u32, usize), u32> = FxHashMap::default();
    let mut faces_at: FxHashMap<u32, Vec<usize>> = FxHashMap::default();
    for (fi, vs) in faces.iter().enumerate() {
        for k in 0..vs.len() {
            out_edge.insert((vs[k], fi), vs[(k + 1) % vs.len()]);
            faces_at.entry(vs[k]).or_default().push(fi);
        }
    }
    for (&v, fs) in &faces_at {
        // Walk the fan: from a face, leave v along its outgoing edge (v, w)
        // and step to the face that runs (w, v).
        let start = fs[0];
        let mut f = start;
        let mut n = 0;
        loop {
            let w = out_edge[&(v, f)];
            f = dir[&(w, v)];
            n += 1;
            if f == start || n > fs.len() {
                break;
            }
        }
        assert_eq!(
            n,
            fs.len(),
            "vertex {v} is non-manifold ({} faces, fan of {n})",
            fs.len()
        );
    }
}

/// All boundary faces (patch != NO_PATCH) of the soup as polygons.
pub fn boundary_faces(soup: &CellSoup) -> Vec<Vec<u32>> {
    (0..soup.n_faces())
        .filter(|&f| soup.face_patch[f] != NO_PATCH)
        .map(|f| soup.face(f).to_vec())
        .collect()
}

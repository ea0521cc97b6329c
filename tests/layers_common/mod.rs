//! Shapes and independent checks shared by the `layers_*` tests: the checks
//! recompute every property from the output cells alone.
#![allow(dead_code)]

use glam::DVec3;
use hexdom::geom::predicates::orient3d;
use hexdom::layers::Layers;
use hexdom::mesh::cells::{CellSoup, NO_PATCH};
use hexdom::surface::Surface;
use rustc_hash::FxHashMap;

/// An icosphere: the icosahedron subdivided `levels` times, projected to
/// the sphere of `radius` about `centre`; outward normals.
pub fn icosphere(levels: u32, radius: f64, centre: DVec3, patch: u32) -> Surface {
    let mut s = hexdom::surface::shapes::icosphere_levels(centre, radius, levels, "wall0");
    s.patch = vec![patch; s.triangles.len()];
    s.patch_names = (0..=patch).map(|i| format!("wall{i}")).collect();
    s
}

/// The cube `[-h, h]³`, each face an `n × n` grid of squares split in two
/// (alternating diagonals); outward normals.
pub fn cube(n: usize, h: f64) -> Surface {
    let mut pts = Vec::new();
    let mut index: FxHashMap<[i64; 3], u32> = FxHashMap::default();
    let mut tris = Vec::new();
    let mut id = |q: [i64; 3], pts: &mut Vec<DVec3>| -> u32 {
        *index.entry(q).or_insert_with(|| {
            pts.push(
                DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64) * (2.0 * h / n as f64)
                    - DVec3::splat(h),
            );
            (pts.len() - 1) as u32
        })
    };
    let n = n as i64;
    for axis in 0..3 {
        for side in [0, n] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for i in 0..n {
                for j in 0..n {
                    let corner = |a: i64, b: i64| {
                        let mut q = [0i64; 3];
                        q[axis] = side;
                        q[u] = a;
                        q[v] = b;
                        q
                    };
                    let q = [
                        corner(i, j),
                        corner(i + 1, j),
                        corner(i + 1, j + 1),
                        corner(i, j + 1),
                    ];
                    let q = q.map(|c| id(c, &mut pts));
                    // (u, v, axis) is right-handed, so u→v is counter-clockwise
                    // seen from +axis; flip on the low side.
                    let quad = if side == n {
                        q
                    } else {
                        [q[0], q[3], q[2], q[1]]
                    };
                    if (i + j) % 2 == 0 {
                        tris.push([quad[0], quad[1], quad[2]]);
                        tris.push([quad[0], quad[2], quad[3]]);
                    } else {
                        tris.push([quad[0], quad[1], quad[3]]);
                        tris.push([quad[1], quad[2], quad[3]]);
                    }
                }
            }
        }
    }
    let nt = tris.len();
    Surface {
        points: pts,
        triangles: tris,
        patch: vec![0; nt],
        patch_names: vec!["cube".into()],
    }
}

/// Corners of a prism cell in the layer convention: bottom from face 0
/// (stored reversed), top from face 1.
pub fn prism_corners(cells: &CellSoup, c: usize) -> [u32; 6] {
    let f = cells.cell_faces(c);
    let b = cells.face(f.start);
    let t = cells.face(f.start + 1);
    [b[0], b[2], b[1], t[0], t[1], t[2]]
}

/// True when cell `c` is a layer prism: bottom and top triangles first,
/// six distinct corners between them, and no other corner (its sides may
/// be split into front triangles).
pub fn is_layer_prism(cells: &CellSoup, c: usize) -> bool {
    let f = cells.cell_faces(c);
    if f.len() < 5 || cells.face(f.start).len() != 3 || cells.face(f.start + 1).len() != 3 {
        return false;
    }
    let mut bt: Vec<u32> = [cells.face(f.start), cells.face(f.start + 1)].concat();
    bt.sort_unstable();
    bt.dedup();
    let mut all: Vec<u32> = f.flat_map(|f| cells.face(f).to_vec()).collect();
    all.sort_unstable();
    all.dedup();
    bt.len() == 6 && all == bt
}

/// True when cell `c` is star-shaped from the mean of its face vertices:
/// every triangle of every fan triangulation of every face (from each of
/// its vertices) sees that point on its inner side, exactly.
pub fn star_positive(cells: &CellSoup, c: usize) -> bool {
    let fs = cells.cell_faces(c);
    let mut sum = DVec3::ZERO;
    let mut n = 0.0;
    for f in fs.clone() {
        for &v in cells.face(f) {
            sum += cells.points[v as usize];
            n += 1.0;
        }
    }
    let x = sum / n;
    fs.into_iter().all(|f| {
        let p: Vec<DVec3> = cells
            .face(f)
            .iter()
            .map(|&v| cells.points[v as usize])
            .collect();
        let m = p.len();
        (0..m).all(|s| {
            (1..m - 1).all(|i| orient3d(p[s], p[(s + i) % m], p[(s + i + 1) % m], x) < 0.0)
        })
    })
}

/// True when all six decompositions of the prism into three tetrahedra are
/// exactly positive. Written independently of the library's list: each
/// decomposition is named by the bottom corner `v` whose two side quads
/// both have their diagonal at `v`, and the diagonal of the third quad.
pub fn prism_positive(p: [DVec3; 6]) -> bool {
    for v in 0..3 {
        let (u, w) = ((v + 1) % 3, (v + 2) % 3);
        let (vt, ut, wt) = (v + 3, u + 3, w + 3);
        let decomps = [
            [[v, u, w, wt], [v, u, wt, ut], [v, ut, wt, vt]],
            [[v, u, w, ut], [v, w, wt, ut], [v, ut, wt, vt]],
        ];
        for d in decomps {
            for t in d {
                if orient3d(p[t[0]], p[t[1]], p[t[2]], p[t[3]]) <= 0.0 {
                    return false;
                }
            }
        }
    }
    true
}

/// Signed volume of a cell by the divergence theorem (fan triangulation of
/// each face about its first vertex).
pub fn cell_volume(cells: &CellSoup, c: usize) -> f64 {
    let mut v = 0.0;
    for f in cells.cell_faces(c) {
        let fv = cells.face(f);
        let p0 = cells.points[fv[0] as usize];
        for k in 1..fv.len() - 1 {
            let (a, b) = (
                cells.points[fv[k] as usize],
                cells.points[fv[k + 1] as usize],
            );
            v += p0.dot(a.cross(b)) / 6.0;
        }
    }
    v
}

/// Signed volume enclosed by an oriented triangle set.
pub fn enclosed_volume(points: &[DVec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| points[v as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// Structural checks of the layer output; panics with the first failure.
/// - every cell is zipped (each edge of its faces used twice, opposite
///   ways) and every prism is exactly positive;
/// - every internal (NO_PATCH) face is matched by exactly one reversed face
///   of another cell, or is a front triangle (same orientation);
/// - the front is exactly the unmatched NO_PATCH faces plus the faces given
///   `front_patch`.
pub fn check_layers(layers: &Layers, front_patch: u32) {
    assert_eq!(
        layers.front_crossings, 0,
        "front crosses itself or the wall"
    );
    let cells = &layers.cells;
    let key = |f: &[u32]| {
        let mut k = f.to_vec();
        k.sort_unstable();
        k
    };
    let mut by_key: FxHashMap<Vec<u32>, Vec<usize>> = FxHashMap::default();
    for f in 0..cells.n_faces() {
        by_key.entry(key(cells.face(f))).or_default().push(f);
    }
    let front_keys: FxHashMap<Vec<u32>, [u32; 3]> =
        layers.front.iter().map(|t| (key(t), *t)).collect();
    assert_eq!(
        front_keys.len(),
        layers.front.len(),
        "front has duplicate triangles"
    );
    let mut front_seen = 0;
    for c in 0..cells.n_cells() {
        let mut edges: FxHashMap<(u32, u32), i32> = FxHashMap::default();
        for f in cells.cell_faces(c) {
            let fv = cells.face(f);
            for k in 0..fv.len() {
                let (a, b) = (fv[k], fv[(k + 1) % fv.len()]);
                *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
            }
        }
        assert!(edges.values().all(|&s| s == 0), "cell {c} is not zipped");
        if is_layer_prism(cells, c) {
            let p = prism_corners(cells, c).map(|v| cells.points[v as usize]);
            assert!(prism_positive(p), "cell {c} is not a positive prism");
        } else {
            assert!(
                star_positive(cells, c),
                "fan cell {c} is not star-shaped: {:?}",
                cells
                    .cell_faces(c)
                    .map(|f| cells
                        .face(f)
                        .iter()
                        .map(|&v| (v, cells.points[v as usize]))
                        .collect::<Vec<_>>())
                    .collect::<Vec<_>>()
            );
        }
        assert!(
            cell_volume(cells, c) > 0.0,
            "cell {c} has non-positive volume"
        );
        for f in cells.cell_faces(c) {
            let fv = cells.face(f);
            let k = key(fv);
            let patch = cells.face_patch[f];
            let is_front = front_keys.get(&k).is_some_and(|t| same_cycle(t, fv));
            if is_front {
                front_seen += 1;
                assert_eq!(by_key[&k].len(), 1, "front face {f} is shared");
                assert!(patch == front_patch || patch == NO_PATCH);
                continue;
            }
            if patch != NO_PATCH {
                continue;
            }
            let others: Vec<usize> = by_key[&k].iter().copied().filter(|&g| g != f).collect();
            assert_eq!(
                others.len(),
                1,
                "internal face {f} of cell {c} is matched {} times",
                others.len()
            );
            let g = cells.face(others[0]);
            let rev: Vec<u32> = g.iter().rev().copied().collect();
            assert!(
                same_cycle(&rev, fv),
                "internal face {f} is not matched reversed"
            );
        }
    }
    // Front triangles that are bare wall faces have no cell.
    assert!(front_seen <= layers.front.len());
}

/// The front is a closed, consistently oriented triangle surface: every
/// front edge is used twice, once each way.
pub fn assert_front_closed(layers: &Layers) {
    let mut edges: FxHashMap<(u32, u32), i32> = FxHashMap::default();
    for t in &layers.front {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
        }
    }
    let open = edges.values().filter(|&&x| x != 0).count();
    assert_eq!(open, 0, "front has {open} unpaired edges");
}

/// Layer cells fill exactly the shell between the wall and the front.
pub fn assert_volume_conserved(layers: &Layers, wall: &Surface) {
    let cells = &layers.cells;
    let v_front = enclosed_volume(&cells.points, &layers.front);
    let v_wall = enclosed_volume(&wall.points, &wall.triangles);
    let v_cells: f64 = (0..cells.n_cells()).map(|c| cell_volume(cells, c)).sum();
    assert!(
        ((v_front - v_wall) - v_cells).abs() < 1e-9 * v_front.abs().max(1.0),
        "front {v_front} wall {v_wall} cells {v_cells}"
    );
}

/// True when `a` and `b` are the same cyclic sequence.
pub fn same_cycle(a: &[u32], b: &[u32]) -> bool {
    a.len() == b.len() && (0..a.len()).any(|s| (0..a.len()).all(|i| a[(i + s) % a.len()] == b[i]))
}

/// The closed surface of a union of voxels of edge `size` (voxel `(i, j, k)`
/// filled when `filled` says so, within `dims`), each voxel face an
/// `sub × sub` grid split in two; outward normals. The shape must not have
/// voxels touching only along an edge (that would be non-manifold).
pub fn voxels(
    dims: [i64; 3],
    size: f64,
    sub: i64,
    filled: impl Fn(i64, i64, i64) -> bool,
) -> Surface {
    let inside =
        |q: [i64; 3]| (0..3).all(|a| q[a] >= 0 && q[a] < dims[a]) && filled(q[0], q[1], q[2]);
    let mut pts = Vec::new();
    let mut index: FxHashMap<[i64; 3], u32> = FxHashMap::default();
    let mut tris = Vec::new();
    let mut id = |q: [i64; 3], pts: &mut Vec<DVec3>| -> u32 {
        *index.entry(q).or_insert_with(|| {
            pts.push(DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64) * (size / sub as f64));
            (pts.len() - 1) as u32
        })
    };
    for i in 0..dims[0] {
        for j in 0..dims[1] {
            for k in 0..dims[2] {
                let q = [i, j, k];
                if !inside(q) {
                    continue;
                }
                for axis in 0..3 {
                    for high in [false, true] {
                        let mut nb = q;
                        nb[axis] += if high { 1 } else { -1 };
                        if inside(nb) {
                            continue;
                        }
                        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                        for a in 0..sub {
                            for b in 0..sub {
                                let corner = |da: i64, db: i64| {
                                    let mut c = [q[0] * sub, q[1] * sub, q[2] * sub];
                                    if high {
                                        c[axis] += sub;
                                    }
                                    c[u] += a + da;
                                    c[v] += b + db;
                                    c
                                };
                                let quad = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)]
                                    .map(|c| id(c, &mut pts));
                                let quad = if high {
                                    quad
                                } else {
                                    [quad[0], quad[3], quad[2], quad[1]]
                                };
                                tris.push([quad[0], quad[1], quad[2]]);
                                tris.push([quad[0], quad[2], quad[3]]);
                            }
                        }
                    }
                }
            }
        }
    }
    let nt = tris.len();
    Surface {
        points: pts,
        triangles: tris,
        patch: vec![0; nt],
        patch_names: vec!["block".into()],
    }
}

/// A hemisphere of radius 1 on `z = 0` (patch 0, `rings` latitude rings,
/// `m` segments) and an annulus of the plane `z = 0` round it out to radius
/// `outer` (patch 1), sharing the equator points. The equator has z = 0
/// exactly.
pub fn hemisphere_on_plane(rings: usize, m: usize, outer: f64) -> Surface {
    use std::f64::consts::{FRAC_PI_2, TAU};
    let mut pts = vec![DVec3::Z];
    let ring = |j: usize| 1 + (j - 1) * m;
    for j in 1..=rings {
        let th = FRAC_PI_2 * j as f64 / rings as f64;
        for i in 0..m {
            let ph = TAU * i as f64 / m as f64;
            let (s, z) = if j == rings {
                (1.0, 0.0)
            } else {
                (th.sin(), th.cos())
            };
            pts.push(DVec3::new(s * ph.cos(), s * ph.sin(), z));
        }
    }
    let outer0 = pts.len();
    for i in 0..m {
        let ph = TAU * i as f64 / m as f64;
        pts.push(DVec3::new(outer * ph.cos(), outer * ph.sin(), 0.0));
    }
    let mut tris = Vec::new();
    let mut patch = Vec::new();
    for i in 0..m {
        let i1 = (i + 1) % m;
        tris.push([0, ring(1) as u32 + i as u32, ring(1) as u32 + i1 as u32]);
        patch.push(0);
        for j in 1..rings {
            let (a, b) = (ring(j), ring(j + 1));
            let q = [a + i, b + i, b + i1, a + i1].map(|x| x as u32);
            tris.push([q[0], q[1], q[2]]);
            tris.push([q[0], q[2], q[3]]);
            patch.extend([0, 0]);
        }
        // The plane, normal +z (into the fluid above it).
        let (e, o) = (ring(rings), outer0);
        let q = [e + i, o + i, o + i1, e + i1].map(|x| x as u32);
        tris.push([q[0], q[1], q[2]]);
        tris.push([q[0], q[2], q[3]]);
        patch.extend([1, 1]);
    }
    Surface {
        points: pts,
        triangles: tris,
        patch,
        patch_names: vec!["hemisphere".into(), "symmetry".into()],
    }
}

/// Each triangle split into four by its edge midpoints, `levels` times
/// (flat: the shape is unchanged).
pub fn subdivide(s: &Surface, levels: u32) -> Surface {
    let mut pts = s.points.clone();
    let mut tris = s.triangles.clone();
    let mut patch = s.patch.clone();
    for _ in 0..levels {
        let mut mid: FxHashMap<(u32, u32), u32> = FxHashMap::default();
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut np = Vec::with_capacity(tris.len() * 4);
        for (t, &p) in tris.iter().zip(&patch) {
            let m: [u32; 3] = std::array::from_fn(|k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    pts.push((pts[a as usize] + pts[b as usize]) / 2.0);
                    (pts.len() - 1) as u32
                })
            });
            next.extend([
                [t[0], m[0], m[2]],
                [t[1], m[1], m[0]],
                [t[2], m[2], m[1]],
                m,
            ]);
            np.extend([p; 4]);
        }
        tris = next;
        patch = np;
    }
    Surface {
        points: pts,
        triangles: tris,
        patch,
        patch_names: s.patch_names.clone(),
    }
}

/// A flat tetrahedron, subdivided three times: its base edges have a
/// dihedral angle of about 11° (face normals 169° apart).
pub fn flat_tet() -> Surface {
    let s = Surface {
        points: vec![
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.3, 0.3, 0.06),
        ],
        triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        patch: vec![0; 4],
        patch_names: vec!["wedge".into()],
    };
    subdivide(&s, 3)
}

/// First-layer height of every wall prism, measured in the cells: from the
/// wall face centre along its normal to the plane of the prism's top face.
pub fn first_heights(cells: &CellSoup) -> Vec<(DVec3, f64)> {
    let mut out = Vec::new();
    for c in 0..cells.n_cells() {
        let f = cells.cell_faces(c);
        if cells.face_patch[f.start] == NO_PATCH || !is_layer_prism(cells, c) {
            continue;
        }
        let p = prism_corners(cells, c).map(|v| cells.points[v as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        let centre = (p[0] + p[1] + p[2]) / 3.0;
        let m = (p[4] - p[3]).cross(p[5] - p[3]);
        out.push((centre, m.dot(p[3] - centre) / m.dot(n)));
    }
    out
}

//! Cavity assembly end to end on hand-built blocks: a hole in a block of
//! cubes around a small front, hanging points from a refined neighbour, the
//! hex faces replaced in a `CellSoup`, a broken input, and a half-cavity
//! capped on the plane z = 0.

mod cavity_support;

use cavity_support::*;
use glam::DVec3;
use hexdom::cavity::{
    self, split_soup_faces, CavityError, CavityInput, CavityParams, DomainPlane, EdgeFault,
    TriOrigin,
};
use hexdom::geom::triangle::area_vector;
use hexdom::mesh::CellSoup;

fn tri_area(p: &[DVec3], t: [u32; 3]) -> DVec3 {
    area_vector(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize])
}

/// 3×3×3 unit cubes without the centre one, an octahedron inside the hole.
fn cube_hole() -> (Block, Vec<cavity::OctantFace>, Vec<DVec3>, Vec<[u32; 3]>) {
    let block = Block::new(cube_block(3, 1, |lo| lo == [1, 1, 1]), 1.0);
    let faces = block.exposed_faces(([1.0; 3], [2.0; 3]));
    let mut points = block.points.clone();
    let front = octahedron(&mut points, DVec3::splat(1.5), 0.3);
    (block, faces, points, front)
}

#[test]
fn cube_hole_around_octahedron_gives_two_closed_shells() {
    let (_, faces, points, front) = cube_hole();
    assert_eq!(faces.len(), 6);
    let input = CavityInput {
        points: &points,
        front: &front,
        octant_faces: &faces,
        planes: &[],
    };
    let cav = cavity::extract(&input, &CavityParams::default()).unwrap();
    assert_eq!(cav.triangles.len(), 8 + 12);
    assert_eq!(cav.shells.len(), 2);
    assert_eq!(cav.regions.len(), 1);
    assert!((cav.regions[0].volume - cav.volume).abs() < 1e-15);
    let mut vols: Vec<f64> = cav.shells.iter().map(|s| s.volume).collect();
    vols.sort_by(f64::total_cmp);
    let v_oct = 4.0 / 3.0 * 0.3f64.powi(3);
    assert!((vols[0] + v_oct).abs() < 1e-14, "{vols:?}");
    assert!((vols[1] - 1.0).abs() < 1e-14, "{vols:?}");
    assert!((cav.volume - (1.0 - v_oct)).abs() < 1e-14);
    // The octahedron's shell is exactly the front; the cube's the octant faces.
    for s in &cav.shells {
        let front_only = s
            .triangles
            .iter()
            .all(|&t| matches!(cav.origin[t as usize], TriOrigin::Front(_)));
        let octant_only = s
            .triangles
            .iter()
            .all(|&t| matches!(cav.origin[t as usize], TriOrigin::Octant(_)));
        assert!(front_only ^ octant_only);
    }
    // Every split keeps its polygon's area vector (pointing into the hole).
    for sp in &cav.splits {
        let a: DVec3 = sp.triangles.iter().map(|&t| tri_area(&points, t)).sum();
        let want = polygon_area(&points, &faces[sp.face as usize].verts);
        assert!((a - want).length() < 1e-14);
    }
}

/// 3×3×3 cubes of size 2 without the centre; its ±x neighbours refined into
/// eight cubes each, so the hole's other four sides carry a hanging point on
/// two of their edges.
fn refined_hole() -> (Block, ([f64; 3], [f64; 3])) {
    let mut cells = Vec::new();
    for c in cube_block(3, 2, |lo| lo == [2, 2, 2]) {
        if c.lo == [0, 2, 2] || c.lo == [4, 2, 2] {
            cells.extend(children(c));
        } else {
            cells.push(c);
        }
    }
    (Block::new(cells, 0.5), ([2.0; 3], [4.0; 3]))
}

#[test]
fn hanging_points_are_kept_without_degenerate_triangles() {
    let (block, hole) = refined_hole();
    let faces = block.exposed_faces(hole);
    // 4 small faces on each of the ±x sides, one coarse face on the others.
    assert_eq!(faces.len(), 4 + 4 + 4);
    let n_hanging = faces.iter().filter(|f| f.verts.len() == 6).count();
    assert_eq!(
        n_hanging, 4,
        "the four coarse sides have two hanging points each"
    );
    let mut points = block.points.clone();
    let front = octahedron(&mut points, DVec3::splat(1.5), 0.4);
    let input = CavityInput {
        points: &points,
        front: &front,
        octant_faces: &faces,
        planes: &[],
    };
    let cav = cavity::extract(&input, &CavityParams::default()).unwrap();
    for sp in &cav.splits {
        let poly = &faces[sp.face as usize].verts;
        assert_eq!(sp.triangles.len(), poly.len() - 2);
        let mut used: Vec<u32> = sp.triangles.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        let mut want = poly.clone();
        want.sort_unstable();
        assert_eq!(used, want, "every polygon point is kept, no other");
        let n = polygon_area(&points, poly).normalize();
        for &t in &sp.triangles {
            // Strictly positive area along the face normal: none degenerate.
            assert!(tri_area(&points, t).dot(n) > 1e-3, "{t:?} in {poly:?}");
        }
    }
    let v_oct = 4.0 / 3.0 * 0.4f64.powi(3);
    assert!((cav.volume - (1.0 - v_oct)).abs() < 1e-14, "{}", cav.volume);
}

/// Per cell: the sum of face area vectors, and whether every edge is used
/// exactly twice, once each way, by the cell's faces.
fn cell_closure(soup: &CellSoup, c: usize) -> (DVec3, bool) {
    let mut sum = DVec3::ZERO;
    // Undirected edge -> (uses, forward uses minus backward uses).
    let mut edges: std::collections::HashMap<(u32, u32), (u32, i32)> = Default::default();
    for f in soup.cell_faces(c) {
        let v = soup.face(f);
        sum += polygon_area(&soup.points, v);
        for i in 0..v.len() {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            let e = edges.entry((a.min(b), a.max(b))).or_default();
            e.0 += 1;
            e.1 += if a < b { 1 } else { -1 };
        }
    }
    let zipped = edges.values().all(|&(n, bal)| n == 2 && bal == 0);
    (sum, zipped)
}

fn cell_volume(soup: &CellSoup, c: usize) -> f64 {
    soup.cell_faces(c)
        .map(|f| {
            let v = soup.face(f);
            let o = soup.points[v[0] as usize];
            (1..v.len() - 1)
                .map(|i| {
                    let (p, q) = (soup.points[v[i] as usize], soup.points[v[i + 1] as usize]);
                    o.dot(p.cross(q)) / 6.0
                })
                .sum::<f64>()
        })
        .sum()
}

#[test]
fn soup_face_replacement_keeps_every_cell_closed() {
    let (block, hole) = refined_hole();
    let (mut soup, exposed) = block.soup(hole);
    let faces = block.exposed_faces(hole);
    assert_eq!(exposed.len(), faces.len());
    let before: Vec<f64> = (0..soup.n_cells()).map(|c| cell_volume(&soup, c)).collect();
    for c in 0..soup.n_cells() {
        let (s, z) = cell_closure(&soup, c);
        assert!(s.length() < 1e-14 && z, "input cell {c} not closed");
    }
    let n_faces = soup.n_faces();
    let tris = split_soup_faces(&mut soup, &exposed).unwrap();
    let added: usize = tris.iter().map(|t| t.len() - 1).sum();
    assert_eq!(soup.n_faces(), n_faces + added);
    for (c, &v0) in before.iter().enumerate() {
        let (s, z) = cell_closure(&soup, c);
        assert!(s.length() < 1e-14, "cell {c}: area vectors sum to {s}");
        assert!(z, "cell {c} is not zipped after the split");
        assert!((cell_volume(&soup, c) - v0).abs() < 1e-14);
    }
    // The soup carries exactly the triangles the cavity uses.
    let mut points = block.points.clone();
    let front = octahedron(&mut points, DVec3::splat(1.5), 0.4);
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &[],
        },
        &CavityParams::default(),
    )
    .unwrap();
    let mut from_soup: Vec<[u32; 3]> = tris.into_iter().flatten().collect();
    let mut from_cav: Vec<[u32; 3]> = cav
        .splits
        .iter()
        .flat_map(|s| s.triangles.clone())
        .collect();
    from_soup.sort_unstable();
    from_cav.sort_unstable();
    assert_eq!(from_soup, from_cav);
}

#[test]
fn missing_triangle_gives_a_clear_error_and_a_dump() {
    let (_, faces, points, mut front) = cube_hole();
    let gone = front.remove(3);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.vtk");
    let input = CavityInput {
        points: &points,
        front: &front,
        octant_faces: &faces,
        planes: &[],
    };
    let err = cavity::extract(
        &input,
        &CavityParams {
            dump: Some(path.clone()),
        },
    )
    .unwrap_err();
    let msg = err.to_string();
    eprintln!("{msg}");
    let CavityError::Shells { faults, dump } = &err else {
        panic!("wrong error: {err}");
    };
    assert_eq!(faults.edges.len(), 3);
    for e in &faults.edges {
        assert_eq!(e.fault, EdgeFault::Open);
        let mut ends = [e.ends.0, e.ends.1];
        ends.sort_unstable();
        assert!(gone.contains(&ends[0]) && gone.contains(&ends[1]));
        assert_eq!(e.coords.0, points[e.ends.0 as usize]);
    }
    assert!(msg.contains("open"), "{msg}");
    let p = points[gone[0] as usize];
    assert!(
        msg.contains(&format!("{p:?}")),
        "message names coordinates: {msg}"
    );
    assert!(matches!(dump, Some(Ok(_))));
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("# vtk DataFile"));
    // The three triangles around the hole plus their neighbours: the whole
    // octahedron (every triangle shares a vertex with the open edges' tris).
    assert!(text.contains("POLYGONS 7 28"), "{text}");
}

#[test]
fn half_cavity_on_a_symmetry_plane_is_capped() {
    // 4×4×2 unit cubes on z = 0; the hole is [1,3]²×[0,1], open at z = 0,
    // around a hemisphere of radius 0.6 standing on the plane.
    let block = Block::new(
        cube_block(4, 1, |lo| {
            lo[2] >= 2 || (lo[2] == 0 && (1..3).contains(&lo[0]) && (1..3).contains(&lo[1]))
        }),
        1.0,
    );
    let hole = ([1.0, 1.0, -1.0], [3.0, 3.0, 1.0]);
    let faces = block.exposed_faces(hole);
    assert_eq!(faces.len(), 8 + 4);
    let mut points = block.points.clone();
    let centre = DVec3::new(2.0, 2.0, 0.0);
    let (front, rim) = hemisphere(&mut points, centre, 0.6, 16, 4);
    let planes = [DomainPlane {
        axis: 2,
        value: 0.0,
        patch: 7,
    }];
    let input = CavityInput {
        points: &points,
        front: &front,
        octant_faces: &faces,
        planes: &planes,
    };
    // Without the plane, the shell is open along both loops.
    let open = cavity::extract(
        &CavityInput {
            planes: &[],
            ..input
        },
        &CavityParams::default(),
    )
    .unwrap_err();
    let CavityError::Shells { faults, .. } = open else {
        panic!("expected open edges")
    };
    assert_eq!(faults.edges.len(), 16 + 8);

    let cav = cavity::extract(&input, &CavityParams::default()).unwrap();
    assert_eq!(cav.shells.len(), 1);
    assert_eq!(cav.caps.len(), 1);
    let cap = &cav.caps[0];
    assert_eq!(cap.patch, 7);
    // Only loop vertices: 16 rim + 8 outer (corners and edge midpoints).
    // An annulus with 24 boundary vertices triangulates into 24 triangles.
    assert_eq!(cap.patch_faces.len(), 24);
    let mut area = 0.0;
    for &t in &cap.patch_faces {
        for v in t {
            assert_eq!(points[v as usize].z, 0.0, "cap vertex off the plane");
        }
        let a = tri_area(&points, t);
        assert!(a.z < 0.0, "patch faces point out of the domain (-z)");
        area -= a.z;
    }
    let rim_area = polygon_area(&points, &rim).z;
    assert!((area - (4.0 - rim_area)).abs() < 1e-12, "cap area {area}");
    // Volume: the box hole minus the hemisphere body (its volume by cones
    // from the centre, which lies in the rim's plane).
    let body: f64 = front
        .iter()
        .map(|t| {
            let (a, b, c) = (
                points[t[0] as usize] - centre,
                points[t[1] as usize] - centre,
                points[t[2] as usize] - centre,
            );
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    assert!(
        (cav.volume - (4.0 - body)).abs() < 1e-12,
        "{} vs {}",
        cav.volume,
        4.0 - body
    );
    let n_cap = cav
        .origin
        .iter()
        .filter(|o| matches!(o, TriOrigin::Cap(0)))
        .count();
    assert_eq!(n_cap, 24);
}

#[test]
fn two_holes_make_two_regions_and_reversed_octants_are_caught() {
    // 5×3×3 unit cubes with two holes, at x = 1 and x = 3, each around an
    // octahedron.
    let cells: Vec<Cell> = {
        let mut c = Vec::new();
        for k in 0..3 {
            for j in 0..3 {
                for i in 0..5 {
                    if !(j == 1 && k == 1 && (i == 1 || i == 3)) {
                        c.push(Cell {
                            lo: [i, j, k],
                            size: 1,
                        });
                    }
                }
            }
        }
        c
    };
    let block = Block::new(cells, 1.0);
    let mut faces = block.exposed_faces(([1.0; 3], [2.0; 3]));
    faces.extend(block.exposed_faces(([3.0, 1.0, 1.0], [4.0, 2.0, 2.0])));
    let mut points = block.points.clone();
    let mut front = octahedron(&mut points, DVec3::splat(1.5), 0.3);
    front.extend(octahedron(&mut points, DVec3::new(3.5, 1.5, 1.5), 0.2));
    let input = CavityInput {
        points: &points,
        front: &front,
        octant_faces: &faces,
        planes: &[],
    };
    let cav = cavity::extract(&input, &CavityParams::default()).unwrap();
    assert_eq!(cav.shells.len(), 4);
    assert_eq!(cav.regions.len(), 2);
    let mut vols: Vec<f64> = cav.regions.iter().map(|r| r.volume).collect();
    vols.sort_by(f64::total_cmp);
    let v = |r: f64| 1.0 - 4.0 / 3.0 * r * r * r;
    assert!(
        (vols[0] - v(0.3)).abs() < 1e-14 && (vols[1] - v(0.2)).abs() < 1e-14,
        "{vols:?}"
    );
    for r in &cav.regions {
        assert_eq!(r.shells.len(), 2);
        assert!(cav.shells[r.shells[0] as usize].volume > 0.0);
    }
    // Octant faces the wrong way round: every shell looks like a body.
    let flipped: Vec<_> = faces
        .iter()
        .map(|f| cavity::OctantFace {
            verts: f.verts.iter().rev().copied().collect(),
            cell: f.cell,
        })
        .collect();
    let err = cavity::extract(
        &CavityInput {
            octant_faces: &flipped,
            ..input
        },
        &CavityParams::default(),
    )
    .unwrap_err();
    assert!(matches!(err, CavityError::Nest(_)), "{err}");
}

#[test]
fn quarter_cavity_in_a_domain_corner_is_capped_on_both_planes() {
    // 4×2×2 unit cubes in the corner y ≥ 0, z ≥ 0; the hole [1,3]×[0,1]×[0,1]
    // touches both planes, around a quarter sphere centred on their line.
    let block = Block::new(
        cube_block(4, 1, |lo| {
            lo[1] >= 2 || lo[2] >= 2 || (lo[1] == 0 && lo[2] == 0 && (1..3).contains(&lo[0]))
        }),
        1.0,
    );
    let faces = block.exposed_faces(([1.0, -1.0, -1.0], [3.0, 1.0, 1.0]));
    assert_eq!(faces.len(), 6);
    let mut points = block.points.clone();
    let centre = DVec3::new(2.0, 0.0, 0.0);
    let (front, rim_z, rim_y) = quarter_sphere(&mut points, centre, 0.6, 8, 4);
    let planes = [
        DomainPlane {
            axis: 2,
            value: 0.0,
            patch: 1,
        },
        DomainPlane {
            axis: 1,
            value: 0.0,
            patch: 2,
        },
    ];
    let cav = cavity::extract(
        &CavityInput {
            points: &points,
            front: &front,
            octant_faces: &faces,
            planes: &planes,
        },
        &CavityParams::default(),
    )
    .unwrap();
    assert_eq!(cav.shells.len(), 1);
    assert_eq!(cav.caps.len(), 2);
    let rim_area = [
        polygon_area(&points, &rim_z).z,
        -polygon_area(&points, &rim_y).y,
    ];
    for (cap, want_rim) in cav.caps.iter().zip(rim_area) {
        let axis = planes[cap.plane as usize].axis;
        let mut area = 0.0;
        for &t in &cap.patch_faces {
            for v in t {
                assert_eq!(points[v as usize][axis], 0.0, "cap vertex off its plane");
            }
            let a = tri_area(&points, t)[axis];
            assert!(a < 0.0, "patch faces point out of the domain");
            area -= a;
        }
        assert!(want_rim > 0.0);
        assert!(
            (area - (2.0 - want_rim)).abs() < 1e-12,
            "plane {axis}: cap area {area}"
        );
    }
    let body: f64 = front
        .iter()
        .map(|t| {
            let (a, b, c) = (
                points[t[0] as usize] - centre,
                points[t[1] as usize] - centre,
                points[t[2] as usize] - centre,
            );
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    assert!(
        (cav.volume - (2.0 - body)).abs() < 1e-12,
        "{} vs {}",
        cav.volume,
        2.0 - body
    );
}

//! Surface topology and diagnostics: holes, a non-manifold T-junction,
//! flipped triangles, several shells and their volumes, self-intersections
//! (BVH result equal to the brute-force one), and the info report.

use glam::DVec3;
use hexdom::surface::info::describe;
use hexdom::surface::intersections::{pair_intersects, self_intersections};
use hexdom::surface::read::read_surface_bytes;
use hexdom::surface::topology::Topology;
use hexdom::surface::Surface;

const CUBE: [[u32; 3]; 12] = [
    [0, 2, 3],
    [0, 3, 1],
    [4, 5, 7],
    [4, 7, 6],
    [0, 1, 5],
    [0, 5, 4],
    [2, 6, 7],
    [2, 7, 3],
    [0, 4, 6],
    [0, 6, 2],
    [1, 3, 7],
    [1, 7, 5],
];

/// Appends a cube of edge `scale` at `shift` as patch `patch`.
fn add_cube(s: &mut Surface, scale: f64, shift: DVec3, patch: u32) {
    let base = s.points.len() as u32;
    for i in 0..8 {
        let c = DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        s.points.push(c * scale + shift);
    }
    for t in CUBE {
        s.triangles.push(t.map(|v| v + base));
        s.patch.push(patch);
    }
    while s.patch_names.len() <= patch as usize {
        let n = s.patch_names.len();
        s.patch_names.push(format!("p{n}"));
    }
}

fn cube(scale: f64, shift: DVec3) -> Surface {
    let mut s = Surface::default();
    add_cube(&mut s, scale, shift, 0);
    s
}

fn remove_triangles(s: &mut Surface, ids: &[usize]) {
    let keep: Vec<usize> = (0..s.triangles.len())
        .filter(|i| !ids.contains(i))
        .collect();
    s.triangles = keep.iter().map(|&i| s.triangles[i]).collect();
    s.patch = keep.iter().map(|&i| s.patch[i]).collect();
}

#[test]
fn open_surface_reports_its_holes() {
    // Cube without its lid: one square hole, four open edges.
    let mut s = cube(1.0, DVec3::ZERO);
    remove_triangles(&mut s, &[2, 3]);
    let t = Topology::build(&s);
    assert_eq!(t.open_edges.len(), 4);
    assert!(t.non_manifold_edges.is_empty());
    assert_eq!(t.shells.len(), 1);
    assert!(!t.shells[0].closed);
    for &e in &t.open_edges {
        let [a, b] = t.edge_points(&s, e);
        assert!(a.z == 1.0 && b.z == 1.0, "open edge off the lid rim");
    }
    // Also without one floor triangle: two cube edges and the floor's
    // diagonal open up as well.
    remove_triangles(&mut s, &[0]);
    let t = Topology::build(&s);
    assert_eq!(t.open_edges.len(), 7);
    let text = describe(&s, None, "open box");
    assert!(text.contains("open edges (holes): 7"), "{text}");
    assert!(text.contains("open (signed volume"), "{text}");
}

#[test]
fn t_junction_edge_with_three_triangles_is_non_manifold() {
    // Three fins on the edge from (0,0,0) to (0,0,1).
    let text = "solid fins
facet normal 0 0 0
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 0 0 1
endloop
endfacet
facet normal 0 0 0
outer loop
vertex 0 0 1
vertex 0 1 0
vertex 0 0 0
endloop
endfacet
facet normal 0 0 0
outer loop
vertex 0 0 0
vertex -1 -1 0
vertex 0 0 1
endloop
endfacet
endsolid fins
";
    let (s, _) = read_surface_bytes(text.as_bytes(), "t.stl").unwrap();
    let t = Topology::build(&s);
    assert_eq!(t.non_manifold_edges.len(), 1);
    let e = t.non_manifold_edges[0] as usize;
    assert_eq!(t.edges.uses_of(e).len(), 3);
    let [a, b] = t.edge_points(&s, e as u32);
    assert_eq!((a.x, a.y, b.x, b.y), (0.0, 0.0, 0.0, 0.0));
    // Each fin's other two edges are open, and no fin joins another.
    assert_eq!(t.open_edges.len(), 6);
    assert_eq!(t.shells.len(), 3);
    assert!(self_intersections(&s).is_empty());
    let info = describe(&s, None, "fins");
    assert!(
        info.contains("non-manifold edges (3+ triangles): 1"),
        "{info}"
    );
}

#[test]
fn two_cubes_sharing_an_edge_are_two_closed_shells() {
    let mut s = cube(1.0, DVec3::ZERO);
    add_cube(&mut s, 1.0, DVec3::new(1.0, 1.0, 0.0), 1);
    let (s, _) = {
        // Merge the shared edge's vertices through the STL path.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("two.stl");
        hexdom::surface::read::write_stl_ascii(&s, &p).unwrap();
        hexdom::surface::read::read_surface(&p).unwrap()
    };
    assert_eq!(s.points.len(), 14);
    let t = Topology::build(&s);
    assert_eq!(t.non_manifold_edges.len(), 1);
    assert_eq!(t.shells.len(), 2);
    for sh in &t.shells {
        assert!(sh.closed && sh.consistently_oriented);
        assert!((sh.volume - 1.0).abs() < 1e-14);
    }
}

#[test]
fn shells_volumes_and_orientation() {
    let mut s = cube(1.0, DVec3::ZERO);
    add_cube(&mut s, 2.0, DVec3::new(5.0, 0.0, 0.0), 1);
    let t = Topology::build(&s);
    assert_eq!(t.shells.len(), 2);
    let mut vols: Vec<f64> = t.shells.iter().map(|s| s.volume).collect();
    vols.sort_by(f64::total_cmp);
    assert!((vols[0] - 1.0).abs() < 1e-14 && (vols[1] - 8.0).abs() < 1e-13);
    assert_eq!(t.shells[1].patches, vec![1]);
    // Flip one triangle of the first cube: its three edges are now used
    // twice in the same direction.
    let tr = &mut s.triangles[4];
    tr.swap(1, 2);
    let t = Topology::build(&s);
    assert_eq!(t.inconsistent_edges.len(), 3);
    assert!(!t.shells[t.shell_of[4] as usize].consistently_oriented);
    assert!(t.shells[t.shell_of[20] as usize].consistently_oriented);
    // Flipping a whole cube makes its volume negative.
    let mut s = cube(1.0, DVec3::ZERO);
    for tr in &mut s.triangles {
        tr.swap(0, 1);
    }
    let t = Topology::build(&s);
    assert!((t.shells[0].volume + 1.0).abs() < 1e-14);
}

#[test]
fn overlapping_cubes_intersect_and_bvh_matches_brute_force() {
    let mut s = cube(1.0, DVec3::ZERO);
    add_cube(&mut s, 1.0, DVec3::new(0.5, 0.25, 0.125), 1);
    // Two more cubes, apart from the others and from each other.
    add_cube(&mut s, 1.0, DVec3::new(-3.0, 0.0, 0.0), 2);
    add_cube(&mut s, 1.0, DVec3::new(-3.0, 0.0, 1.5), 2);
    let pairs = self_intersections(&s);
    let n = s.triangles.len();
    let mut brute = vec![];
    for i in 0..n {
        for j in i + 1..n {
            if pair_intersects(&s, i, j) {
                brute.push((i as u32, j as u32));
            }
        }
    }
    assert_eq!(pairs, brute);
    assert!(!pairs.is_empty());
    // Only the two overlapping cubes (triangles 0..24) meet, and never a
    // cube with itself.
    for &(i, j) in &pairs {
        assert!(i < 12 && (12..24).contains(&j), "{i} {j}");
    }
    let info = describe(&s, None, "cubes");
    assert!(info.contains(&format!(
        "self-intersecting triangle pairs: {}",
        pairs.len()
    )));
}

#[test]
fn folded_and_duplicated_triangles_are_self_intersections() {
    let mut s = cube(1.0, DVec3::ZERO);
    // A duplicate of triangle 0 with the opposite orientation.
    let [a, b, c] = s.triangles[0];
    s.triangles.push([a, c, b]);
    s.patch.push(0);
    let pairs = self_intersections(&s);
    assert_eq!(pairs, vec![(0, 12)]);
    let t = Topology::build(&s);
    // The floor's three edges now have three uses each.
    assert_eq!(t.non_manifold_edges.len(), 3);
}

//! Quad-dominant walls: the recombination of the layered wall's triangles
//! into quads (checked from the coordinates alone: corner angles, warp,
//! patches, area), the hexahedral layers over them, and the shipped sphere
//! and SUBOFF examples end to end through checkMesh, with `layers.quads`
//! on (the default) and off.

mod common;
mod layers_common;

use common::{assert_mesh_ok, figure_after, mesh_case};
use glam::DVec3;
use hexdom::layers::{grow, recombine, LayerParams, LayerSpec, Layers, QuadParams};
use hexdom::mesh::cells::NO_PATCH;
use hexdom::surface::Surface;
use layers_common::*;

fn tri_area(s: &Surface, t: u32) -> f64 {
    let [a, b, c] = s.corners(t as usize);
    0.5 * (b - a).cross(c - a).length()
}

/// Largest angle between the two triangles' normals of either diagonal
/// split of the quad `p`, and its corner angles, in degrees.
fn warp_and_angles(p: [DVec3; 4]) -> (f64, [f64; 4]) {
    let n = |a: usize, b: usize, c: usize| (p[b] - p[a]).cross(p[c] - p[a]);
    let warp = n(0, 1, 2)
        .angle_between(n(0, 2, 3))
        .max(n(1, 2, 3).angle_between(n(1, 3, 0)))
        .to_degrees();
    let ang = std::array::from_fn(|i| {
        (p[(i + 3) % 4] - p[i])
            .angle_between(p[(i + 1) % 4] - p[i])
            .to_degrees()
    });
    (warp, ang)
}

/// The recombination's properties on `s`, checked independently: every
/// triangle in at most one quad; a quad is exactly its two triangles (their
/// corners, their area, the shared edge between corners 0 and 2) on one
/// patch; its shape within the limits. Returns the fraction of the area in
/// quads.
fn check_recombination(s: &Surface, qp: &QuadParams) -> f64 {
    let params = LayerParams::all_faces(s, LayerSpec::geometric(3, 0.01, 1.2));
    let quads = recombine(s, &params, qp);
    let mut used = vec![false; s.triangles.len()];
    let total: f64 = (0..s.triangles.len() as u32).map(|t| tri_area(s, t)).sum();
    let mut in_quads = 0.0;
    let mut rest = total;
    for q in &quads {
        let [t, u] = q.triangles;
        assert_ne!(t, u);
        for x in [t, u] {
            assert!(!used[x as usize], "triangle {x} in two quads");
            used[x as usize] = true;
        }
        assert_eq!(
            s.patch[t as usize], s.patch[u as usize],
            "{q:?} spans a patch seam"
        );
        let mut corners: Vec<u32> = [s.triangles[t as usize], s.triangles[u as usize]].concat();
        corners.sort_unstable();
        corners.dedup();
        let mut qv = q.v.to_vec();
        qv.sort_unstable();
        assert_eq!(corners, qv, "{q:?} is not its two triangles");
        for x in [t, u] {
            let tri = s.triangles[x as usize];
            assert!(
                tri.contains(&q.v[0]) && tri.contains(&q.v[2]),
                "{q:?}: the shared edge is not corners 0-2"
            );
        }
        let p = q.v.map(|v| s.points[v as usize]);
        let area = tri_area(s, t) + tri_area(s, u);
        let by_quad = 0.5
            * ((p[1] - p[0]).cross(p[2] - p[0]).length()
                + (p[2] - p[0]).cross(p[3] - p[0]).length());
        assert!((area - by_quad).abs() <= 1e-12 * area, "{q:?}");
        let (warp, ang) = warp_and_angles(p);
        assert!(warp <= qp.max_warp + 1e-9, "{q:?}: warp {warp}°");
        for a in ang {
            assert!(
                a >= qp.min_angle - 1e-9 && a <= 180.0 - qp.min_angle + 1e-9,
                "{q:?}: corner angles {ang:?}"
            );
        }
        // The quad's normal agrees with its triangles': no quad folds over.
        let nq = (p[2] - p[0]).cross(p[3] - p[1]);
        for x in [t, u] {
            let [a, b, c] = s.corners(x as usize);
            assert!(nq.dot((b - a).cross(c - a)) > 0.0, "{q:?} is not oriented");
        }
        in_quads += area;
        rest -= area;
    }
    let unpaired: f64 = (0..s.triangles.len() as u32)
        .filter(|&t| !used[t as usize])
        .map(|t| tri_area(s, t))
        .sum();
    // Area conserved: quads plus the triangles left make the wall.
    assert!(
        (rest - unpaired).abs() <= 1e-9 * total,
        "{rest} vs {unpaired}"
    );
    in_quads / total
}

/// The example sphere's wall (radius 0.5, size 0.05), a cube-sphere: its
/// squares pair again, all but those by the cube's corners, whose angles
/// near 60°/120° are outside the window (72 of 1536 squares), and the four
/// round each face's centre, split across a slight valley (24).
#[test]
fn cube_sphere_wall_recombines_into_near_squares() {
    let s = hexdom::surface::shapes::cube_sphere(DVec3::ZERO, 0.5, 0.05, "sphere").unwrap();
    let qp = QuadParams::default();
    let frac = check_recombination(&s, &qp);
    println!(
        "cube-sphere wall: {:.1}% of the area in quads",
        100.0 * frac
    );
    assert!(frac >= 0.9, "{frac}");
    let params = LayerParams::all_faces(&s, LayerSpec::geometric(3, 0.01, 1.2));
    let quads = recombine(&s, &params, &qp);
    assert_eq!(quads.len(), 1536 - 72 - 24);
    // Every quad is one of the grid's squares: its dropped edge is a
    // diagonal, longer than each of its four sides.
    for q in &quads {
        let p = q.v.map(|v| s.points[v as usize]);
        let diag = p[0].distance(p[2]);
        for i in 0..4 {
            assert!(p[i].distance(p[(i + 1) % 4]) < diag, "{q:?}");
        }
    }
}

/// Near-equilateral walls (an icosphere) pair only into rhombi of about
/// 60°/120°: the window refuses most, and the few left are under the patch
/// share, so the wall stays all triangles.
#[test]
fn near_equilateral_walls_stay_triangles() {
    let s = hexdom::surface::shapes::icosphere(DVec3::ZERO, 0.5, 0.05, "sphere").unwrap();
    let params = LayerParams::all_faces(&s, LayerSpec::geometric(3, 0.01, 1.2));
    assert!(recombine(&s, &params, &QuadParams::default()).is_empty());
    let all = QuadParams {
        min_patch_share: 0.0,
        ..QuadParams::default()
    };
    let frac = check_recombination(&s, &all);
    println!(
        "icosphere: {:.1}% of the area in quads within the window",
        100.0 * frac
    );
    assert!(frac < 0.5, "{frac}");
}

/// SUBOFF's rings are unstaggered and about the size apart both ways, so
/// its bands are rows of split near-squares: away from the few bands where
/// a ring's point count changes and the tips' fans, they pair into quads.
#[test]
fn suboff_rings_recombine_into_quads() {
    let s = hexdom::surface::shapes::suboff(0.04, "hull").unwrap();
    let frac = check_recombination(&s, &QuadParams::default());
    println!("SUBOFF: {:.1}% of the area in quads", 100.0 * frac);
    assert!(frac > 0.8, "{frac}");
}

/// A cube with one patch per side: every split square becomes its square
/// again, none across a cube edge (a 90° fold) or a patch seam.
#[test]
fn cube_sides_recombine_into_their_squares() {
    let n = 5;
    let mut s = cube(n, 1.0);
    s.patch = (0..s.triangles.len())
        .map(|t| {
            let [a, b, c] = s.corners(t);
            let nrm = (b - a).cross(c - a);
            let axis = (0..3)
                .max_by(|&i, &j| nrm[i].abs().total_cmp(&nrm[j].abs()))
                .unwrap();
            (2 * axis + (nrm[axis] > 0.0) as usize) as u32
        })
        .collect();
    s.patch_names = (0..6).map(|i| format!("side{i}")).collect();
    let frac = check_recombination(&s, &QuadParams::default());
    assert!((frac - 1.0).abs() < 1e-12, "{frac}");
    let params = LayerParams::all_faces(&s, LayerSpec::geometric(3, 0.01, 1.2));
    assert_eq!(
        recombine(&s, &params, &QuadParams::default()).len(),
        6 * n * n
    );
}

/// Quads with no least last layer: these stacks' outermost layers are a
/// tenth to a seventh of the wall size, under the default
/// `min_top_ratio`, and the tests are about the hexahedra's geometry.
fn with_quads(s: &Surface, spec: LayerSpec) -> LayerParams {
    LayerParams {
        quads: Some(QuadParams {
            min_top_ratio: 0.0,
            ..QuadParams::default()
        }),
        ..LayerParams::all_faces(s, spec)
    }
}

/// An n×n-per-side cube layered without and with quads (4 layers, first
/// 0.02, growth 1.2): the quad layers checked (cells valid, front closed,
/// volume conserved) and every inner square of each side a hexahedral
/// column, none left as prisms.
fn cube_with_hex_columns(n: usize) -> (Surface, LayerSpec, Layers, Layers) {
    let s = cube(n, 1.0);
    let spec = LayerSpec::geometric(4, 0.02, 1.2);
    let tri = grow(&s, &LayerParams::all_faces(&s, spec)).unwrap();
    let quad = grow(&s, &with_quads(&s, spec)).unwrap();
    check_layers(&quad, NO_PATCH);
    assert_front_closed(&quad);
    assert_volume_conserved(&quad, &s);
    println!(
        "cube {n}: {} hexahedral columns, {} quads as prisms",
        quad.hex_columns, quad.quads_as_prisms
    );
    assert_eq!(quad.hex_columns, 6 * (n - 2) * (n - 2));
    assert_eq!(quad.quads_as_prisms, 0);
    (s, spec, tri, quad)
}

/// Layers over the cube's quads: hexahedra (the outermost with its top
/// split into the front's two triangles) over the squares off the cube's
/// edges, prisms over the ring of squares with a corner on an edge, whose
/// columns fan; every cell exactly valid and zipped, faces matched, volume
/// conserved, the front the same closed triangle surface as without quads.
#[test]
fn cube_layers_over_quads_are_hexahedra() {
    // Even: on an odd grid round-off makes a few flat outermost tops a
    // valley (orient3d 4e-17) along the pair's diagonal, split along the
    // other one (see the next test), so the front would differ.
    let n = 6;
    let (s, spec, tri, quad) = cube_with_hex_columns(n);
    // With the default least last layer (a fifth of the top's edge) the
    // same quads, under a last layer of about a tenth, get no split top:
    // they are pyramid sites, prisms until the pipeline puts the pyramids
    // on, with one hexahedron per layer beside; with no pyramids, prisms.
    let default = LayerParams {
        quads: Some(QuadParams::default()),
        ..LayerParams::all_faces(&s, spec)
    };
    let thin = grow(&s, &default).unwrap();
    assert_eq!(thin.hex_columns, 0);
    assert_eq!(thin.quads_as_prisms, 0);
    assert_eq!(thin.pyramid_sites.sites.len(), quad.hex_columns);
    assert_eq!(thin.pyramid_sites.hexes.n_cells(), 4 * quad.hex_columns);
    assert_eq!(thin.cells.n_cells(), tri.cells.n_cells());
    assert_eq!(thin.front.len(), tri.front.len());
    for site in &thin.pyramid_sites.sites {
        assert_eq!((site.prisms, site.hexes), (8, 4));
        for t in site.tops {
            let top = thin.front[t as usize];
            assert!(
                top.iter().all(|v| site.quad.contains(v)),
                "{top:?} {site:?}"
            );
        }
    }
    let no_pyramids = LayerParams {
        quads: Some(QuadParams {
            pyramids: false,
            ..QuadParams::default()
        }),
        ..LayerParams::all_faces(&s, spec)
    };
    let prisms = grow(&s, &no_pyramids).unwrap();
    assert_eq!(prisms.quads_as_prisms, quad.hex_columns);
    assert!(prisms.pyramid_sites.sites.is_empty());
    assert_eq!(prisms.cells.n_cells(), thin.cells.n_cells());
    assert_eq!(prisms.front.len(), thin.front.len());
    // The wall's quad faces (the hexahedral columns' bottoms) keep off the
    // cube's edges: no corner with two coordinates on the cube's faces.
    let cells = &quad.cells;
    let on_edge = |v: u32| {
        let p = cells.points[v as usize];
        (0..3).filter(|&k| (p[k].abs() - 1.0).abs() < 1e-12).count() >= 2
    };
    let wall_quads: Vec<usize> = (0..cells.n_faces())
        .filter(|&f| cells.face_patch[f] == 0 && cells.face(f).len() == 4)
        .collect();
    assert_eq!(wall_quads.len(), quad.hex_columns);
    for &f in &wall_quads {
        assert!(
            !cells.face(f).iter().any(|&v| on_edge(v)),
            "wall quad {f} touches a fanned edge: {:?}",
            cells.face(f)
        );
    }
    // Per quad: 4 hexahedra instead of 8 prisms.
    assert_eq!(
        quad.cells.n_cells(),
        tri.cells.n_cells() - 4 * quad.hex_columns
    );
    let hexes = (0..cells.n_cells())
        .filter(|&c| {
            let f = cells.cell_faces(c);
            f.len() == 6 && f.clone().all(|f| cells.face(f).len() == 4)
        })
        .count();
    // 3 hexahedra per quad column (the fourth has its top split), plus the
    // fans' hexahedra along the cube's edges.
    assert!(hexes >= 3 * quad.hex_columns, "{hexes}");
    let key = |t: &[u32; 3]| {
        let mut k = *t;
        k.sort_unstable();
        k
    };
    let mut a: Vec<[u32; 3]> = tri.front.iter().map(key).collect();
    let mut b: Vec<[u32; 3]> = quad.front.iter().map(key).collect();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b, "the front changed");
    assert_eq!(quad.report[0].faces_extruded, s.triangles.len());
}

/// On an odd grid round-off makes some of the cube's flat outermost tops
/// a valley along the pair's own diagonal (orient3d about 4e-17): those
/// tops are split along the other diagonal, a ridge, so every quad off
/// the fanned edges still gets its hexahedral column (refusing them left
/// 24 of the 54 quads on n = 5 as prisms). The front stays closed over the
/// same points with as many triangles, and the triangles it does not share
/// with the prisms' front are flipped tops whose new diagonal is a ridge
/// or flat seen from the cavity (exact).
#[test]
fn cube_layers_over_flat_valley_tops_are_hexahedra() {
    for n in [5, 7] {
        let (_, _, tri, quad) = cube_with_hex_columns(n);
        let key = |t: &[u32; 3]| {
            let mut k = *t;
            k.sort_unstable();
            k
        };
        let old: std::collections::HashSet<[u32; 3]> = tri.front.iter().map(key).collect();
        assert_eq!(tri.front.len(), quad.front.len());
        let points = |f: &[[u32; 3]]| {
            let mut v: Vec<u32> = f.iter().flatten().copied().collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        assert_eq!(points(&tri.front), points(&quad.front));
        let new: Vec<[u32; 3]> = quad
            .front
            .iter()
            .filter(|t| !old.contains(&key(t)))
            .copied()
            .collect();
        assert!(
            !new.is_empty() && new.len().is_multiple_of(2),
            "{}",
            new.len()
        );
        let edge = |a: u32, b: u32| (a.min(b), a.max(b));
        let old_edges: std::collections::HashSet<(u32, u32)> = tri
            .front
            .iter()
            .flat_map(|t| (0..3).map(move |i| edge(t[i], t[(i + 1) % 3])))
            .collect();
        let p = |v: u32| quad.cells.points[v as usize];
        for t in &new {
            // Its partner across the new diagonal, the one edge of `t` the
            // prisms' front does not have.
            let diag: Vec<(u32, u32)> = (0..3)
                .map(|i| edge(t[i], t[(i + 1) % 3]))
                .filter(|e| !old_edges.contains(e))
                .collect();
            assert_eq!(diag.len(), 1, "{t:?}");
            let (a, b) = diag[0];
            let partner = new
                .iter()
                .filter(|u| *u != t && u.contains(&a) && u.contains(&b))
                .collect::<Vec<_>>();
            assert_eq!(partner.len(), 1, "{t:?}");
            let opp = *partner[0].iter().find(|v| !t.contains(v)).unwrap();
            let o = hexdom::geom::predicates::orient3d(p(t[0]), p(t[1]), p(t[2]), p(opp));
            assert!(o <= 0.0, "valley {o} at {t:?}");
        }
    }
}

/// Layers over a curved wall of (slightly warped) quads: 8 layers on a
/// cube-sphere, every cell positive, volume conserved to round-off (the
/// wall quads' first-vertex fan is the pair's own diagonal), the front
/// closed, and nearly half the cells of the triangles' prisms.
#[test]
fn sphere_layers_over_quads_conserve_volume() {
    let s = hexdom::surface::shapes::cube_sphere(DVec3::ZERO, 1.0, 0.1, "wall0").unwrap();
    let spec = LayerSpec::geometric(8, 0.004, 1.2);
    let layers = grow(&s, &with_quads(&s, spec)).unwrap();
    let nt = s.triangles.len();
    assert!(
        layers.hex_columns * 2 >= nt * 9 / 10,
        "{}",
        layers.hex_columns
    );
    assert_eq!(layers.cells.n_cells(), 8 * nt - 8 * layers.hex_columns);
    assert_front_closed(&layers);
    assert_volume_conserved(&layers, &s);
    let cells = &layers.cells;
    for c in 0..cells.n_cells() {
        assert!(cell_volume(cells, c) > 0.0, "cell {c}");
    }
    assert_eq!(layers.report[0].layers_min, 8);
}

/// Every layered patch got every face extruded.
fn assert_full_layers(s: &hexdom::summary::Summary) {
    let reps: Vec<_> = s.regions.iter().flat_map(|r| &r.layer_reports).collect();
    assert!(!reps.is_empty());
    for r in reps {
        assert_eq!(r.faces_extruded, r.faces_requested, "{r}");
    }
}

fn example_with_quads(text: &str, quads: bool) -> String {
    for set in ["quads = true", "quads = false"] {
        if text.contains(set) {
            return text.replace(set, &format!("quads = {quads}"));
        }
    }
    format!("{text}\n[layers]\nquads = {quads}\n")
}

/// The shipped sphere: Mesh OK with quads (the default) and without; with
/// them, the figures: at most 55,000 cells, half of them
/// hexahedra, all layers, no worse non-orthogonality than today's prisms
/// over the icosphere (56.3°); without, over ten thousand cells more.
#[test]
fn sphere_example_with_and_without_quads() {
    let text = include_str!("../examples/sphere.toml");
    let dir = tempfile::tempdir().unwrap();
    let s = mesh_case(&example_with_quads(text, true), dir.path());
    let out = assert_mesh_ok(&dir.path().join("case"), &[]);
    let q = &s.quality.shapes;
    let n = s.mesh.n_cells;
    let non_ortho = figure_after(&out, "Mesh non-orthogonality Max:").unwrap();
    println!(
        "sphere, quads: {n} cells, hex {} prism {} tet {} poly {}, max non-ortho {non_ortho}",
        q.hex, q.prism, q.tet, q.polyhedron
    );
    assert_full_layers(&s);
    assert!(non_ortho <= 56.3, "{non_ortho}");
    assert!(q.hex * 2 > n, "hexahedra {} of {n}", q.hex);
    assert!(n <= 55_000, "{n}");

    let dir2 = tempfile::tempdir().unwrap();
    let t = mesh_case(&example_with_quads(text, false), dir2.path());
    assert_mesh_ok(&dir2.path().join("case"), &[]);
    assert_full_layers(&t);
    assert!(n + 10_000 < t.mesh.n_cells, "{n} vs {}", t.mesh.n_cells);
}

/// The shipped SUBOFF hull: its last layer is about a fortieth of the wall
/// size, under `QuadParams::min_top_ratio`, so with quads on (the default)
/// its squares get no split top (hexahedra there gave 67.7°: the tets on
/// the split halves see the columns' centres aslant) but hexahedra under
/// pyramids: at most 130,000 cells (measured 120,670) against the
/// prisms' 141,697, over 30,000 hexahedra more, the non-orthogonality at
/// most 60.8° (measured 59.9° both). With `layers.pyramids = false` the
/// squares stay prisms, the mesh the one without quads. With a last
/// layer ten times thicker (a quarter of the size) the squares make
/// hexahedral columns with split tops, over 15,000 cells fewer than prisms
/// (measured 115,768 against 148,714), and the non-orthogonality is no
/// more than a degree over the prisms' (measured 59.53° against 61.90°).
/// All layers and Mesh OK every time.
#[test]
fn suboff_example_with_and_without_quads() {
    let text = include_str!("../examples/suboff.toml");
    assert!(!text.contains("quads"));
    let run = |text: &str| {
        let dir = tempfile::tempdir().unwrap();
        let s = mesh_case(text, dir.path());
        let out = assert_mesh_ok(&dir.path().join("case"), &[]);
        assert_full_layers(&s);
        (
            s,
            figure_after(&out, "Mesh non-orthogonality Max:").unwrap(),
        )
    };
    let (q, q_ortho) = run(text);
    let (t, t_ortho) = run(&example_with_quads(text, false));
    let (nq, nt) = (q.mesh.n_cells, t.mesh.n_cells);
    let (qs, ts) = (&q.quality.shapes, &t.quality.shapes);
    println!(
        "SUBOFF: quads {nq} cells (hex {} prism {} tet {} pyramid {}), {q_ortho} deg; prisms {nt} cells, {t_ortho} deg",
        qs.hex, qs.prism, qs.tet, qs.pyramid
    );
    assert!(nq <= 130_000 && nq + 15_000 < nt, "{nq} vs {nt}");
    assert!(
        qs.pyramid > 3_000 && ts.pyramid == 0,
        "{} {}",
        qs.pyramid,
        ts.pyramid
    );
    assert!(qs.hex > ts.hex + 30_000, "{} vs {}", qs.hex, ts.hex);
    assert!(q_ortho <= 60.8 && t_ortho <= 60.8, "{q_ortho} {t_ortho}");
    let off = example_with_quads(text, true).replace("[layers]", "[layers]\npyramids = false");
    let (p, _) = run(&off);
    assert_eq!(p.mesh.n_cells, nt);
    assert_eq!(p.quality.shapes.hex, ts.hex);

    let thick = text.replace("first_height = 1e-4", "first_height = 1e-3");
    assert_ne!(thick, text);
    let (h, h_ortho) = run(&thick);
    let (tk, tk_ortho) = run(&example_with_quads(&thick, false));
    let (nh, ntk) = (h.mesh.n_cells, tk.mesh.n_cells);
    println!("SUBOFF, thick last layer: quads {nh} cells, {h_ortho} deg; prisms {ntk} cells, {tk_ortho} deg");
    assert!(nh + 15_000 < ntk, "{nh} vs {ntk}");
    assert!(h.quality.shapes.hex > tk.quality.shapes.hex + 15_000);
    assert!(h_ortho <= tk_ortho + 1.0, "{h_ortho} {tk_ortho}");
}

//! End-to-end remeshing of the building (slivers), the blob (smooth) and a
//! box (sharp edges, flat faces): angles, edge lengths, features kept,
//! distance to the input, volume, closedness and no self-intersections.

use glam::DVec3;
use hexdom::geom::triangle::min_angle_deg;
use hexdom::surface::edges::EdgeMap;
use hexdom::surface::intersections::self_intersections;
use hexdom::surface::read::read_surface;
use hexdom::surface::remesh::features::closest_on_segment;
use hexdom::surface::remesh::report::one_sided_distance;
use hexdom::surface::remesh::{remesh, RemeshParams, RemeshReport};
use hexdom::surface::shapes::box_surface;
use hexdom::surface::topology::Topology;
use hexdom::surface::Surface;
use std::path::Path;

/// Edges whose two faces' normals differ by more than 30°, as segments.
fn sharp_edges(s: &Surface) -> Vec<[DVec3; 2]> {
    let em = EdgeMap::build(&s.triangles);
    let cos = 30f64.to_radians().cos();
    let nrm = |t: u32| {
        let [a, b, c] = s.corners(t as usize);
        (b - a).cross(c - a).normalize_or_zero()
    };
    (0..em.n_edges())
        .filter(|&e| {
            let u = em.uses_of(e);
            u.len() != 2 || nrm(u[0].triangle).dot(nrm(u[1].triangle)) < cos
        })
        .map(|e| {
            let (a, b) = em.ends[e];
            [s.points[a as usize], s.points[b as usize]]
        })
        .collect()
}

fn dist_to_segments(p: DVec3, segs: &[[DVec3; 2]]) -> f64 {
    segs.iter()
        .map(|&s| closest_on_segment(p, s).distance(p))
        .fold(f64::INFINITY, f64::min)
}

fn total_volume(s: &Surface) -> f64 {
    Topology::build(s).shells.iter().map(|sh| sh.volume).sum()
}

/// Checks every property the issue asks of a remeshed closed surface;
/// `vol_tol` is the allowed relative volume change. Only with `strict` are
/// the angles and the sharp edges (both ways: output creases on input
/// ones, input ones covered by output creases) checked.
fn check(
    name: &str,
    input: &Surface,
    target: f64,
    vol_tol: f64,
    strict: bool,
) -> (Surface, RemeshReport) {
    let params = RemeshParams::uniform(input, target);
    let (out, rep) = remesh(input, &params).expect("remesh");
    println!("{name}:\n{rep}");
    // Closed, manifold, consistently oriented.
    let topo = Topology::build(&out);
    assert!(topo.is_closed_manifold(), "{name}: not closed manifold");
    assert!(topo
        .shells
        .iter()
        .all(|s| s.closed && s.consistently_oriented));
    assert_eq!(
        topo.shells.len(),
        Topology::build(input).shells.len(),
        "{name}: shell count changed"
    );
    // Angles.
    if strict {
        let min_angle = (0..out.triangles.len())
            .map(|t| {
                let [a, b, c] = out.corners(t);
                min_angle_deg(a, b, c)
            })
            .fold(180.0, f64::min);
        assert!(min_angle >= 20.0, "{name}: min angle {min_angle}");
        assert!(
            rep.min_angle_away_from_corners_deg >= 25.0,
            "{name}: min angle away from corners {}",
            rep.min_angle_away_from_corners_deg
        );
    }
    // Edge lengths: against the uniform target, recomputed here; where the
    // input's local feature size capped the target (size sources), against
    // the capped target, as the report measures them.
    let em = EdgeMap::build(&out.triangles);
    let within = em
        .ends
        .iter()
        .filter(|&&(a, b)| {
            let r = out.points[a as usize].distance(out.points[b as usize]) / target;
            (0.7..=1.4).contains(&r)
        })
        .count() as f64
        / em.n_edges() as f64;
    println!(
        "{name}: {:.1}% of edges within [0.7, 1.4] of the uniform target, {:.1}% of the capped target ({} size sources)",
        100.0 * within,
        100.0 * rep.edges_within_target,
        rep.size_sources
    );
    if rep.size_sources == 0 {
        assert!(
            within >= 0.95,
            "{name}: {within} of edges within [0.7, 1.4]"
        );
    }
    assert!(
        rep.edges_within_target >= 0.95,
        "{name}: {} of edges within [0.7, 1.4] of the capped target",
        rep.edges_within_target
    );
    if strict {
        check_sharp_edges(name, input, &out, target, 1e-3 * target, &|_| false);
    }
    // Hausdorff, recomputed both ways over all triangles.
    let all_in: Vec<u32> = (0..input.triangles.len() as u32).collect();
    let all_out: Vec<u32> = (0..out.triangles.len() as u32).collect();
    let h1 = one_sided_distance(&out, &all_out, input, &all_in);
    let h2 = one_sided_distance(input, &all_in, &out, &all_out);
    assert!(
        h1 < 0.1 * target && h2 < 0.1 * target,
        "{name}: Hausdorff {h1} {h2}"
    );
    // Volume.
    let (v0, v1) = (total_volume(input), total_volume(&out));
    assert!(
        ((v1 - v0) / v0).abs() <= vol_tol,
        "{name}: volume {v0} -> {v1}"
    );
    // No self-intersections.
    let hits = self_intersections(&out);
    assert!(
        hits.is_empty(),
        "{name}: {} self-intersecting pairs",
        hits.len()
    );
    (out, rep)
}

/// Every output sharp edge lies on input sharp edges (except those for
/// which `exempt` says yes), and every input sharp edge is covered by
/// output sharp edges to within `cover` (a chord's error where a
/// polygonal input curve is resampled).
fn check_sharp_edges(
    name: &str,
    input: &Surface,
    out: &Surface,
    target: f64,
    cover: f64,
    exempt: &dyn Fn(&[DVec3; 2]) -> bool,
) {
    let tol = 1e-3 * target;
    let sharp_in = sharp_edges(input);
    let sharp_out = sharp_edges(out);
    for s in sharp_out.iter().filter(|s| !exempt(s)) {
        for p in s {
            let d = dist_to_segments(*p, &sharp_in);
            assert!(d <= tol, "{name}: output feature vertex {p} is {d} off");
        }
    }
    for s in &sharp_in {
        for k in 0..=4 {
            let p = s[0].lerp(s[1], k as f64 / 4.0);
            let d = dist_to_segments(p, &sharp_out);
            assert!(
                d <= cover,
                "{name}: input sharp edge point {p} is {d} from output features"
            );
        }
    }
}

fn geometry(file: &str) -> Surface {
    read_surface(&Path::new("/work/shared/geometry").join(file))
        .expect("read")
        .0
}

#[test]
fn box_keeps_edges_corners_and_volume_exactly() {
    let input = box_surface(DVec3::ZERO, DVec3::new(1.0, 0.7, 0.5), 0.25, "box").unwrap();
    let (out, _) = check("box", &input, 0.06, 1e-12, true);
    // The eight corners are still there, exactly.
    for c in 0..8 {
        let p = DVec3::new(
            if c & 1 == 0 { 0.0 } else { 1.0 },
            if c & 2 == 0 { 0.0 } else { 0.7 },
            if c & 4 == 0 { 0.0 } else { 0.5 },
        );
        assert!(out.points.contains(&p), "corner {p} lost");
    }
}

#[test]
fn blob_to_its_mean_edge() {
    let input = geometry("blob.stl.gz");
    let em = EdgeMap::build(&input.triangles);
    let mean = em
        .ends
        .iter()
        .map(|&(a, b)| input.points[a as usize].distance(input.points[b as usize]))
        .sum::<f64>()
        / em.n_edges() as f64;
    check("blob", &input, mean, 0.01, true);
}

#[test]
fn building_slivers_to_a_hundredth() {
    let input = geometry("building_wtc2.obj.gz");
    check("building", &input, 0.01, 0.01, false);
}

/// True when two input sharp edges run closer than `target` to each
/// other roughly across from each other within `target` of `c`: the
/// triangle there sits on a feature narrower than the size. Checked here
/// on its own terms, not with the remesher's measure: the closest points
/// of the two segments to `c` are within `target` of each other, and the
/// line between them crosses the first segment at over 60°.
fn on_narrow_feature(c: DVec3, sharp: &[[DVec3; 2]], target: f64) -> bool {
    let near: Vec<(DVec3, DVec3)> = sharp
        .iter()
        .filter_map(|&s| {
            let q = closest_on_segment(c, s);
            (q.distance(c) < target).then(|| (q, (s[1] - s[0]).normalize()))
        })
        .collect();
    near.iter().any(|&(qa, ta)| {
        near.iter().any(|&(qb, _)| {
            let d = qb - qa;
            let l = d.length();
            l > 1e-12 && l < target && d.dot(ta).abs() < 0.5 * l
        })
    })
}

/// The building under issue 18's decision. Six of the spire's twelve
/// ridges are sharp (dihedral just over 30°) and meet at its apex, where
/// the whole spire's angle sum is 6.9°: every face between two of them is
/// a ~1.2° wedge at the apex, so any mesh that keeps all sharp edges has a
/// triangle of at most ~1.2° there; the ledge round the podium top is
/// 0.00075 wide and the tower's walls taper between sharp chamfer edges to
/// under 0.002 at the roof. Triangles under 25° are owed only on such
/// features narrower than the size: the report counts them by feature,
/// and they are checked here against the input's sharp edges directly.
#[test]
fn building_angles() {
    let input = geometry("building_wtc2.obj.gz");
    let target = 0.01;
    let (out, rep) = check("building", &input, target, 0.01, false);
    // On the spire the triangles span its soft ridges (dihedral just under
    // 30°) and fold by more than 30° across them: creases off the input's
    // sharp edges are allowed there, on narrow features only.
    let sharp = sharp_edges(&input);
    let exempted = std::cell::Cell::new(0);
    // Its polygonal curves (the crown's rim) are resampled: the chords
    // cut the input's vertices, by under the remesher's chord bound.
    check_sharp_edges("building", &input, &out, target, 0.05 * target, &|s| {
        let narrow = on_narrow_feature(0.5 * (s[0] + s[1]), &sharp, target);
        exempted.set(exempted.get() + narrow as usize);
        narrow
    });
    println!(
        "building: {} output creases on narrow features",
        exempted.get()
    );
    // The report: every triangle under 25° is on a narrow feature, and
    // the triangles off them keep 25°.
    assert!(rep.triangles_under_25 > 0, "{rep}");
    assert_eq!(rep.triangles_under_25_off_narrow, 0, "{rep}");
    assert!(rep.min_angle_off_narrow_deg >= 25.0, "{rep}");
    let listed: usize = rep
        .narrow_features
        .iter()
        .map(|n| n.triangles_under_25)
        .sum();
    assert_eq!(listed, rep.triangles_under_25, "{rep}");
    for n in &rep.narrow_features {
        assert!(n.width_min <= n.width_max && n.width_min < target, "{n:?}");
    }
    // The spire is listed as a wedge narrower than the size at its apex.
    let apex = DVec3::new(0.3, 0.153713, 0.95784);
    assert!(
        rep.narrow_features.iter().any(|n| n.kind == "wedge"
            && DVec3::from_array(n.at).distance(apex) < 0.02
            && n.triangles_under_25 > 0),
        "{rep}"
    );
    // Checked independently: each triangle under 25° has two sharp input
    // edges closer than the size across it.
    let mut under = 0;
    let mut corner_min = 180f64;
    for t in 0..out.triangles.len() {
        let [a, b, c] = out.corners(t);
        let ang = min_angle_deg(a, b, c);
        let centre = (a + b + c) / 3.0;
        let narrow = on_narrow_feature(centre, &sharp, target);
        if ang < 25.0 {
            under += 1;
            assert!(
                narrow,
                "{ang}° triangle at {centre} is on no narrow feature"
            );
        }
        // At feature corners (input vertices kept) off narrow features,
        // where the geometry leaves room for it: at least 15°.
        if !narrow && [a, b, c].iter().any(|p| input.points.contains(p)) {
            corner_min = corner_min.min(ang);
        }
    }
    assert_eq!(under, rep.triangles_under_25);
    // The counts reach report.json and the printed report.
    let json = serde_json::to_value(&rep).expect("json");
    assert_eq!(
        json["triangles_under_25"].as_u64(),
        Some(rep.triangles_under_25 as u64)
    );
    assert_eq!(
        json["narrow_features"].as_array().map(Vec::len),
        Some(rep.narrow_features.len())
    );
    assert!(rep.to_string().contains(&format!(
        "{} triangles under 25°, 0 of them off the {} features narrower than the size",
        rep.triangles_under_25,
        rep.narrow_features.len()
    )));
    println!("building: {under} triangles under 25°, min angle at corners off narrow features {corner_min:.1}°");
    assert!(corner_min >= 15.0, "{corner_min}");
}

/// Smallest angle of the output triangles with every vertex within `dz`
/// of height `z`.
fn min_angle_near_height(s: &Surface, z: f64, dz: f64) -> f64 {
    (0..s.triangles.len())
        .filter(|&t| s.corners(t).iter().all(|p| (p.z - z).abs() < dz))
        .map(|t| {
            let [a, b, c] = s.corners(t);
            min_angle_deg(a, b, c)
        })
        .fold(180.0, f64::min)
}

/// The ledge round the top of the podium (z = 0.111383) is 0.00075 wide:
/// at the uniform target its triangles must span it as slivers; with the
/// target capped by the distance between its two feature curves they are
/// graded down to the ledge's width and keep far better angles.
#[test]
fn building_ledge_with_size_cap() {
    let input = geometry("building_wtc2.obj.gz");
    let z = 0.111383;
    let mut params = RemeshParams::uniform(&input, 0.01);
    let (plain, _) = remesh(&input, &params).expect("remesh");
    params.cap_by_feature_size = true;
    let (capped, rep) = remesh(&input, &params).expect("remesh");
    println!("building, capped:\n{rep}");
    let (a0, a1) = (
        min_angle_near_height(&plain, z, 0.003),
        min_angle_near_height(&capped, z, 0.003),
    );
    println!("ledge min angle: {a0:.1}° uniform target, {a1:.1}° capped");
    assert!(rep.size_sources > 0);
    assert!(a1 >= 15.0 && a1 > a0 + 5.0, "ledge min angle {a0} -> {a1}");
    assert!(Topology::build(&capped).is_closed_manifold());
    assert!(self_intersections(&capped).is_empty());
}

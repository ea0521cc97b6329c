//! Pyramids over thin hexahedral tops: where a wall quad's outermost layer
//! is thinner than [`QuadParams::min_top_ratio`] of its top, the hexahedral
//! column's top is not split for the cavity (the tetrahedra on each half
//! would see the thin hexahedron's centre far aside, 67.7° on SUBOFF) but
//! carries a pyramid whose apex stands in the cavity, so the tetrahedra
//! meet its four triangles.
//!
//! The layers cannot place the apex alone: the cavity's other side, the
//! kept octants, is known only once the octree is carved. So [`assemble`]
//! emits each such quad's columns as prisms (what they stay where no apex
//! fits), last in the soup, with the hexahedra they would become beside
//! ([`PyramidSites`]), and the pipeline calls [`place`] between the octree
//! and the cavity: each apex rises along the top's normal to
//! [`PyramidParams::height`] of the quad's mean edge, lowered to
//! [`PyramidParams::clearance`] of the free distance along that normal, and
//! lower still (down to [`PyramidParams::min_height`]) until the pyramid
//! is a valid cell that meets no other front triangle, octant face or
//! pyramid beyond their shared vertices and edges and holds no point of
//! theirs (exact predicates), and lies inside the domain planes.
//!
//! [`QuadParams::min_top_ratio`]: super::QuadParams::min_top_ratio
//! [`assemble`]: super::assemble

use super::prism::cell_is_valid_from_face_centres;
use crate::geom::intersect::{triangles_clash_by, triangles_intersect};
use crate::geom::predicates::orient3d;
use crate::geom::triangle::ray_hit;
use crate::geom::{Aabb, Bvh};
use crate::mesh::cells::{CellSoup, NO_PATCH};
use glam::DVec3;
use rayon::prelude::*;

/// The quads that may carry a pyramid, as the layers left them.
#[derive(Clone, Debug, Default)]
pub struct PyramidSites {
    /// The layers' cells from this one on are the sites' prisms, site by
    /// site in order.
    pub first_cell: u32,
    pub sites: Vec<PyramidSite>,
    /// Each site's hexahedra in order, the outermost with its top as one
    /// quad face (no points of its own: ids into the layers' points).
    pub hexes: CellSoup,
}

/// One quad that may carry a pyramid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PyramidSite {
    /// The top quad's point ids, counter-clockwise seen from the cavity
    /// (the hexahedron's outward top face).
    pub quad: [u32; 4],
    /// Indices in the front of the two prisms' top triangles.
    pub tops: [u32; 2],
    /// Its prism cells, and its hexahedra in [`PyramidSites::hexes`].
    pub prisms: u32,
    pub hexes: u32,
}

/// How high the apexes go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PyramidParams {
    /// Apex height over the quad's centre, in mean edges of the quad.
    pub height: f64,
    /// The least height tried, in mean edges; a site with no valid apex
    /// down to it keeps its prisms.
    pub min_height: f64,
    /// Largest height as a fraction of the free distance along the top's
    /// normal to the next front triangle or octant face. Measured on SUBOFF
    /// (height 0.5): 0.3, 0.35, 0.4 and 0.5 gave 60.5°, 61.4°, 59.9° and
    /// 61.8° max non-orthogonality, all on tetrahedron–tetrahedron faces;
    /// a height of 0.3 to 0.4 made thousands of pyramid–tetrahedron faces
    /// over 50° (a flat pyramid's centre is far below its sides' normals),
    /// 0.6 and 0.7 squeezed the tetrahedra above the apexes (66.8°, 68.3°).
    pub clearance: f64,
    /// Least distance from the apex to any other point of the cavity, as
    /// a fraction of the apex height.
    pub point_clearance: f64,
}

impl Default for PyramidParams {
    fn default() -> Self {
        PyramidParams {
            height: 0.5,
            min_height: 0.2,
            clearance: 0.4,
            point_clearance: 0.3,
        }
    }
}

/// What the pyramids must keep clear of besides the front.
pub struct Obstacles<'a> {
    /// Triangles sharing no point with the layers (the kept octants'
    /// exposed faces), by corner positions.
    pub triangles: &'a [[DVec3; 3]],
    /// Whether a point lies strictly inside the domain (its planes).
    pub inside: &'a (dyn Fn(DVec3) -> bool + Sync),
}

/// What [`place`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Placed {
    /// Sites that got a pyramid, and those left as prisms.
    pub pyramids: usize,
    pub prisms: usize,
}

/// Height factor per failed apex.
const LOWER: f64 = 0.8;

/// Puts a pyramid on each of `sites` where one fits (see the module doc):
/// its prisms in `cells` become its hexahedra and a pyramid over a new apex
/// point, and its two top triangles in `front` become the pyramid's four
/// (two in their places, two appended). `front` holds the layers' front
/// first, as [`PyramidSites::tops`] indexes it; `cells` is the layers'
/// soup, its cells from [`PyramidSites::first_cell`] on the sites'.
pub fn place(
    cells: &mut CellSoup,
    front: &mut Vec<[u32; 3]>,
    sites: &PyramidSites,
    obstacles: &Obstacles,
    params: &PyramidParams,
    zone: u32,
) -> Placed {
    if sites.sites.is_empty() {
        return Placed::default();
    }
    let pts = &cells.points;
    let nfr = front.len();
    let mut own = vec![u32::MAX; nfr];
    for (s, site) in sites.sites.iter().enumerate() {
        for &t in &site.tops {
            own[t as usize] = s as u32;
        }
    }
    let boxes: Vec<Aabb> = front
        .iter()
        .map(|t| Aabb::from_points(t.iter().map(|&v| &pts[v as usize])))
        .chain(obstacles.triangles.iter().map(Aabb::from_points))
        .collect();
    let bvh = Bvh::build(&boxes);
    let apexes: Vec<Option<DVec3>> = sites
        .sites
        .par_iter()
        .enumerate()
        .map(|(s, site)| {
            let q = site.quad.map(|v| pts[v as usize]);
            let c = (q[0] + q[1] + q[2] + q[3]) / 4.0;
            let n = newell(&q).normalize_or_zero();
            let e = (0..4).map(|i| q[i].distance(q[(i + 1) % 4])).sum::<f64>() / 4.0;
            if n == DVec3::ZERO {
                return None;
            }
            let reach = 2.0 * params.height * e / params.clearance.max(1e-3);
            let free = bvh
                .ray_cast(c, n, reach, |j, tmax| {
                    let j = j as usize;
                    if j < nfr {
                        if own[j] == s as u32 {
                            return None;
                        }
                        let [a, b, d] = front[j].map(|v| pts[v as usize]);
                        ray_hit(c, n, a, b, d, tmax)
                    } else {
                        let [a, b, d] = obstacles.triangles[j - nfr];
                        ray_hit(c, n, a, b, d, tmax)
                    }
                })
                .map_or(reach, |h| h.1);
            let mut h = (params.height * e).min(params.clearance * free);
            while h >= params.min_height * e {
                let apex = c + n * h;
                let fits = (obstacles.inside)(apex)
                    && pyramid_is_valid(&q, apex)
                    && clear(pts, front, obstacles, &bvh, &own, s, site, apex, h, params);
                if fits {
                    return Some(apex);
                }
                h *= LOWER;
            }
            None
        })
        .collect();
    let mut apexes = apexes;
    drop_clashing_pairs(pts, sites, &mut apexes);

    // The soup from the sites on, rebuilt: hexahedra and pyramid, or the
    // prisms as they were.
    let tail = split_off_cells(cells, sites.first_cell as usize);
    let (mut prism_at, mut hex_at) = (0usize, 0usize);
    let mut placed = Placed::default();
    for (site, apex) in sites.sites.iter().zip(&apexes) {
        let (np, nh) = (site.prisms as usize, site.hexes as usize);
        match apex {
            Some(p) => {
                for c in hex_at..hex_at + nh {
                    push_cell_of(cells, &sites.hexes, c);
                }
                let a = cells.add_point(*p);
                let q = site.quad;
                let base = [q[3], q[2], q[1], q[0]];
                let sides: [[u32; 3]; 4] = std::array::from_fn(|i| [q[i], q[(i + 1) % 4], a]);
                let faces = std::iter::once((&base[..], NO_PATCH))
                    .chain(sides.iter().map(|t| (&t[..], NO_PATCH)));
                cells.add_cell(faces, zone);
                front[site.tops[0] as usize] = sides[0];
                front[site.tops[1] as usize] = sides[1];
                front.extend_from_slice(&sides[2..]);
                placed.pyramids += 1;
            }
            None => {
                for c in prism_at..prism_at + np {
                    push_cell_of(cells, &tail, c);
                }
                placed.prisms += 1;
            }
        }
        prism_at += np;
        hex_at += nh;
    }
    placed
}

/// The Newell normal of a polygon (twice its area vector).
fn newell(q: &[DVec3]) -> DVec3 {
    (0..q.len()).fold(DVec3::ZERO, |s, i| s + q[i].cross(q[(i + 1) % q.len()]))
}

/// The pyramid over quad `q` (outward seen from the apex side) with apex
/// `apex` passes the exact face-pyramid test as checkMesh makes it, and
/// the apex is strictly above both diagonal splits of the base.
fn pyramid_is_valid(q: &[DVec3; 4], apex: DVec3) -> bool {
    let above = [[0, 1, 2], [0, 2, 3], [1, 2, 3], [1, 3, 0]]
        .iter()
        .all(|t| orient3d(q[t[0]], q[t[1]], q[t[2]], apex) > 0.0);
    if !above {
        return false;
    }
    let base = [q[3], q[2], q[1], q[0]];
    let sides: [[DVec3; 3]; 4] = std::array::from_fn(|i| [q[i], q[(i + 1) % 4], apex]);
    let mut faces: Vec<&[DVec3]> = vec![&base[..]];
    faces.extend(sides.iter().map(|t| &t[..]));
    cell_is_valid_from_face_centres(&faces)
}

/// Id of the apex in the exact clash tests (not a point of the soup).
const APEX: u32 = u32::MAX;

/// Whether the pyramid of `site` with apex `apex` (height `h`) keeps clear
/// of every front triangle but the site's own tops and of the obstacles:
/// no clash beyond shared vertices and edges, none of their points inside
/// it or nearer the apex than `point_clearance` of `h`.
#[allow(clippy::too_many_arguments)]
fn clear(
    pts: &[DVec3],
    front: &[[u32; 3]],
    obstacles: &Obstacles,
    bvh: &Bvh,
    own: &[u32],
    s: usize,
    site: &PyramidSite,
    apex: DVec3,
    h: f64,
    params: &PyramidParams,
) -> bool {
    let q = site.quad;
    let sides: [[u32; 3]; 4] = std::array::from_fn(|i| [q[i], q[(i + 1) % 4], APEX]);
    let at = |v: u32| if v == APEX { apex } else { pts[v as usize] };
    let side_pos: [[DVec3; 3]; 4] = sides.map(|t| t.map(at));
    let mut bounds = Aabb::from_points(side_pos.iter().flatten());
    bounds = bounds.union(&Aabb::from_points(
        [apex - DVec3::splat(h), apex + DVec3::splat(h)].iter(),
    ));
    let near = (params.point_clearance * h).powi(2);
    let qp = q.map(at);
    let inside = |x: DVec3| {
        // Strictly inside either split's two tetrahedra under the apex.
        [[0, 1, 2], [0, 2, 3], [1, 2, 3], [1, 3, 0]]
            .iter()
            .any(|t| {
                let (a, b, c) = (qp[t[0]], qp[t[1]], qp[t[2]]);
                orient3d(a, b, c, x) > 0.0
                    && orient3d(a, b, apex, x) < 0.0
                    && orient3d(b, c, apex, x) < 0.0
                    && orient3d(c, a, apex, x) < 0.0
            })
    };
    let nfr = front.len();
    let mut ok = true;
    bvh.query_box(&bounds, |j| {
        if !ok {
            return;
        }
        let j = j as usize;
        if j < nfr {
            if own[j] == s as u32 {
                return;
            }
            let t = front[j];
            for &v in &t {
                if q.contains(&v) {
                    continue;
                }
                let x = pts[v as usize];
                if x.distance_squared(apex) < near || inside(x) {
                    ok = false;
                    return;
                }
            }
            if sides.iter().any(|&u| triangles_clash_by(at, u, t)) {
                ok = false;
            }
        } else {
            let t = obstacles.triangles[j - nfr];
            if t.iter()
                .any(|&x| x.distance_squared(apex) < near || inside(x))
                || side_pos.iter().any(|&u| triangles_intersect(u, t))
            {
                ok = false;
            }
        }
    });
    ok
}

/// Drops the later of every two placed pyramids that clash (exact); a
/// dropped site's own top triangles were already cleared against every
/// pyramid, so one pass in order settles it.
fn drop_clashing_pairs(pts: &[DVec3], sites: &PyramidSites, apexes: &mut [Option<DVec3>]) {
    let n = pts.len() as u32;
    // Apex of site s as point id n + s.
    let at = |v: u32| {
        if v < n {
            pts[v as usize]
        } else {
            apexes[(v - n) as usize].unwrap_or(DVec3::NAN)
        }
    };
    let tris: Vec<(usize, [u32; 3])> = sites
        .sites
        .iter()
        .enumerate()
        .filter(|(s, _)| apexes[*s].is_some())
        .flat_map(|(s, site)| {
            let q = site.quad;
            (0..4).map(move |i| (s, [q[i], q[(i + 1) % 4], n + s as u32]))
        })
        .collect();
    let boxes: Vec<Aabb> = tris
        .iter()
        .map(|(_, t)| Aabb::from_points(t.map(at).iter()))
        .collect();
    let bvh = Bvh::build(&boxes);
    let mut pairs: Vec<(usize, usize)> = (0..tris.len())
        .into_par_iter()
        .flat_map_iter(|i| {
            let mut hits = Vec::new();
            bvh.query_box(&boxes[i], |j| {
                let j = j as usize;
                let (si, sj) = (tris[i].0, tris[j].0);
                if si < sj && triangles_clash_by(at, tris[i].1, tris[j].1) {
                    hits.push((si, sj));
                }
            });
            hits
        })
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    for (a, b) in pairs {
        if apexes[a].is_some() && apexes[b].is_some() {
            apexes[b] = None;
        }
    }
}

/// Takes the cells from `first` on out of `cells` into a soup of their
/// own (no points: its faces keep `cells`' point ids).
fn split_off_cells(cells: &mut CellSoup, first: usize) -> CellSoup {
    let mut tail = CellSoup::new();
    for c in first..cells.n_cells() {
        push_cell_of(&mut tail, cells, c);
    }
    let f0 = cells.cell_start[first] as usize;
    let v0 = cells.face_start[f0] as usize;
    cells.cell_start.truncate(first + 1);
    cells.cell_zone.truncate(first);
    cells.face_start.truncate(f0 + 1);
    cells.face_patch.truncate(f0);
    cells.face_verts.truncate(v0);
    tail
}

/// Adds cell `c` of `from` to `to`, over the same point ids.
fn push_cell_of(to: &mut CellSoup, from: &CellSoup, c: usize) {
    let faces = from
        .cell_faces(c)
        .map(|f| (from.face(f), from.face_patch[f]));
    to.add_cell(faces, from.cell_zone[c]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square wall quad under one layer 0.1 thick: its two prisms
    /// in a soup, the hexahedron beside, the two top triangles as front.
    fn one_site() -> (CellSoup, Vec<[u32; 3]>, PyramidSites) {
        let mut cells = CellSoup::new();
        for z in [0.0, 0.1] {
            for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                cells.add_point(DVec3::new(x, y, z));
            }
        }
        // The column over a base polygon (counter-clockwise seen from
        // above, point `v + 4` over `v`): its base first, on the wall.
        let add = |soup: &mut CellSoup, base: &[u32]| {
            let n = base.len();
            let mut faces: Vec<Vec<u32>> = vec![base.iter().rev().copied().collect()];
            faces.push(base.iter().map(|v| v + 4).collect());
            faces.extend((0..n).map(|i| {
                let (a, b) = (base[i], base[(i + 1) % n]);
                vec![a, b, b + 4, a + 4]
            }));
            soup.add_cell(
                faces
                    .iter()
                    .enumerate()
                    .map(|(i, f)| (&f[..], if i == 0 { 0 } else { NO_PATCH })),
                0,
            );
        };
        add(&mut cells, &[0, 1, 2]);
        add(&mut cells, &[2, 3, 0]);
        let mut hexes = CellSoup::new();
        add(&mut hexes, &[0, 1, 2, 3]);
        let sites = PyramidSites {
            first_cell: 0,
            sites: vec![PyramidSite {
                quad: [4, 5, 6, 7],
                tops: [0, 1],
                prisms: 2,
                hexes: 1,
            }],
            hexes,
        };
        (cells, vec![[4, 5, 6], [4, 6, 7]], sites)
    }

    /// A square octant face over the quad at height `z`, facing down.
    fn lid(z: f64) -> Vec<[DVec3; 3]> {
        let p = |x: f64, y: f64| DVec3::new(x, y, z);
        vec![
            [p(-2.0, -2.0), p(-2.0, 3.0), p(3.0, 3.0)],
            [p(-2.0, -2.0), p(3.0, 3.0), p(3.0, -2.0)],
        ]
    }

    fn run(
        lid_z: f64,
        inside: &(dyn Fn(DVec3) -> bool + Sync),
    ) -> (CellSoup, Vec<[u32; 3]>, Placed) {
        let (mut cells, mut front, sites) = one_site();
        let placed = place_under_lid(&mut cells, &mut front, &sites, lid_z, inside);
        (cells, front, placed)
    }

    /// [`place`] with the default parameters under a [`lid`] at `lid_z`,
    /// inside where `inside` says.
    fn place_under_lid(
        cells: &mut CellSoup,
        front: &mut Vec<[u32; 3]>,
        sites: &PyramidSites,
        lid_z: f64,
        inside: &(dyn Fn(DVec3) -> bool + Sync),
    ) -> Placed {
        let octants = lid(lid_z);
        let obstacles = Obstacles {
            triangles: &octants,
            inside,
        };
        place(
            cells,
            front,
            sites,
            &obstacles,
            &PyramidParams::default(),
            0,
        )
    }

    /// Sum of a cell's outward face area vectors (zero when closed) and
    /// its volume by the divergence theorem.
    fn closure_and_volume(cells: &CellSoup, c: usize) -> (DVec3, f64) {
        let mut area = DVec3::ZERO;
        let mut vol = 0.0;
        for f in cells.cell_faces(c) {
            let v: Vec<DVec3> = cells
                .face(f)
                .iter()
                .map(|&i| cells.points[i as usize])
                .collect();
            for i in 1..v.len() - 1 {
                let a = (v[i] - v[0]).cross(v[i + 1] - v[0]) / 2.0;
                area += a;
                vol += a.dot(v[0] + v[i] + v[i + 1]) / 9.0;
            }
        }
        (area, vol)
    }

    #[test]
    fn a_free_top_gets_a_pyramid_half_its_edge_high() {
        let (cells, front, placed) = run(3.0, &|_| true);
        assert_eq!(
            placed,
            Placed {
                pyramids: 1,
                prisms: 0
            }
        );
        // The hexahedron and the pyramid instead of the two prisms.
        assert_eq!(cells.n_cells(), 2);
        assert_eq!(cells.cell_faces(0).len(), 6);
        assert_eq!(cells.cell_faces(1).len(), 5);
        let apex = cells.points.len() as u32 - 1;
        assert!((cells.points[apex as usize] - DVec3::new(0.5, 0.5, 0.6)).length() < 1e-12);
        // Its four sides are the front, outward (up and away from the quad).
        assert_eq!(front.len(), 4);
        for t in &front {
            assert!(t.contains(&apex));
            let [a, b, c] = t.map(|v| cells.points[v as usize]);
            assert!((b - a).cross(c - a).z > 0.0);
        }
        for c in 0..2 {
            let (area, vol) = closure_and_volume(&cells, c);
            assert!(area.length() < 1e-12 && vol > 0.0, "cell {c}: {area} {vol}");
        }
    }

    #[test]
    fn an_octant_near_lowers_the_apex_and_one_too_near_keeps_the_prisms() {
        // Free distance 0.5 above the top: the apex at 0.4 of it.
        let (cells, _, placed) = run(0.6, &|_| true);
        assert_eq!(placed.pyramids, 1);
        let apex = *cells.points.last().unwrap();
        assert!((apex.z - 0.3).abs() < 1e-12, "{apex}");
        // 0.2 free: at most 0.08 high, under the least height (0.2 edges).
        let (cells, front, placed) = run(0.3, &|_| true);
        assert_eq!(
            placed,
            Placed {
                pyramids: 0,
                prisms: 1
            }
        );
        let (orig, orig_front, _) = one_site();
        assert_eq!(cells.face_verts, orig.face_verts);
        assert_eq!(cells.cell_start, orig.cell_start);
        assert_eq!(cells.points.len(), orig.points.len());
        assert_eq!(front, orig_front);
    }

    #[test]
    fn an_apex_outside_the_domain_or_through_a_front_keeps_the_prisms() {
        // The domain ends under the lowest apex tried (0.2 edges up), and
        // just over it.
        let (_, _, placed) = run(3.0, &|p| p.z < 0.25);
        assert_eq!(placed.prisms, 1);
        let (_, _, placed) = run(3.0, &|p| p.z < 0.35);
        assert_eq!(placed.pyramids, 1);
        // A front triangle leaning over the quad, clear of the normal ray
        // but through the pyramid's sides at every height tried.
        let (mut cells, mut front, sites) = one_site();
        let p = [
            cells.add_point(DVec3::new(0.9, 0.5, 0.12)),
            cells.add_point(DVec3::new(1.6, 0.0, 0.9)),
            cells.add_point(DVec3::new(1.6, 1.0, 0.9)),
        ];
        front.push(p);
        let placed = place_under_lid(&mut cells, &mut front, &sites, 3.0, &|_| true);
        assert_eq!(placed.prisms, 1);
        assert_eq!(front.len(), 3);
    }
}

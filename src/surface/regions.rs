//! The regions of space a (possibly non-manifold, possibly open) surface
//! bounds, found exactly.
//!
//! Every triangle has two sides. Around each edge the triangles are sorted
//! by angle with exact orientation tests; the wedge of space between two
//! angular neighbours joins the side of one that faces it to the side of
//! the other that faces it. Connected sets of sides are the oriented
//! boundary shells. A shell bounds its region either from outside (an
//! outer shell: the region is on its bounded side) or from inside (a hole);
//! the two are told apart, and holes are nested into the innermost outer
//! shell around them, by exact point-in-shell tests (`inside`). What is
//! left is the unbounded outside.
//!
//! Open surfaces: a free edge has a single triangle, whose two sides are
//! then joined to each other across it, so an open sheet has one region on
//! both sides (a baffle) — the region leaks around its free edge, as the
//! fluid would.
//!
//! Precondition for exact answers: triangles meet only at shared edges and
//! vertices (no self-intersections; see the surface diagnostics). Invalid
//! indices, non-finite points, degenerate and duplicate triangles are
//! refused with an error.

use super::edges::EdgeMap;
use super::inside::{on_surface_in, winding_in, InsideError, Winding};
use super::Surface;
use crate::geom::intersect::{segment_triangle, SegTri};
use crate::geom::predicates::{orient2d_dropped, orient3d, sign};
use crate::geom::UnionFind;
use crate::geom::{Aabb, Bvh, DVec3};
use rustc_hash::FxHashMap;
use std::cmp::Ordering;

/// One side of a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Side {
    /// The side the triangle's normal points to (counter-clockwise view).
    Front,
    /// The opposite side.
    Back,
}

impl Side {
    /// The other side.
    pub fn opposite(self) -> Side {
        match self {
            Side::Front => Side::Back,
            Side::Back => Side::Front,
        }
    }

    #[inline]
    fn bit(self) -> usize {
        match self {
            Side::Front => 0,
            Side::Back => 1,
        }
    }
}

/// A connected set of triangle sides: one boundary component of a region.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryShell {
    /// The sides, sorted by triangle; the region lies on each side given.
    pub sides: Vec<(u32, Side)>,
    /// True when the region lies on the bounded side of this shell (its
    /// outer boundary); false for a hole in the region.
    pub outer: bool,
    /// The region this shell bounds.
    pub region: usize,
    /// A point strictly inside the region, next to this shell (verified
    /// exactly: not on the surface, on the region's side).
    pub interior_point: DVec3,
}

/// One region of space bounded by the surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Bounding triangle sides, sorted; `(t, Side::Front)` means the region
    /// lies on the side triangle `t`'s normal points to.
    pub sides: Vec<(u32, Side)>,
    /// False only for the unbounded outside.
    pub bounded: bool,
    /// Enclosed volume: Σ of signed tetrahedron volumes over the sides, each
    /// oriented away from the region ([`region_volume`]). `f64::INFINITY`
    /// for the outside.
    pub volume: f64,
    /// Triangles with both sides in this region (internal baffles, open
    /// sheets), sorted.
    pub baffle_triangles: Vec<u32>,
    /// Indices into [`RegionSet::shells`] of this region's boundary shells.
    pub shells: Vec<usize>,
    /// Number of outer shells strictly around this region (0 for the
    /// outermost bounded regions and the outside).
    pub depth: u32,
    /// A point strictly inside the region, if it has any boundary.
    pub interior_point: Option<DVec3>,
}

/// All regions of a surface. The unbounded outside is always present and
/// is the last region.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionSet {
    pub regions: Vec<Region>,
    pub shells: Vec<BoundaryShell>,
    /// Region of each triangle side: index `2 * t` for the front of `t`,
    /// `2 * t + 1` for its back.
    pub side_region: Vec<u32>,
    /// Boundary shell of each triangle side, indexed like `side_region`.
    pub side_shell: Vec<u32>,
    /// For regions closed by a domain box ([`find_regions_in_box`]): the
    /// surface with the box's triangles and the regions found on it, which
    /// point location needs (the sides above leave the box out).
    pub closure: Option<Box<BoxClosure>>,
}

/// The closed surface behind a [`RegionSet`] found inside a box.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxClosure {
    /// The input's points, then box corners that are not input vertices.
    pub points: Vec<DVec3>,
    /// The input's triangles, then the box's (oriented out of the box).
    pub triangles: Vec<[u32; 3]>,
    /// The regions of the closed surface (same region numbers).
    pub set: RegionSet,
}

impl BoxClosure {
    fn surface(&self) -> Surface {
        Surface::one_patch(self.points.clone(), self.triangles.clone(), "closed")
    }
}

impl RegionSet {
    /// Index of the unbounded outside region.
    pub fn outside(&self) -> usize {
        self.regions.len() - 1
    }

    /// The region on side `side` of triangle `t`.
    pub fn region_of(&self, t: u32, side: Side) -> usize {
        self.side_region[2 * t as usize + side.bit()] as usize
    }

    /// Indices of the bounded regions.
    pub fn bounded(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.regions.len()).filter(|&r| self.regions[r].bounded)
    }
}

/// Why regions could not be found.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum RegionError {
    #[error(
        "triangle {triangle} uses vertex {vertex}, but the surface has only {n_points} points"
    )]
    BadVertexIndex {
        triangle: usize,
        vertex: u32,
        n_points: usize,
    },
    #[error("vertex {0} has a non-finite coordinate")]
    NonFinite(usize),
    #[error(
        "triangle {0} is degenerate (repeated or collinear corners); repair the surface first"
    )]
    Degenerate(usize),
    #[error(
        "triangles {first} and {second} have the same three vertices; remove duplicates first"
    )]
    Duplicate { first: usize, second: usize },
    #[error("could not place a point beside boundary shell {0} (its triangles are crowded by others); the surface may self-intersect")]
    NoInteriorPoint(usize),
    #[error("boundary shell {shell} winds {winding} times around its own region; the surface self-intersects")]
    BadWinding { shell: usize, winding: i32 },
    #[error(transparent)]
    Inside(#[from] InsideError),
    #[error("closing the surface by the domain box: {0}")]
    Closure(#[from] super::closure::ClosureError),
}

/// Signed volume of the tetrahedron from the origin to triangle `abc`,
/// positive when the origin is on the triangle's back side.
#[inline]
pub fn tet_volume(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    a.dot(b.cross(c)) / 6.0
}

/// Splits space into the regions `surface` bounds.
///
/// Returns every bounded region and, last, the outside, with each region's
/// bounding sides, volume and baffles. Errors on invalid indices, non-finite
/// coordinates, degenerate or duplicate triangles. Precondition: no
/// self-intersections (triangles meet only at shared edges and vertices).
pub fn find_regions(surface: &Surface) -> Result<RegionSet, RegionError> {
    validate(surface)?;
    regions_of_valid(surface)
}

/// [`find_regions`] on a surface already validated.
fn regions_of_valid(surface: &Surface) -> Result<RegionSet, RegionError> {
    let n_tri = surface.triangles.len();
    let edges = EdgeMap::build(&surface.triangles);
    let mut uf = UnionFind::new(2 * n_tri);
    for e in 0..edges.n_edges() {
        let order = sorted_around_edge(surface, &edges, e);
        // The wedge between neighbours k and k+1 (cyclically) is bounded by
        // the side of k facing increasing angle and the side of k+1 facing
        // decreasing angle. A lone triangle (free edge) faces itself.
        for k in 0..order.len() {
            let (t0, fwd0) = order[k];
            let (t1, fwd1) = order[(k + 1) % order.len()];
            uf.union(
                side_id(t0, plus_side(fwd0)),
                side_id(t1, plus_side(fwd1).opposite()),
            );
        }
    }

    // Components of sides, numbered by their smallest side.
    let mut comp_of_root = vec![u32::MAX; 2 * n_tri];
    let mut shell_sides: Vec<Vec<(u32, Side)>> = vec![];
    let mut side_shell = vec![0u32; 2 * n_tri];
    for (s, shell_of) in side_shell.iter_mut().enumerate() {
        let r = uf.find(s);
        if comp_of_root[r] == u32::MAX {
            comp_of_root[r] = shell_sides.len() as u32;
            shell_sides.push(vec![]);
        }
        let side = if s % 2 == 0 { Side::Front } else { Side::Back };
        *shell_of = comp_of_root[r];
        shell_sides[comp_of_root[r] as usize].push(((s / 2) as u32, side));
    }

    let all_boxes: Vec<Aabb> = (0..n_tri)
        .map(|t| Aabb::from_points(&surface.corners(t)))
        .collect();
    let all = Bvh::build(&all_boxes);
    let shell_bounds: Vec<Aabb> = shell_sides
        .iter()
        .map(|sides| {
            sides
                .iter()
                .fold(Aabb::EMPTY, |b, &(t, _)| b.union(&all_boxes[t as usize]))
        })
        .collect();
    let wind = |sh: usize, p: DVec3| -> Result<Winding, InsideError> {
        winding_in(surface, &all, &shell_bounds[sh], p, |t| {
            shell_member(&side_shell, sh as u32, t)
        })
    };

    let n_shells = shell_sides.len();
    let mut points = Vec::with_capacity(n_shells);
    let mut outer = Vec::with_capacity(n_shells);
    for (i, sides) in shell_sides.iter().enumerate() {
        let y = interior_point(surface, &all, sides).ok_or(RegionError::NoInteriorPoint(i))?;
        // The shell's winding is constant on its region: 1 when the region
        // is on its bounded side, 0 when the region is outside it.
        match wind(i, y)? {
            Winding::Number(1) => outer.push(true),
            Winding::Number(0) => outer.push(false),
            Winding::Number(w) => {
                return Err(RegionError::BadWinding {
                    shell: i,
                    winding: w,
                })
            }
            Winding::OnSurface => return Err(RegionError::NoInteriorPoint(i)),
        }
        points.push(y);
    }

    // Bounded regions, one per outer shell; depth = outer shells around it.
    let outer_ids: Vec<usize> = (0..n_shells).filter(|&i| outer[i]).collect();
    let encloses =
        |o: usize, p: DVec3| -> Result<bool, RegionError> { Ok(wind(o, p)? == Winding::Number(1)) };
    let mut depth = vec![0u32; n_shells];
    for &i in &outer_ids {
        for &j in &outer_ids {
            if i != j && encloses(j, points[i])? {
                depth[i] += 1;
            }
        }
    }
    let n_regions = outer_ids.len() + 1;
    let outside = outer_ids.len();
    let mut region_of_shell = vec![outside; n_shells];
    for (r, &i) in outer_ids.iter().enumerate() {
        region_of_shell[i] = r;
    }
    for i in (0..n_shells).filter(|&i| !outer[i]) {
        // A hole belongs to the innermost outer shell around it.
        let mut best: Option<usize> = None;
        for (r, &o) in outer_ids.iter().enumerate() {
            if encloses(o, points[i])? && best.is_none_or(|b| depth[outer_ids[b]] < depth[o]) {
                best = Some(r);
            }
        }
        region_of_shell[i] = best.unwrap_or(outside);
    }

    let mut regions: Vec<Region> = (0..n_regions)
        .map(|r| Region {
            sides: vec![],
            bounded: r != outside,
            volume: 0.0,
            baffle_triangles: vec![],
            shells: vec![],
            depth: if r == outside { 0 } else { depth[outer_ids[r]] },
            interior_point: None,
        })
        .collect();
    let mut side_region = vec![0u32; 2 * n_tri];
    let mut out_shells = Vec::with_capacity(n_shells);
    for (i, sides) in shell_sides.into_iter().enumerate() {
        let r = region_of_shell[i];
        for &(t, s) in &sides {
            side_region[side_id(t, s)] = r as u32;
        }
        let reg = &mut regions[r];
        reg.shells.push(i);
        reg.sides.extend_from_slice(&sides);
        if outer[i] || reg.interior_point.is_none() {
            reg.interior_point = Some(points[i]);
        }
        out_shells.push(BoundaryShell {
            sides,
            outer: outer[i],
            region: r,
            interior_point: points[i],
        });
    }
    for (r, reg) in regions.iter_mut().enumerate() {
        reg.sides.sort_unstable();
        reg.baffle_triangles = reg
            .sides
            .windows(2)
            .filter(|w| w[0].0 == w[1].0)
            .map(|w| w[0].0)
            .collect();
        reg.volume = if reg.bounded {
            region_volume(surface, &reg.sides)
        } else {
            f64::INFINITY
        };
        debug_assert!(reg
            .sides
            .iter()
            .all(|&(t, s)| side_region[side_id(t, s)] as usize == r));
    }
    Ok(RegionSet {
        regions,
        shells: out_shells,
        side_region,
        side_shell,
        closure: None,
    })
}

/// Splits the closed box `[lo, hi]` into the regions `surface` bounds
/// inside it, the box's faces closing every sheet whose open edges lie on
/// them (interface sheets between layers of a multi-region case, a
/// hemisphere on the ground). The surface must lie in the closed box.
///
/// The regions are those of the surface closed by the box's triangles
/// ([`super::closure::close_by_box`]); the sides, shells and triangle
/// indices returned refer to `surface` alone (the box's sides are left
/// out), volumes are those of the closed regions. The outside, last, is
/// the space outside the box; every region inside the box is bounded.
pub fn find_regions_in_box(
    surface: &Surface,
    lo: DVec3,
    hi: DVec3,
) -> Result<RegionSet, RegionError> {
    validate(surface)?;
    let closed = super::closure::close_by_box(surface, lo, hi)?;
    // The box's triangles are non-degenerate (spade's faces) and none
    // repeats a surface triangle (those are left out).
    let full = regions_of_valid(&closed)?;
    let n = surface.triangles.len();
    let keep = |sides: &[(u32, Side)]| -> Vec<(u32, Side)> {
        sides
            .iter()
            .copied()
            .filter(|&(t, _)| (t as usize) < n)
            .collect()
    };
    let mut set = RegionSet {
        regions: full
            .regions
            .iter()
            .map(|r| {
                let sides = keep(&r.sides);
                Region {
                    baffle_triangles: r
                        .baffle_triangles
                        .iter()
                        .copied()
                        .filter(|&t| (t as usize) < n)
                        .collect(),
                    sides,
                    ..r.clone()
                }
            })
            .collect(),
        shells: full
            .shells
            .iter()
            .map(|sh| BoundaryShell {
                sides: keep(&sh.sides),
                ..sh.clone()
            })
            .collect(),
        side_region: full.side_region[..2 * n].to_vec(),
        side_shell: full.side_shell[..2 * n].to_vec(),
        closure: None,
    };
    set.closure = Some(Box::new(BoxClosure {
        points: closed.points,
        triangles: closed.triangles,
        set: full,
    }));
    Ok(set)
}

/// Triangle `t` as a member of shell `sh`, oriented away from the shell's
/// region: +1 when its back side is in the shell (keeps its orientation),
/// -1 for its front, 0 for both (a baffle: its two sides cancel).
#[inline]
fn shell_member(side_shell: &[u32], sh: u32, t: u32) -> Option<(u32, i32)> {
    let front = side_shell[2 * t as usize] == sh;
    let back = side_shell[2 * t as usize + 1] == sh;
    (front || back).then_some((t, back as i32 - front as i32))
}

/// Volume enclosed by `sides`, each oriented away from the region: the sum
/// of signed tetrahedra from the centre of the sides' bounding box (the
/// formula `topology` uses for shells; the centre keeps round-off small far
/// from the origin). Exact for any reference point on a closed set of sides.
pub fn region_volume(surface: &Surface, sides: &[(u32, Side)]) -> f64 {
    let mut bb = Aabb::EMPTY;
    for &(t, _) in sides {
        for p in surface.corners(t as usize) {
            bb.grow(p);
        }
    }
    let o = bb.center();
    let mut volume = 0.0;
    for &(t, s) in sides {
        let [a, b, c] = surface.corners(t as usize).map(|p| p - o);
        match s {
            Side::Back => volume += tet_volume(a, b, c),
            Side::Front => volume -= tet_volume(a, b, c),
        }
    }
    volume
}

/// Answers "which region is this point in" for many points.
#[derive(Clone, Debug)]
pub struct RegionLocator {
    all: Bvh,
    side_shell: Vec<u32>,
    /// (region, its outer shell, depth, the shell's bounds).
    outer: Vec<(usize, u32, u32, Aabb)>,
    outside: usize,
    /// The surface closed by the box, located in instead of the caller's.
    closed: Option<Surface>,
}

impl RegionLocator {
    /// Prepares point location in `set`, which must come from `surface`.
    pub fn new(set: &RegionSet, surface: &Surface) -> RegionLocator {
        if let Some(c) = &set.closure {
            let closed = c.surface();
            let mut l = RegionLocator::new(&c.set, &closed);
            l.closed = Some(closed);
            return l;
        }
        let boxes: Vec<Aabb> = (0..surface.triangles.len())
            .map(|t| Aabb::from_points(&surface.corners(t)))
            .collect();
        let outer = set
            .shells
            .iter()
            .enumerate()
            .filter(|(_, s)| s.outer)
            .map(|(i, s)| {
                let bounds = s
                    .sides
                    .iter()
                    .fold(Aabb::EMPTY, |b, &(t, _)| b.union(&boxes[t as usize]));
                (s.region, i as u32, set.regions[s.region].depth, bounds)
            })
            .collect();
        RegionLocator {
            all: Bvh::build(&boxes),
            side_shell: set.side_shell.clone(),
            outer,
            outside: set.outside(),
            closed: None,
        }
    }

    /// The region containing `p`, exactly; `None` when `p` is on the surface.
    pub fn locate(&self, surface: &Surface, p: DVec3) -> Result<Option<usize>, RegionError> {
        let surface = self.closed.as_ref().unwrap_or(surface);
        if on_surface_in(surface, &self.all, p, |t| Some((t, 1))) {
            return Ok(None);
        }
        // The innermost outer shell around `p` bounds its region.
        let mut best: Option<(usize, u32)> = None;
        for &(r, sh, d, ref bounds) in &self.outer {
            if best.is_some_and(|(_, bd)| bd >= d) {
                continue;
            }
            let w = winding_in(surface, &self.all, bounds, p, |t| {
                shell_member(&self.side_shell, sh, t)
            })?;
            if w == Winding::Number(1) {
                best = Some((r, d));
            }
        }
        Ok(Some(best.map_or(self.outside, |(r, _)| r)))
    }
}

/// The region of `set` containing `p`, exactly; `None` on the surface.
/// Builds a [`RegionLocator`]; keep one for many points.
pub fn locate(set: &RegionSet, surface: &Surface, p: DVec3) -> Result<Option<usize>, RegionError> {
    RegionLocator::new(set, surface).locate(surface, p)
}

#[inline]
fn side_id(t: u32, s: Side) -> usize {
    2 * t as usize + s.bit()
}

/// The side of a triangle facing increasing angle about its edge `lo → hi`:
/// the front when the triangle runs along the edge forward, since its normal
/// is then `(hi - lo) × (opposite - lo)`, the right-handed turning direction.
#[inline]
fn plus_side(forward: bool) -> Side {
    if forward {
        Side::Front
    } else {
        Side::Back
    }
}

/// Checks indices, finiteness, non-degeneracy (exactly) and uniqueness of
/// every triangle. Coincident triangles would tie in the angular order
/// around each of their edges, and no tie-break keeps the sheet between
/// them consistent, so they are refused here.
fn validate(surface: &Surface) -> Result<(), RegionError> {
    if let Some(i) = surface.points.iter().position(|p| !p.is_finite()) {
        return Err(RegionError::NonFinite(i));
    }
    let n = surface.points.len();
    for (ti, tri) in surface.triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| v as usize >= n) {
            return Err(RegionError::BadVertexIndex {
                triangle: ti,
                vertex: v,
                n_points: n,
            });
        }
        let [a, b, c] = surface.corners(ti);
        if (0..3).all(|k| orient2d_dropped(a, b, c, k) == 0.0) {
            return Err(RegionError::Degenerate(ti));
        }
    }
    let mut seen: FxHashMap<[u32; 3], usize> = FxHashMap::default();
    seen.reserve(surface.triangles.len());
    for (ti, tri) in surface.triangles.iter().enumerate() {
        let mut key = *tri;
        key.sort_unstable();
        if let Some(&first) = seen.get(&key) {
            return Err(RegionError::Duplicate { first, second: ti });
        }
        seen.insert(key, ti);
    }
    Ok(())
}

/// The uses of edge `e` as `(triangle, forward)`, sorted by the angle of
/// their half-planes about the axis `lo → hi` (right-handed), exactly.
fn sorted_around_edge(surface: &Surface, edges: &EdgeMap, e: usize) -> Vec<(u32, bool)> {
    let (lo, hi) = edges.ends[e];
    let a = surface.points[lo as usize];
    let b = surface.points[hi as usize];
    let uses = edges.uses_of(e);
    if uses.len() <= 2 {
        // One or two half-planes have a single cyclic order.
        return uses.iter().map(|u| (u.triangle, u.forward)).collect();
    }
    let apex = |t: u32| -> DVec3 {
        let tri = surface.triangles[t as usize];
        let v = *tri
            .iter()
            .find(|&&v| v != lo && v != hi)
            .expect("validated triangle");
        surface.points[v as usize]
    };
    let ref_apex = apex(uses[0].triangle);
    // A projection in which the reference triangle is not degenerate, to
    // tell half-planes at angle 0 from those at π exactly.
    let drop = (0..3)
        .find(|&k| orient2d_dropped(a, b, ref_apex, k) != 0.0)
        .expect("validated triangle");
    let ref_sign = sign(orient2d_dropped(a, b, ref_apex, drop));
    // Class: 0 = the reference half-plane, 1 = (0, π), 2 = π, 3 = (π, 2π).
    let mut items: Vec<(u8, DVec3, u32, bool)> = uses
        .iter()
        .map(|u| {
            let o = apex(u.triangle);
            let s = sign(orient3d(a, b, ref_apex, o));
            let class = match s {
                1 => 1,
                -1 => 3,
                _ if sign(orient2d_dropped(a, b, o, drop)) == ref_sign => 0,
                _ => 2,
            };
            (class, o, u.triangle, u.forward)
        })
        .collect();
    items.sort_by(|x, y| {
        x.0.cmp(&y.0).then_with(|| {
            if x.0 % 2 == 1 {
                // Within an open half-turn the angle difference is below π,
                // so its sign is the orientation of the two apexes.
                match sign(orient3d(a, b, x.1, y.1)) {
                    1 => Ordering::Less,
                    -1 => Ordering::Greater,
                    _ => x.2.cmp(&y.2),
                }
            } else {
                x.2.cmp(&y.2)
            }
        })
    });
    items.into_iter().map(|(_, _, t, f)| (t, f)).collect()
}

/// A point strictly inside the region beside `sides`, verified exactly: a
/// short segment through a triangle's interior that crosses that triangle
/// properly and meets no other triangle has its region-side end in the
/// region. Tries shorter segments, then other triangles.
fn interior_point(surface: &Surface, all: &Bvh, sides: &[(u32, Side)]) -> Option<DVec3> {
    // Try the best-shaped triangles first: the segment stays clear of
    // neighbours more easily.
    let mut order: Vec<(f64, u32, Side)> = sides
        .iter()
        .map(|&(t, s)| {
            let [a, b, c] = surface.corners(t as usize);
            (-inradius(a, b, c), t, s)
        })
        .collect();
    let by_shape =
        |x: &(f64, u32, Side), y: &(f64, u32, Side)| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1));
    const TRIES: usize = 64;
    if order.len() > TRIES {
        order.select_nth_unstable_by(TRIES, by_shape);
        order.truncate(TRIES);
    }
    order.sort_by(by_shape);
    for &(neg_r, t, s) in &order {
        let [a, b, c] = surface.corners(t as usize);
        let n = (b - a).cross(c - a).normalize();
        let towards = if s == Side::Front { n } else { -n };
        let want = if s == Side::Front { 1 } else { -1 };
        // The centroid first, then off-centre points: another sheet may
        // pass through the centroid exactly on symmetric input.
        for w in [
            [4.0, 4.0, 4.0],
            [6.0, 3.0, 3.0],
            [3.0, 6.0, 3.0],
            [3.0, 3.0, 6.0],
        ] {
            let centre = (a * w[0] + b * w[1] + c * w[2]) / 12.0;
            let mut h = 0.5 * -neg_r;
            for _ in 0..8 {
                let y = centre + towards * h;
                let z = centre - towards * h;
                if sign(orient3d(a, b, c, y)) == want
                    && segment_triangle(z, y, a, b, c) == SegTri::Proper
                    && segment_clear(surface, all, z, y, t)
                {
                    return Some(y);
                }
                h *= 0.0625;
            }
        }
    }
    None
}

/// True when segment `zy` meets no triangle other than `skip`.
fn segment_clear(surface: &Surface, all: &Bvh, z: DVec3, y: DVec3, skip: u32) -> bool {
    let mut bb = Aabb::new(z.min(y), z.max(y));
    bb = bb.inflated(1e-12 * bb.diagonal());
    let mut clear = true;
    all.query_box(&bb, |u| {
        if clear && u != skip {
            let [a, b, c] = surface.corners(u as usize);
            clear = segment_triangle(z, y, a, b, c) == SegTri::Disjoint;
        }
    });
    clear
}

fn inradius(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let area2 = (b - a).cross(c - a).length();
    let perimeter = (b - a).length() + (c - b).length() + (a - c).length();
    area2 / perimeter
}

#[cfg(test)]
mod tests {
    use super::*;

    fn surface(points: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Surface {
        Surface::one_patch(points, triangles, "wall")
    }

    fn tetra(offset: DVec3, scale: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = vec![
            offset,
            offset + DVec3::X * scale,
            offset + DVec3::Y * scale,
            offset + DVec3::Z * scale,
        ];
        (p, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    }

    #[test]
    fn tetrahedron_has_one_bounded_region() {
        let (p, t) = tetra(DVec3::ZERO, 1.0);
        let s = surface(p, t);
        let set = find_regions(&s).unwrap();
        assert_eq!(set.regions.len(), 2);
        let inside = &set.regions[0];
        assert!(inside.bounded);
        assert!((inside.volume - 1.0 / 6.0).abs() < 1e-15);
        assert!(inside.sides.iter().all(|&(_, s)| s == Side::Back));
        assert!(set.regions[1].sides.iter().all(|&(_, s)| s == Side::Front));
        assert_eq!(locate(&set, &s, DVec3::splat(0.1)).unwrap(), Some(0));
        assert_eq!(locate(&set, &s, DVec3::splat(1.0)).unwrap(), Some(1));
        assert_eq!(locate(&set, &s, DVec3::new(0.1, 0.1, 0.0)).unwrap(), None);
    }

    #[test]
    fn nested_tetrahedra_nest() {
        let (mut p, mut t) = tetra(DVec3::ZERO, 10.0);
        let (p2, t2) = tetra(DVec3::splat(1.0), 1.0);
        t.extend(t2.iter().map(|tr| tr.map(|v| v + 4)));
        p.extend(p2);
        let s = surface(p, t);
        let set = find_regions(&s).unwrap();
        assert_eq!(set.regions.len(), 3);
        let big = 1000.0 / 6.0;
        let small = 1.0 / 6.0;
        let vols: Vec<f64> = set.bounded().map(|r| set.regions[r].volume).collect();
        assert!(vols.iter().any(|v| (v - (big - small)).abs() < 1e-12));
        assert!(vols.iter().any(|v| (v - small).abs() < 1e-15));
        let inner = set.region_of(4, Side::Back);
        assert_eq!(set.regions[inner].depth, 1);
        assert_eq!(locate(&set, &s, DVec3::splat(1.1)).unwrap(), Some(inner));
        let shell_region = set.region_of(4, Side::Front);
        assert_eq!(shell_region, set.region_of(0, Side::Back));
        assert_eq!(
            locate(&set, &s, DVec3::splat(0.5)).unwrap(),
            Some(shell_region)
        );
    }

    #[test]
    fn lone_triangle_is_a_baffle_of_the_outside() {
        let s = surface(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]);
        let set = find_regions(&s).unwrap();
        assert_eq!(set.regions.len(), 1);
        assert_eq!(set.regions[0].baffle_triangles, vec![0]);
        assert!(!set.regions[0].bounded);
    }

    #[test]
    fn duplicate_triangle_is_an_error() {
        let (p, mut t) = tetra(DVec3::ZERO, 1.0);
        t.push(t[0]);
        let s = surface(p, t);
        assert_eq!(
            find_regions(&s),
            Err(RegionError::Duplicate {
                first: 0,
                second: 4
            })
        );
    }

    #[test]
    fn tetrahedra_touching_at_a_vertex_stay_apart() {
        let (mut p, mut t) = tetra(DVec3::ZERO, 1.0);
        // A second tetrahedron sharing only vertex 3 (0, 0, 1).
        let q = [
            DVec3::new(0.0, 0.0, 2.0),
            DVec3::new(1.0, 0.0, 2.0),
            DVec3::new(0.0, 1.0, 2.0),
        ];
        p.extend(q);
        // Vertices (3, 4, 5, 6) with 3 shared: tetra apex at z = 1 below its base.
        t.extend([[3, 4, 5], [3, 5, 6], [3, 6, 4], [4, 6, 5]]);
        let s = surface(p, t);
        let set = find_regions(&s).unwrap();
        assert_eq!(set.regions.len(), 3);
        let vols: Vec<f64> = set.bounded().map(|r| set.regions[r].volume).collect();
        assert!(
            vols.iter().all(|v| (v - 1.0 / 6.0).abs() < 1e-15),
            "{vols:?}"
        );
        assert_eq!(set.regions[set.outside()].shells.len(), 2);
    }

    #[test]
    fn bad_input_is_an_error() {
        let s = surface(vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0], vec![[0, 1, 2]]);
        assert_eq!(find_regions(&s), Err(RegionError::Degenerate(0)));
        let s = surface(vec![DVec3::ZERO, DVec3::X], vec![[0, 1, 2]]);
        assert!(matches!(
            find_regions(&s),
            Err(RegionError::BadVertexIndex { .. })
        ));
        let s = surface(vec![DVec3::ZERO, DVec3::X, DVec3::NAN], vec![[0, 1, 2]]);
        assert_eq!(find_regions(&s), Err(RegionError::NonFinite(2)));
    }
}

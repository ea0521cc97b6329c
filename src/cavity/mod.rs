//! The cavity between the outermost layer front and the kept octants:
//! closed, consistently oriented triangle shells for the tetrahedral mesher.
//!
//! [`extract`] takes the front triangles (outer faces of the last layer, or
//! bare wall triangles), the exposed octant polygons, and optionally the
//! domain planes the cavity may reach; it triangulates the polygons without
//! adding points ([`polygon`]), closes the openings on domain planes with
//! planar caps ([`cap`]), checks the result ([`shell`]), groups the shells
//! into separate cavities ([`nest`]) and returns the shells, their volume, the per-hex face replacements (apply them to a
//! `CellSoup` with [`soup`]) and the caps' patch faces. On a failed check it
//! writes the offending faces as legacy VTK ([`dump`]) when asked to.

pub mod cap;
pub mod close;
pub mod dump;
pub mod nest;
pub mod overlap;
pub mod polygon;
pub mod shell;
pub mod soup;

use std::path::PathBuf;

use glam::DVec3;

pub use cap::{cap_plane, close_chains_on_lines, CapError, DomainPlane};
pub use close::{close_points, ClosePair};
pub use nest::{group_regions, NestError, Region};
pub use polygon::{triangulate_polygon, PolygonError};
pub use shell::{check_shells, EdgeFault, Shell, ShellFaults};
pub use soup::{apply_splits, octant_faces_from_soup, replace_faces, split_soup_faces, SoupError};

use rustc_hash::FxHashMap;

use crate::surface::edges::EdgeMap;

/// One exposed face of a kept octant: a planar polygon (a quad, possibly
/// with hanging points on its edges) whose right-hand normal points out of
/// the kept octree, into the cavity.
#[derive(Clone, Debug, PartialEq)]
pub struct OctantFace {
    pub verts: Vec<u32>,
    /// The hex cell that owns the face.
    pub cell: u32,
}

/// What the cavity is built from. All ids index `points`.
#[derive(Clone, Copy, Debug)]
pub struct CavityInput<'a> {
    pub points: &'a [DVec3],
    /// Front triangles, normals pointing into the cavity.
    pub front: &'a [[u32; 3]],
    pub octant_faces: &'a [OctantFace],
    /// Domain planes the cavity may be open toward (empty if none).
    pub planes: &'a [DomainPlane],
}

/// Where a cavity boundary triangle came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TriOrigin {
    /// Index into `CavityInput::front`.
    Front(u32),
    /// Index into `CavityInput::octant_faces`.
    Octant(u32),
    /// Index into `CavityInput::planes`.
    Cap(u32),
}

impl TriOrigin {
    /// The source as a small number: 0 front, 1 octant face, 2 cap.
    pub fn source(&self) -> u8 {
        match self {
            TriOrigin::Front(_) => 0,
            TriOrigin::Octant(_) => 1,
            TriOrigin::Cap(_) => 2,
        }
    }
}

/// The triangles that replace one exposed octant polygon.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceSplit {
    /// Index into `CavityInput::octant_faces`.
    pub face: u32,
    pub cell: u32,
    /// Oriented as the polygon: out of the hex, into the cavity. The
    /// tetrahedra see them reversed.
    pub triangles: Vec<[u32; 3]>,
}

/// The cap of the cavity on one domain plane.
#[derive(Clone, Debug, PartialEq)]
pub struct Cap {
    /// Index into `CavityInput::planes`.
    pub plane: u32,
    pub patch: u32,
    /// Oriented out of the domain: the boundary faces of the plane's patch.
    pub patch_faces: Vec<[u32; 3]>,
}

/// The checked cavity boundary.
#[derive(Clone, Debug, PartialEq)]
pub struct Cavity {
    /// Every boundary triangle, normals into the cavity: the front as
    /// given, then the octant polygons' triangles, then the caps'.
    pub triangles: Vec<[u32; 3]>,
    pub origin: Vec<TriOrigin>,
    /// Connected shells (indices into `triangles`).
    pub shells: Vec<Shell>,
    /// Shells grouped into separate cavities (each can be filled alone).
    pub regions: Vec<Region>,
    /// Per exposed octant face, its triangles, in input order.
    pub splits: Vec<FaceSplit>,
    /// One per plane that the cavity reaches.
    pub caps: Vec<Cap>,
    /// Volume enclosed by all shells together (for mass conservation).
    pub volume: f64,
    /// Points added inside the caps, with ids from `CavityInput::points.len()`
    /// on: the caller appends them to its points in this order.
    pub new_points: Vec<DVec3>,
}

impl Cavity {
    /// What the cavity holds, for the stage's progress line.
    pub fn describe(&self) -> String {
        let (n, shells) = (self.triangles.len(), self.shells.len());
        format!(
            "{n} triangles in {shells} shells, volume {:.4e}",
            self.volume
        )
    }

    /// The splits grouped by hex cell: `(cell, indices into splits)`, by
    /// ascending cell id.
    pub fn splits_by_cell(&self) -> Vec<(u32, Vec<usize>)> {
        let mut order: Vec<usize> = (0..self.splits.len()).collect();
        order.sort_by_key(|&i| (self.splits[i].cell, i));
        let mut out: Vec<(u32, Vec<usize>)> = Vec::new();
        for i in order {
            let c = self.splits[i].cell;
            match out.last_mut() {
                Some((lc, v)) if *lc == c => v.push(i),
                _ => out.push((c, vec![i])),
            }
        }
        out
    }

    /// Writes the cavity boundary as legacy VTK for ParaView, with the cell
    /// field `flag` = 0 front, 1 octant face, 2 cap.
    pub fn write_vtk(&self, path: &std::path::Path, points: &[DVec3]) -> std::io::Result<()> {
        let flag: Vec<i32> = self.origin.iter().map(|o| o.source() as i32).collect();
        dump::write_vtk(path, points, &self.triangles, &flag)
    }
}

/// Options for [`extract`].
#[derive(Clone, Debug)]
pub struct CavityParams {
    /// Where to write the offending faces (legacy VTK) when the check fails.
    pub dump: Option<PathBuf>,
    /// Which boundary triangles to test exactly for intersection.
    pub intersections: IntersectionCheck,
    /// Refine the caps on domain planes with interior points to about the
    /// median length of their loop edges (see `cap::cap_plane`).
    pub cap_refine: bool,
    /// Two cavity points closer than this times their local size (the
    /// longest cavity edge at them) are an error; 0 turns the check off.
    pub close_ratio: f64,
}

/// Default of `CavityParams::close_ratio`: points a thousandth of the local
/// size apart can only be joined by slivers.
pub const CLOSE_RATIO: f64 = 1e-3;

/// How much of the cavity boundary to test for self-intersection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntersectionCheck {
    /// No test.
    Off,
    /// Front against octant faces and caps, octant faces against caps: what
    /// a carving too close to the front breaks (cheaper than `All`).
    BetweenSources,
    /// Every pair, the front against itself too: layer fronts that cross
    /// each other are caught here too. The default.
    All,
}

impl Default for CavityParams {
    fn default() -> Self {
        CavityParams {
            dump: None,
            intersections: IntersectionCheck::All,
            cap_refine: true,
            close_ratio: CLOSE_RATIO,
        }
    }
}

/// Two cavity boundary triangles that intersect.
#[derive(Clone, Debug, PartialEq)]
pub struct Clash {
    pub triangles: (u32, u32),
    pub origins: (TriOrigin, TriOrigin),
    pub corners: ([DVec3; 3], [DVec3; 3]),
}

/// Why a cavity could not be built.
#[derive(Debug, thiserror::Error)]
pub enum CavityError {
    #[error("{what} {index} uses point {point}, but there are only {n_points} points")]
    NoSuchPoint {
        what: &'static str,
        index: usize,
        point: u32,
        n_points: usize,
    },
    #[error("point {point} used by the cavity is not finite: {coord:?}")]
    NonFinite { point: u32, coord: DVec3 },
    #[error("exposed octant face {face} of hex cell {cell} (vertices {verts:?}): {source}")]
    Polygon {
        face: usize,
        cell: u32,
        verts: Vec<u32>,
        source: PolygonError,
    },
    #[error("cap on domain plane {plane} (axis {axis} = {value}): {source}")]
    Cap {
        plane: usize,
        axis: usize,
        value: f64,
        source: CapError,
    },
    #[error("cavity shells do not nest into regions: {0}")]
    Nest(#[from] NestError),
    #[error("cavity boundary intersects itself: {}{}", clash_list(.clashes), dump_note(.dump))]
    SelfIntersection {
        /// The first clashing pairs found (at most 100).
        clashes: Vec<Clash>,
        /// Hex cells owning the clashing octant faces (ascending).
        cells: Vec<u32>,
        dump: Option<Result<PathBuf, String>>,
    },
    #[error("cavity boundary has points that nearly coincide: {}{}", close_list(.pairs, .points, *.ratio), dump_note(.dump))]
    ClosePoints {
        /// The first pairs found (at most 100), with the origin of a
        /// triangle at each point.
        pairs: Vec<(ClosePair, TriOrigin, TriOrigin)>,
        points: Vec<(DVec3, DVec3)>,
        ratio: f64,
        dump: Option<Result<PathBuf, String>>,
    },
    #[error("cavity boundary holds {} wall triangles from both sides, first at ({:.6}, {:.6}, {:.6}) (layer front triangles {} and {}): a baffle left with no layers on either side pinches the cavity to zero thickness there, which no tetrahedra fill; give the baffle's patch layers on at least one side that fit there (a smaller first height, fewer layers), or close the surface{}", .pairs.len(), .at.x, .at.y, .at.z, .pairs[0].0, .pairs[0].1, dump_note(.dump))]
    TwoSidedWall {
        /// Front triangles over the same three points, in pairs (ascending).
        pairs: Vec<(u32, u32)>,
        /// The centre of the first pair's triangle.
        at: DVec3,
        dump: Option<Result<PathBuf, String>>,
    },
    #[error("cavity boundary is not a set of closed, oriented, manifold shells: {faults}{}", dump_note(.dump))]
    Shells {
        faults: Box<ShellFaults>,
        /// Hex cells owning octant faces at the faults (ascending): removing
        /// or keeping them differently is how a carving fixes a pinch.
        cells: Vec<u32>,
        /// The debug dump written, or why it could not be.
        dump: Option<Result<PathBuf, String>>,
    },
}

fn clash_list(c: &[Clash]) -> String {
    let mut s = format!("{} intersecting pairs (first ones listed)", c.len());
    for k in c.iter().take(10) {
        s += &format!(
            "\n  triangle {} ({}, corners {:?}) meets triangle {} ({}, corners {:?})",
            k.triangles.0,
            origin_name(k.origins.0),
            k.corners.0,
            k.triangles.1,
            origin_name(k.origins.1),
            k.corners.1
        );
    }
    s
}

fn close_list(
    pairs: &[(ClosePair, TriOrigin, TriOrigin)],
    at: &[(DVec3, DVec3)],
    ratio: f64,
) -> String {
    let mut s = format!(
        "{} pairs of points closer than {ratio:e} of the local size (first ones listed)",
        pairs.len()
    );
    for ((c, oa, ob), (pa, _)) in pairs.iter().zip(at).take(10) {
        s += &format!(
            "\n  at {pa:?}: point {} ({}) and point {} ({}) are {:.3e} apart, local size {:.3e}",
            c.points.0,
            origin_name(*oa),
            c.points.1,
            origin_name(*ob),
            c.distance,
            c.local_size
        );
    }
    s
}

/// The stage that made a cavity triangle, in words.
fn origin_name(o: TriOrigin) -> String {
    match o {
        TriOrigin::Front(i) => format!("layer front triangle {i}"),
        TriOrigin::Octant(i) => format!("octant face {i}"),
        TriOrigin::Cap(i) => format!("cap on domain plane {i}"),
    }
}

fn write_dump(
    path: &Option<PathBuf>,
    points: &[DVec3],
    tris: &[[u32; 3]],
    offending: &[u32],
) -> Option<Result<PathBuf, String>> {
    path.as_ref().map(|path| {
        let (t, flag) = dump::with_neighbours(tris, offending);
        dump::write_vtk(path, points, &t, &flag)
            .map(|_| path.clone())
            .map_err(|e| format!("{}: {e}", path.display()))
    })
}

fn dump_note(d: &Option<Result<PathBuf, String>>) -> String {
    match d {
        Some(Ok(p)) => format!(
            "\n  offending faces and neighbours written to {}",
            p.display()
        ),
        Some(Err(e)) => format!("\n  (debug dump failed: {e})"),
        None => String::new(),
    }
}

/// Assembles and checks the cavity boundary: front triangles plus the
/// exposed octant polygons triangulated without new points, plus a cap on
/// every domain plane where the shells are open. Returns the checked shells
/// with their volume, or an error naming every faulty edge and vertex.
/// Precondition: front normals and octant face normals point into the cavity.
pub fn extract(input: &CavityInput, params: &CavityParams) -> Result<Cavity, CavityError> {
    let np = input.points.len();
    let check_ids = |what: &'static str, index: usize, ids: &[u32]| match ids
        .iter()
        .find(|&&v| v as usize >= np)
    {
        Some(&point) => Err(CavityError::NoSuchPoint {
            what,
            index,
            point,
            n_points: np,
        }),
        None => Ok(()),
    };
    for (i, t) in input.front.iter().enumerate() {
        check_ids("front triangle", i, t)?;
    }
    let pairs = two_sided(input.front);
    if let Some(&(a, _)) = pairs.first() {
        let offending: Vec<u32> = pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
        let t = input.front[a as usize];
        return Err(CavityError::TwoSidedWall {
            at: t.iter().map(|&v| input.points[v as usize]).sum::<DVec3>() / 3.0,
            dump: write_dump(&params.dump, input.points, input.front, &offending),
            pairs,
        });
    }
    let mut triangles: Vec<[u32; 3]> = input.front.to_vec();
    let mut origin: Vec<TriOrigin> = (0..input.front.len() as u32)
        .map(TriOrigin::Front)
        .collect();

    let mut splits = Vec::with_capacity(input.octant_faces.len());
    for (i, f) in input.octant_faces.iter().enumerate() {
        check_ids("octant face", i, &f.verts)?;
        let tris =
            triangulate_polygon(input.points, &f.verts).map_err(|source| CavityError::Polygon {
                face: i,
                cell: f.cell,
                verts: f.verts.clone(),
                source,
            })?;
        triangles.extend_from_slice(&tris);
        origin.extend(std::iter::repeat_n(TriOrigin::Octant(i as u32), tris.len()));
        splits.push(FaceSplit {
            face: i as u32,
            cell: f.cell,
            triangles: tris,
        });
    }

    // The input points, then the caps' new points.
    let mut all_points: std::borrow::Cow<[DVec3]> = std::borrow::Cow::Borrowed(input.points);
    let mut caps = Vec::new();
    for (k, plane) in input.planes.iter().enumerate() {
        let cap_err = |source| CavityError::Cap {
            plane: k,
            axis: plane.axis,
            value: plane.value,
            source,
        };
        if plane.axis > 2 {
            return Err(cap_err(CapError::BadAxis(plane.axis)));
        }
        // Open edges are recomputed after each cap: in a corner of the
        // domain, an earlier cap's edges on the shared line close this
        // plane's loops.
        let mut on: Vec<(u32, u32)> = open_edges(&triangles)
            .into_iter()
            .filter(|&(a, b)| {
                plane.contains(all_points[a as usize]) && plane.contains(all_points[b as usize])
            })
            .collect();
        if on.is_empty() {
            continue;
        }
        close_chains_on_lines(&all_points, &mut on, plane, &input.planes[k + 1..])
            .map_err(cap_err)?;
        let refine = params.cap_refine.then(|| {
            let mut lens: Vec<f64> = on
                .iter()
                .map(|&(a, b)| all_points[a as usize].distance(all_points[b as usize]))
                .collect();
            lens.sort_by(f64::total_cmp);
            lens[lens.len() / 2]
        });
        let mesh =
            cap_plane(&all_points, &on, plane, refine, all_points.len() as u32).map_err(cap_err)?;
        all_points.to_mut().extend_from_slice(&mesh.new_points);
        let cap = mesh.triangles;
        triangles.extend_from_slice(&cap);
        origin.extend(std::iter::repeat_n(TriOrigin::Cap(k as u32), cap.len()));
        caps.push(Cap {
            plane: k as u32,
            patch: plane.patch,
            patch_faces: cap.iter().map(|t| [t[0], t[2], t[1]]).collect(),
        });
    }

    match check_shells(&all_points[..], &triangles) {
        Ok(shells) => {
            verify_embedding(
                &all_points[..],
                &triangles,
                &origin,
                input.octant_faces,
                params,
            )?;
            let volume = shells.iter().map(|s| s.volume).sum();
            let regions = group_regions(&all_points[..], &triangles, &shells)?;
            Ok(Cavity {
                triangles,
                origin,
                shells,
                regions,
                splits,
                caps,
                volume,
                new_points: all_points[np..].to_vec(),
            })
        }
        Err(faults) => {
            let dump = write_dump(
                &params.dump,
                &all_points[..],
                &triangles,
                &faults.offending_triangles(),
            );
            let cells = owning_cells(&faults.offending_triangles(), &origin, input.octant_faces);
            Err(CavityError::Shells {
                faults: Box::new(faults),
                cells,
                dump,
            })
        }
    }
}

/// The geometric half of the cavity check, after the topological one
/// (`check_shells`): no two triangles meet except in shared vertices and
/// edges (exact), and no two points nearly coincide. Either fault is an
/// error naming the stages whose faces are involved, with a dump.
fn verify_embedding(
    points: &[DVec3],
    triangles: &[[u32; 3]],
    origin: &[TriOrigin],
    octant_faces: &[OctantFace],
    params: &CavityParams,
) -> Result<(), CavityError> {
    if params.intersections != IntersectionCheck::Off {
        let group: Vec<u8> = origin.iter().map(TriOrigin::source).collect();
        let group =
            (params.intersections == IntersectionCheck::BetweenSources).then_some(group.as_slice());
        let pairs = overlap::find_clashes(points, triangles, group, 100);
        if !pairs.is_empty() {
            let corners = |t: u32| triangles[t as usize].map(|v| points[v as usize]);
            let clashes: Vec<Clash> = pairs
                .iter()
                .map(|&(a, b)| Clash {
                    triangles: (a, b),
                    origins: (origin[a as usize], origin[b as usize]),
                    corners: (corners(a), corners(b)),
                })
                .collect();
            let offending: Vec<u32> = pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
            let dump = write_dump(&params.dump, points, triangles, &offending);
            let cells = owning_cells(&offending, origin, octant_faces);
            return Err(CavityError::SelfIntersection {
                clashes,
                cells,
                dump,
            });
        }
    }
    if params.close_ratio > 0.0 {
        let close = close_points(points, triangles, params.close_ratio, 100);
        if !close.is_empty() {
            // A triangle at each point says which stage made it.
            let mut at: FxHashMap<u32, u32> = FxHashMap::default();
            for c in &close {
                at.insert(c.points.0, u32::MAX);
                at.insert(c.points.1, u32::MAX);
            }
            for (ti, t) in triangles.iter().enumerate() {
                for v in t {
                    if let Some(slot) = at.get_mut(v) {
                        *slot = (*slot).min(ti as u32);
                    }
                }
            }
            let offending: Vec<u32> = at.values().copied().collect();
            let dump = write_dump(&params.dump, points, triangles, &offending);
            return Err(CavityError::ClosePoints {
                pairs: close
                    .iter()
                    .map(|c| {
                        (
                            *c,
                            origin[at[&c.points.0] as usize],
                            origin[at[&c.points.1] as usize],
                        )
                    })
                    .collect(),
                points: close
                    .iter()
                    .map(|c| (points[c.points.0 as usize], points[c.points.1 as usize]))
                    .collect(),
                ratio: params.close_ratio,
                dump,
            });
        }
    }
    Ok(())
}

/// Hex cells owning the octant faces among `tris` (ascending, unique).
/// Pairs of front triangles over the same three points (either way round),
/// ascending. A wall triangle is in the front once per side that has no
/// layers over it; twice means the cavity meets it from both sides, a
/// sheet of zero thickness. (Its edges may still pair up, so the shell
/// check alone would pass a lone such triangle as a flat closed shell.)
fn two_sided(front: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut keys: Vec<([u32; 3], u32)> = front
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut k = *t;
            k.sort_unstable();
            (k, i as u32)
        })
        .collect();
    keys.sort_unstable();
    keys.windows(2)
        .filter(|w| w[0].0 == w[1].0)
        .map(|w| (w[0].1, w[1].1))
        .collect()
}

fn owning_cells(tris: &[u32], origin: &[TriOrigin], faces: &[OctantFace]) -> Vec<u32> {
    let mut cells: Vec<u32> = tris
        .iter()
        .filter_map(|&t| match origin[t as usize] {
            TriOrigin::Octant(f) => Some(faces[f as usize].cell),
            _ => None,
        })
        .collect();
    cells.sort_unstable();
    cells.dedup();
    cells
}

/// Directed edges used by exactly one triangle, as that triangle runs
/// along them.
fn open_edges(tris: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let em = EdgeMap::build(tris);
    let mut out = Vec::new();
    for e in 0..em.ends.len() {
        let (s, t) = (em.start[e] as usize, em.start[e + 1] as usize);
        if t - s == 1 {
            let (lo, hi) = em.ends[e];
            out.push(if em.uses[s].forward {
                (lo, hi)
            } else {
                (hi, lo)
            });
        }
    }
    out
}

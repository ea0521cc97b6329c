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
pub mod dump;
pub mod nest;
pub mod polygon;
pub mod shell;
pub mod soup;

use std::path::PathBuf;

use glam::DVec3;

pub use cap::{cap_plane, close_chains_on_lines, CapError, DomainPlane};
pub use nest::{group_regions, NestError, Region};
pub use polygon::{triangulate_polygon, PolygonError};
pub use shell::{check_shells, EdgeFault, Shell, ShellFaults};
pub use soup::{replace_faces, split_soup_faces, SoupError};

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
}

/// Options for [`extract`].
#[derive(Clone, Debug, Default)]
pub struct CavityParams {
    /// Where to write the offending faces (legacy VTK) when the check fails.
    pub dump: Option<PathBuf>,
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
    #[error("cavity boundary is not a set of closed, oriented, manifold shells: {faults}{}", dump_note(.dump))]
    Shells {
        faults: ShellFaults,
        /// The debug dump written, or why it could not be.
        dump: Option<Result<PathBuf, String>>,
    },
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
                plane.contains(input.points[a as usize]) && plane.contains(input.points[b as usize])
            })
            .collect();
        if on.is_empty() {
            continue;
        }
        close_chains_on_lines(input.points, &mut on, plane, &input.planes[k + 1..])
            .map_err(cap_err)?;
        let cap = cap_plane(input.points, &on, plane).map_err(cap_err)?;
        triangles.extend_from_slice(&cap);
        origin.extend(std::iter::repeat_n(TriOrigin::Cap(k as u32), cap.len()));
        caps.push(Cap {
            plane: k as u32,
            patch: plane.patch,
            patch_faces: cap.iter().map(|t| [t[0], t[2], t[1]]).collect(),
        });
    }

    match check_shells(input.points, &triangles) {
        Ok(shells) => {
            let volume = shells.iter().map(|s| s.volume).sum();
            let regions = group_regions(input.points, &triangles, &shells)?;
            Ok(Cavity {
                triangles,
                origin,
                shells,
                regions,
                splits,
                caps,
                volume,
            })
        }
        Err(faults) => {
            let dump = params.dump.as_ref().map(|path| {
                let (tris, flag) = dump::with_neighbours(&triangles, &faults.offending_triangles());
                dump::write_vtk(path, input.points, &tris, &flag)
                    .map(|_| path.clone())
                    .map_err(|e| format!("{}: {e}", path.display()))
            });
            Err(CavityError::Shells { faults, dump })
        }
    }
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

//! The mesh builder: matches the faces of a [`CellSoup`] into a
//! [`PolyMesh`] ordered as OpenFOAM requires.
//!
//! Shared faces are matched by their vertex sets. Faces are bucketed by
//! their smallest vertex id (a counting sort, so memory stays one `u32` per
//! soup face), and inside a bucket the few candidates are compared by their
//! sorted vertex lists. A matched pair must traverse its vertices in
//! opposite cyclic order (both were given outward from their own cell).
//! Every cell must be closed edge-wise: each directed edge of its faces has
//! its reverse in another face of the same cell, which is exactly the
//! "zipped" condition OpenFOAM's `zipUpMesh` establishes.

use super::cells::{CellSoup, NO_PATCH};
use super::polymesh::{CellZone, FaceZone, Patch, PatchSpec, PolyMesh};
use crate::geom::incidence::pair_runs;
use crate::geom::Incidence;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

/// Face zone label of a soup face that is in no face zone.
pub const NO_ZONE: u32 = u32::MAX;

/// Face zones requested by the caller: `face_zone[f]` is the zone of soup
/// face `f` (an index into `names`) or [`NO_ZONE`]. The zone's orientation
/// is the outward normal of the labelled soup face (its cell's side); when
/// both sides of an internal face are labelled, the owner side wins.
#[derive(Clone, Copy, Debug)]
pub struct FaceZoneInput<'a> {
    pub names: &'a [String],
    pub face_zone: &'a [u32],
}

/// Optional inputs of [`build_polymesh_with`].
#[derive(Clone, Copy, Debug, Default)]
pub struct BuildOptions<'a> {
    pub face_zones: Option<FaceZoneInput<'a>>,
    /// Renumber cells by reverse Cuthill–McKee to make the owner–neighbour
    /// bandwidth small (off: cells keep the soup's order, which is already
    /// local for Morton-ordered octree output).
    pub renumber: bool,
    /// Two faces with the same vertex set that both carry a patch label
    /// stay two boundary faces (the two sides of a baffle) instead of being
    /// refused as a matched face with a patch.
    pub baffle_pairs: bool,
}

/// Why a soup could not be turned into a mesh. Every variant says where.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("malformed cell soup: {0}")]
    Malformed(String),
    #[error("cell {cell}: face {face} is degenerate ({why}): {at}")]
    DegenerateFace {
        cell: u32,
        face: u32,
        why: String,
        at: String,
    },
    #[error(
        "cell {cell}: face {face} has patch label {patch} but only {n_patches} patches were given"
    )]
    BadPatch {
        cell: u32,
        face: u32,
        patch: u32,
        n_patches: usize,
    },
    #[error("cell {cell} has zone {zone} but only {n_zones} zone names were given")]
    BadZone {
        cell: u32,
        zone: u32,
        n_zones: usize,
    },
    #[error("face used by {} cells ({cells:?}), at most two may share a face: {at}", cells.len())]
    SharedByMany { cells: Vec<u32>, at: String },
    #[error("cell {cell}: face {face} has no patch but no other cell has it (a big face beside split faces must be split by the caller): {at}")]
    Unmatched { cell: u32, face: u32, at: String },
    #[error("cells {a} and {b} share a face with the same orientation (one of them is inverted or mis-oriented): {at}")]
    SameOrientation { a: u32, b: u32, at: String },
    #[error("cells {a} and {b} share a face's vertex set but not its cyclic vertex order: {at}")]
    OrderMismatch { a: u32, b: u32, at: String },
    #[error("cell {cell} uses the same face twice: {at}")]
    FaceTwice { cell: u32, at: String },
    #[error("cells {a} and {b} share a face labelled as boundary patch '{patch}' (a matched face must carry NO_PATCH): {at}")]
    MatchedWithPatch {
        a: u32,
        b: u32,
        patch: String,
        at: String,
    },
    #[error("cell {cell} is open: edge {from}->{to} from ({}) to ({}) {why} (unzipped hanging node?)", fmt_p(*pa), fmt_p(*pb))]
    OpenCell {
        cell: u32,
        from: u32,
        to: u32,
        pa: glam::DVec3,
        pb: glam::DVec3,
        why: &'static str,
    },
    #[error("face zones: {0}")]
    FaceZone(String),
}

fn fmt_p(p: glam::DVec3) -> String {
    format!("{} {} {}", p.x, p.y, p.z)
}

/// Describes soup face `f` for an error: its vertices and their coordinates.
fn describe_face(soup: &CellSoup, f: usize) -> String {
    let verts = soup.face(f);
    let mut s = format!("soup face {f} with vertices {verts:?} at");
    for &v in verts {
        if let Some(p) = soup.points.get(v as usize) {
            s.push_str(&format!(" ({})", fmt_p(*p)));
        }
    }
    s
}

/// Builds the mesh from cells given as outward-oriented polygons.
///
/// `patches` names the boundary patches that soup faces' labels index;
/// `zone_names` names the cell zones that `soup.cell_zone` indexes (empty:
/// no cell zones are written). Precondition: shared faces have identical
/// vertex sets from both sides (run [`super::zip::zip_soup`] first when the
/// soup has hanging nodes). Returns the ordered mesh or an error saying
/// which cell and where.
pub fn build_polymesh(
    soup: &CellSoup,
    patches: &[PatchSpec],
    zone_names: &[String],
) -> Result<PolyMesh, MeshError> {
    build_polymesh_with(soup, patches, zone_names, &BuildOptions::default())
}

/// [`build_polymesh`] with face zones.
pub fn build_polymesh_with(
    soup: &CellSoup,
    patches: &[PatchSpec],
    zone_names: &[String],
    opts: &BuildOptions,
) -> Result<PolyMesh, MeshError> {
    let t0 = std::time::Instant::now();
    let lap =
        |phase: &str| tracing::debug!(phase, secs = t0.elapsed().as_secs_f64(), "build_polymesh");
    validate(soup, patches, zone_names, opts)?;
    lap("validate");
    let n_faces = soup.n_faces();
    let n_cells = soup.n_cells();

    let face_cell: Vec<u32> = (0..n_cells)
        .into_par_iter()
        .flat_map_iter(|c| soup.cell_faces(c).map(move |_| c as u32))
        .collect();
    debug_assert_eq!(face_cell.len(), n_faces);

    lap("face_cell");
    let partner = match_faces(soup, &face_cell, patches, opts.baffle_pairs)?;
    lap("match");
    let perm = if opts.renumber {
        let old_of_new = reverse_cuthill_mckee(soup, &partner, &face_cell);
        let mut new_of_old = vec![0u32; n_cells];
        for (n, &o) in old_of_new.iter().enumerate() {
            new_of_old[o as usize] = n as u32;
        }
        Some((old_of_new, new_of_old))
    } else {
        None
    };
    lap("renumber");
    let old = |c: usize| perm.as_ref().map_or(c, |p| p.0[c] as usize);
    let new = |c: u32| perm.as_ref().map_or(c, |p| p.1[c as usize]);

    // Internal faces in upper-triangular order come straight from walking
    // cells in order and sorting each cell's higher neighbours.
    const BLOCK: usize = 4096;
    let n_blocks = n_cells.div_ceil(BLOCK);
    // Per block of cells: (neighbour, soup face) internal, (patch, soup face) boundary.
    type Block = (Vec<(u32, u32)>, Vec<(u32, u32)>);
    let blocks: Vec<Block> = (0..n_blocks)
        .into_par_iter()
        .map(|b| -> Result<Block, MeshError> {
            let mut internal = Vec::new();
            let mut boundary = Vec::new();
            let mut local = Vec::new();
            for c in b * BLOCK..((b + 1) * BLOCK).min(n_cells) {
                local.clear();
                for f in soup.cell_faces(old(c)) {
                    let p = partner[f].load(Ordering::Relaxed);
                    if p == u32::MAX {
                        if soup.face_patch[f] == NO_PATCH {
                            let c = old(c);
                            return Err(MeshError::Unmatched {
                                cell: c as u32,
                                face: (f - soup.cell_start[c] as usize) as u32,
                                at: describe_face(soup, f),
                            });
                        }
                        boundary.push((soup.face_patch[f], f as u32));
                    } else {
                        let nc = new(face_cell[p as usize]);
                        if nc as usize > c {
                            local.push((nc, f as u32));
                        }
                    }
                }
                local.sort_unstable();
                internal.extend_from_slice(&local);
            }
            Ok((internal, boundary))
        })
        .collect::<Result<_, _>>()?;
    lap("blocks");
    let n_internal: usize = blocks.iter().map(|b| b.0.len()).sum();
    let n_boundary: usize = blocks.iter().map(|b| b.1.len()).sum();
    let n_out = n_internal + n_boundary;

    // Output face order: soup face ids (the owner's copy).
    let mut order: Vec<u32> = Vec::with_capacity(n_out);
    let mut neighbour: Vec<u32> = Vec::with_capacity(n_internal);
    for (internal, _) in &blocks {
        for &(nc, f) in internal {
            order.push(f);
            neighbour.push(nc);
        }
    }
    // Boundary faces: a stable counting sort by patch keeps owner order.
    let mut patch_count = vec![0usize; patches.len() + 1];
    for (_, boundary) in &blocks {
        for &(p, _) in boundary {
            patch_count[p as usize + 1] += 1;
        }
    }
    for i in 0..patches.len() {
        patch_count[i + 1] += patch_count[i];
    }
    let mut out_patches = Vec::with_capacity(patches.len());
    for (i, spec) in patches.iter().enumerate() {
        let mut groups: Vec<String> = Vec::new();
        if let Some(g) = spec.kind.default_group() {
            groups.push(g.to_string());
        }
        for g in &spec.in_groups {
            if !groups.contains(g) {
                groups.push(g.clone());
            }
        }
        out_patches.push(Patch {
            name: spec.name.clone(),
            kind: spec.kind.clone(),
            start: n_internal + patch_count[i],
            size: patch_count[i + 1] - patch_count[i],
            in_groups: groups,
        });
    }
    let mut bnd = vec![0u32; n_boundary];
    let mut fill = patch_count.clone();
    for (_, boundary) in &blocks {
        for &(p, f) in boundary {
            bnd[fill[p as usize]] = f;
            fill[p as usize] += 1;
        }
    }
    drop(blocks);
    order.extend_from_slice(&bnd);
    drop(bnd);

    lap("order");
    // Drop unused points (checkMesh rejects them), keeping their order.
    // The points the output faces use are those of all soup faces: every
    // soup face is output, or matched with an output face of the same
    // vertex set; so they are marked from the soup's flat vertex list.
    let used: Vec<AtomicBool> = (0..soup.points.len())
        .map(|_| AtomicBool::new(false))
        .collect();
    soup.face_verts.par_chunks(1 << 16).for_each(|vs| {
        for &v in vs {
            used[v as usize].store(true, Ordering::Relaxed);
        }
    });
    let mut point_map = vec![u32::MAX; soup.points.len()];
    let mut points = Vec::with_capacity(soup.points.len());
    for (i, m) in point_map.iter_mut().enumerate() {
        if used[i].load(Ordering::Relaxed) {
            *m = points.len() as u32;
            points.push(soup.points[i]);
        }
    }
    drop(used);

    let lens: Vec<u32> = order
        .par_iter()
        .with_min_len(4096)
        .map(|&f| soup.face(f as usize).len() as u32)
        .collect();
    let mut face_offsets = Vec::with_capacity(n_out + 1);
    face_offsets.push(0u32);
    let mut total = 0u32;
    for &n in &lens {
        total += n;
        face_offsets.push(total);
    }
    drop(lens);
    let mut face_verts = vec![0u32; total as usize];
    {
        // Faces are filled in parallel chunks of whole faces.
        let chunk = 1 << 16;
        let starts: Vec<usize> = (0..n_out).step_by(chunk).collect();
        let mut rest: &mut [u32] = &mut face_verts;
        let mut pieces = Vec::with_capacity(starts.len());
        for &s in &starts {
            let e = (s + chunk).min(n_out);
            let len = (face_offsets[e] - face_offsets[s]) as usize;
            let (a, b) = rest.split_at_mut(len);
            pieces.push((s, e, a));
            rest = b;
        }
        pieces.into_par_iter().for_each(|(s, e, out)| {
            let mut k = 0;
            for &f in &order[s..e] {
                for &v in soup.face(f as usize) {
                    out[k] = point_map[v as usize];
                    k += 1;
                }
            }
        });
    }
    lap("verts");
    let owner: Vec<u32> = order
        .par_iter()
        .map(|&f| new(face_cell[f as usize]))
        .collect();

    let cell_zones = if zone_names.is_empty() {
        Vec::new()
    } else {
        let mut zones: Vec<CellZone> = zone_names
            .iter()
            .map(|n| CellZone {
                name: n.clone(),
                cells: Vec::new(),
            })
            .collect();
        for c in 0..n_cells {
            zones[soup.cell_zone[old(c)] as usize].cells.push(c as u32);
        }
        zones
    };

    let face_zones = match opts.face_zones {
        None => Vec::new(),
        Some(fz) => build_face_zones(soup, &fz, &order, n_internal, &partner)?,
    };
    lap("owner and zones");

    Ok(PolyMesh {
        points,
        face_offsets,
        face_verts,
        owner,
        neighbour,
        n_cells,
        patches: out_patches,
        cell_zones,
        face_zones,
    })
}

fn validate(
    soup: &CellSoup,
    patches: &[PatchSpec],
    zone_names: &[String],
    opts: &BuildOptions,
) -> Result<(), MeshError> {
    let n_faces = soup.n_faces();
    let n_cells = soup.n_cells();
    if soup.face_start.first() != Some(&0) || soup.cell_start.first() != Some(&0) {
        return Err(MeshError::Malformed(
            "face_start and cell_start must begin with 0".into(),
        ));
    }
    if soup.face_patch.len() != n_faces {
        return Err(MeshError::Malformed(format!(
            "{} face patches for {} faces",
            soup.face_patch.len(),
            n_faces
        )));
    }
    if soup.cell_zone.len() != n_cells {
        return Err(MeshError::Malformed(format!(
            "{} cell zones for {} cells",
            soup.cell_zone.len(),
            n_cells
        )));
    }
    if soup.face_start.windows(2).any(|w| w[0] > w[1])
        || *soup.face_start.last().unwrap() as usize != soup.face_verts.len()
    {
        return Err(MeshError::Malformed(
            "face_start is not increasing or does not end at face_verts.len()".into(),
        ));
    }
    if soup.cell_start.windows(2).any(|w| w[0] >= w[1])
        || *soup.cell_start.last().unwrap() as usize != n_faces
    {
        return Err(MeshError::Malformed(
            "cell_start is not strictly increasing (a cell without faces?) or does not end at the face count".into(),
        ));
    }
    if n_cells >= u32::MAX as usize || n_faces >= u32::MAX as usize {
        return Err(MeshError::Malformed(
            "more than 2^32-1 cells or faces".into(),
        ));
    }
    if !zone_names.is_empty() {
        if let Some((c, &z)) = soup
            .cell_zone
            .iter()
            .enumerate()
            .find(|(_, &z)| z as usize >= zone_names.len())
        {
            return Err(MeshError::BadZone {
                cell: c as u32,
                zone: z,
                n_zones: zone_names.len(),
            });
        }
    }
    if let Some(fz) = opts.face_zones {
        if fz.face_zone.len() != n_faces {
            return Err(MeshError::FaceZone(format!(
                "{} face zone labels for {} soup faces",
                fz.face_zone.len(),
                n_faces
            )));
        }
        if let Some(f) = fz
            .face_zone
            .iter()
            .position(|&z| z != NO_ZONE && z as usize >= fz.names.len())
        {
            return Err(MeshError::FaceZone(format!(
                "soup face {f} has zone {} but only {} zone names were given",
                fz.face_zone[f],
                fz.names.len()
            )));
        }
    }
    let n_points = soup.points.len();
    (0..n_cells)
        .into_par_iter()
        .with_min_len(1024)
        .try_for_each_init(
            || (Vec::new(), Vec::new()),
            |scratch, c| {
                for f in soup.cell_faces(c) {
                    let verts = soup.face(f);
                    let bad = |why: String| MeshError::DegenerateFace {
                        cell: c as u32,
                        face: (f - soup.cell_start[c] as usize) as u32,
                        why,
                        at: describe_face(soup, f),
                    };
                    if verts.len() < 3 {
                        return Err(bad(format!("{} vertices", verts.len())));
                    }
                    if let Some(&v) = verts.iter().find(|&&v| v as usize >= n_points) {
                        return Err(bad(format!("vertex {v} but only {n_points} points")));
                    }
                    for i in 0..verts.len() {
                        if verts[i + 1..].contains(&verts[i]) {
                            return Err(bad(format!("vertex {} repeated", verts[i])));
                        }
                    }
                    let p = soup.face_patch[f];
                    if p != NO_PATCH && p as usize >= patches.len() {
                        return Err(MeshError::BadPatch {
                            cell: c as u32,
                            face: (f - soup.cell_start[c] as usize) as u32,
                            patch: p,
                            n_patches: patches.len(),
                        });
                    }
                }
                check_cell_closed(soup, c, scratch)
            },
        )
}

/// Position of `b` relative to `a`: `Some(true)` when `b` is `a` reversed
/// cyclically, `Some(false)` when it is `a` rotated, `None` otherwise.
/// Precondition: equal vertex sets, no repeated vertex.
fn cyclic_relation(a: &[u32], b: &[u32]) -> Option<bool> {
    let n = a.len();
    let j = b.iter().position(|&v| v == a[0])?;
    if (0..n).all(|i| a[i] == b[(j + n - i) % n]) {
        Some(true)
    } else if (0..n).all(|i| a[i] == b[(j + i) % n]) {
        Some(false)
    } else {
        None
    }
}

/// A hash of a face's vertex set that does not depend on vertex order.
#[inline]
fn fingerprint(verts: &[u32]) -> u64 {
    let mut h = (verts.len() as u64) << 56;
    for &v in verts {
        let x = (v as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        h = h.wrapping_add(x ^ (x >> 29));
    }
    h
}

/// Returns for every soup face the soup face it is matched with, or
/// `u32::MAX` for boundary faces.
fn match_faces(
    soup: &CellSoup,
    face_cell: &[u32],
    patches: &[PatchSpec],
    baffle_pairs: bool,
) -> Result<Vec<AtomicU32>, MeshError> {
    let n_faces = soup.n_faces();
    let n_points = soup.points.len();
    let min_vert = |f: usize| *soup.face(f).iter().min().unwrap();

    // Faces grouped by smallest vertex.
    let Incidence {
        start: bucket_start,
        items: by_min,
    } = {
        let n_runs = pair_runs();
        Incidence::from_pair_runs(n_points, n_runs, |k| {
            (k * n_faces / n_runs..(k + 1) * n_faces / n_runs).map(|f| (min_vert(f), f as u32))
        })
    };

    let partner: Vec<AtomicU32> = (0..n_faces).map(|_| AtomicU32::new(u32::MAX)).collect();

    // Settles one class of faces with equal vertex sets.
    let settle = |group: &[u32]| -> Result<(), MeshError> {
        if group.len() > 2 {
            return Err(MeshError::SharedByMany {
                cells: group.iter().map(|&f| face_cell[f as usize]).collect(),
                at: describe_face(soup, group[0] as usize),
            });
        }
        if group.len() < 2 {
            return Ok(());
        }
        let (f, h) = (group[0] as usize, group[1] as usize);
        let (a, b) = (face_cell[f], face_cell[h]);
        if a == b {
            return Err(MeshError::FaceTwice {
                cell: a,
                at: describe_face(soup, f),
            });
        }
        let (lo, hi) = (a.min(b), a.max(b));
        if baffle_pairs && soup.face_patch[f] != NO_PATCH && soup.face_patch[h] != NO_PATCH {
            return Ok(());
        }
        match cyclic_relation(soup.face(f), soup.face(h)) {
            Some(true) => {}
            Some(false) => {
                return Err(MeshError::SameOrientation {
                    a: lo,
                    b: hi,
                    at: describe_face(soup, f),
                })
            }
            None => {
                return Err(MeshError::OrderMismatch {
                    a: lo,
                    b: hi,
                    at: describe_face(soup, f),
                })
            }
        }
        for x in [f, h] {
            let pl = soup.face_patch[x];
            if pl != NO_PATCH {
                return Err(MeshError::MatchedWithPatch {
                    a: lo,
                    b: hi,
                    patch: patches[pl as usize].name.clone(),
                    at: describe_face(soup, x),
                });
            }
        }
        partner[f].store(h as u32, Ordering::Relaxed);
        partner[h].store(f as u32, Ordering::Relaxed);
        Ok(())
    };
    let same_set = |f: u32, g: u32| {
        let (a, b) = (soup.face(f as usize), soup.face(g as usize));
        // Faces have distinct vertices (validated), so containment suffices.
        a.len() == b.len() && a.iter().all(|v| b.contains(v))
    };

    (0..n_points)
        .into_par_iter()
        .with_min_len(4096)
        .try_for_each_init(
            || (Vec::<(u64, u32)>::new(), Vec::<(Vec<u32>, u32)>::new()),
            |(keyed, exact), p| {
                let faces = &by_min[bucket_start[p] as usize..bucket_start[p + 1] as usize];
                if faces.len() < 2 {
                    return Ok(());
                }
                // An order-free fingerprint of each vertex set groups the
                // candidates; sets are then compared exactly.
                keyed.clear();
                keyed.extend(
                    faces
                        .iter()
                        .map(|&f| (fingerprint(soup.face(f as usize)), f)),
                );
                keyed.sort_unstable();
                let mut g = 0;
                let mut group: Vec<u32> = Vec::with_capacity(4);
                while g < keyed.len() {
                    let mut e = g + 1;
                    while e < keyed.len() && keyed[e].0 == keyed[g].0 {
                        e += 1;
                    }
                    let run = &keyed[g..e];
                    if run.iter().all(|&(_, f)| same_set(f, run[0].1)) {
                        group.clear();
                        group.extend(run.iter().map(|&(_, f)| f));
                        settle(&group)?;
                    } else {
                        // Fingerprint collision: split the run by sorted sets.
                        exact.clear();
                        for &(_, f) in run {
                            let mut k = soup.face(f as usize).to_vec();
                            k.sort_unstable();
                            exact.push((k, f));
                        }
                        exact.sort();
                        let mut i = 0;
                        while i < exact.len() {
                            let mut j = i + 1;
                            while j < exact.len() && exact[j].0 == exact[i].0 {
                                j += 1;
                            }
                            group.clear();
                            group.extend(exact[i..j].iter().map(|x| x.1));
                            settle(&group)?;
                            i = j;
                        }
                    }
                    g = e;
                }
                Ok(())
            },
        )?;
    Ok(partner)
}

/// Checks that cell `c` is closed edge-wise: each directed edge of its
/// faces has its reverse in another face of the cell, and no directed edge
/// appears twice. `scratch` is scratch space: the cell's directed edges,
/// gathered once, then an open-addressing set of them.
fn check_cell_closed(
    soup: &CellSoup,
    c: usize,
    scratch: &mut (Vec<u64>, Vec<u64>),
) -> Result<(), MeshError> {
    const EMPTY: u64 = u64::MAX;
    let (edges, table) = scratch;
    edges.clear();
    for f in soup.cell_faces(c) {
        let v = soup.face(f);
        edges.extend(v.windows(2).map(|w| ((w[0] as u64) << 32) | w[1] as u64));
        edges.push(((v[v.len() - 1] as u64) << 32) | v[0] as u64);
    }
    let open = |e: u64, why| {
        let (from, to) = ((e >> 32) as u32, e as u32);
        MeshError::OpenCell {
            cell: c as u32,
            from,
            to,
            pa: soup.points[from as usize],
            pb: soup.points[to as usize],
            why,
        }
    };
    let bits = (2 * edges.len())
        .next_power_of_two()
        .trailing_zeros()
        .max(4);
    let mask = (1usize << bits) - 1;
    table.clear();
    table.resize(1 << bits, EMPTY);
    let slot = |e: u64| (e.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - bits)) as usize;
    for &e in edges.iter() {
        let mut i = slot(e);
        loop {
            if table[i] == EMPTY {
                table[i] = e;
                break;
            }
            if table[i] == e {
                return Err(open(e, "is used twice in the same direction"));
            }
            i = (i + 1) & mask;
        }
    }
    for &e in edges.iter() {
        let r = e.rotate_left(32);
        let mut i = slot(r);
        loop {
            if table[i] == r {
                break;
            }
            if table[i] == EMPTY {
                return Err(open(e, "has no reverse edge in another face of the cell"));
            }
            i = (i + 1) & mask;
        }
    }
    Ok(())
}

/// Reverse Cuthill–McKee order of the cells (returns old id per new id):
/// breadth-first from a lowest-degree cell of each connected part, visiting
/// neighbours by increasing degree, then reversed.
fn reverse_cuthill_mckee(soup: &CellSoup, partner: &[AtomicU32], face_cell: &[u32]) -> Vec<u32> {
    let n = soup.n_cells();
    let nbrs = |c: usize| {
        soup.cell_faces(c).filter_map(|f| {
            let p = partner[f].load(Ordering::Relaxed);
            (p != u32::MAX).then(|| face_cell[p as usize])
        })
    };
    // Each cell's neighbours (in face order) listed once on all threads, so
    // the serial walk below reads one short row per cell.
    let adj: Incidence<u32> = Incidence::from_rows(
        n,
        |c| nbrs(c).count(),
        |c, out| {
            for (k, x) in nbrs(c).enumerate() {
                out[k] = x;
            }
        },
    );
    let degree: Vec<u32> = (0..n).map(|c| adj.row(c).len() as u32).collect();
    let row = |c: usize| adj.row(c);
    let mut seeds: Vec<u32> = (0..n as u32).collect();
    seeds.par_sort_by_key(|&c| (degree[c as usize], c));
    let mut visited = vec![false; n];
    let mut order: Vec<u32> = Vec::with_capacity(n);
    let mut local: Vec<u32> = Vec::new();
    for &s in &seeds {
        if visited[s as usize] {
            continue;
        }
        visited[s as usize] = true;
        let mut head = order.len();
        order.push(s);
        while head < order.len() {
            let c = order[head] as usize;
            head += 1;
            local.clear();
            local.extend(row(c).iter().copied().filter(|&x| !visited[x as usize]));
            local.sort_unstable_by_key(|&x| (degree[x as usize], x));
            local.dedup();
            for &x in &local {
                if !visited[x as usize] {
                    visited[x as usize] = true;
                    order.push(x);
                }
            }
        }
    }
    order.reverse();
    order
}

fn build_face_zones(
    soup: &CellSoup,
    fz: &FaceZoneInput,
    order: &[u32],
    n_internal: usize,
    partner: &[AtomicU32],
) -> Result<Vec<FaceZone>, MeshError> {
    let mut zones: Vec<FaceZone> = fz
        .names
        .iter()
        .map(|n| FaceZone {
            name: n.clone(),
            faces: Vec::new(),
            flip: Vec::new(),
        })
        .collect();
    for (out, &f) in order.iter().enumerate() {
        let f = f as usize;
        let zf = fz.face_zone[f];
        let (zone, flip) = if out < n_internal {
            let p = partner[f].load(Ordering::Relaxed) as usize;
            let zp = fz.face_zone[p];
            if zf != NO_ZONE && zp != NO_ZONE && zf != zp {
                return Err(MeshError::FaceZone(format!(
                    "the two sides of a face are labelled with zones '{}' and '{}': {}",
                    fz.names[zf as usize],
                    fz.names[zp as usize],
                    describe_face(soup, f)
                )));
            }
            if zf != NO_ZONE {
                (zf, false)
            } else {
                (zp, true)
            }
        } else {
            (zf, false)
        };
        if zone != NO_ZONE {
            zones[zone as usize].faces.push(out as u32);
            zones[zone as usize].flip.push(flip);
        }
    }
    Ok(zones)
}

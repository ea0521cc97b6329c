//! Baffles: surface triangles with the same meshed region on both sides (a
//! zero-thickness plate in the fluid). Each such triangle reaches the cell
//! soup twice, once from the cells on each side (a prism's wall face or a
//! tetrahedron's bare-wall face), with the same three vertices in opposite
//! orders. By default the two copies become one internal face in the face
//! zone named after the patch; with `baffle = true` they stay two boundary
//! faces, the front side's in the patch itself and the back side's in
//! `NAME_slave` (OpenFOAM's master/slave baffle pair).

use super::patches::PatchTable;
use super::Target;
use crate::config::LoadedCase;
use crate::mesh::{builder, CellSoup, NO_PATCH};
use crate::surface::regions::{RegionSet, Side};
use crate::surface::Surface;
use anyhow::bail;
use rustc_hash::FxHashMap;

/// What became of one patch's baffle triangles.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BaffleLabels {
    pub patch: String,
    /// Triangles found on both sides.
    pub triangles: usize,
    /// True: master/slave boundary pair; false: internal faces in a face zone.
    pub split: bool,
}

/// Labels the two soup copies of every baffle triangle of the meshed
/// regions: as internal faces in face zone `NAME` (`zones` is the face-zone
/// names and the zone of every soup face; the name is appended if new, the
/// faces get its zone), or, for patches with `baffle = true`, as the
/// boundary faces of `NAME` (cells on the front side) and `NAME_slave`
/// (cells on the back side). Build the mesh with
/// `BuildOptions::baffle_pairs` so the pairs stay two faces. A triangle met
/// only once (a sheet closed by the domain box, meshed on one side) is left
/// a wall. Errors when a face zone name is already taken.
pub fn label_baffles(
    lc: &LoadedCase,
    surface: &Surface,
    set: &RegionSet,
    targets: &[Target],
    table: &PatchTable,
    soup: &mut CellSoup,
    zones: &mut (Vec<String>, Vec<u32>),
) -> anyhow::Result<Vec<BaffleLabels>> {
    let (zone_names, face_zone) = zones;
    let meshed = |t: u32, s: Side| targets.iter().any(|g| g.region == set.region_of(t, s));
    let mut tri_of: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    for (t, tri) in surface.triangles.iter().enumerate() {
        let t = t as u32;
        if set.region_of(t, Side::Front) == set.region_of(t, Side::Back) && meshed(t, Side::Front) {
            tri_of.insert(super::tri_key(tri), t);
        }
    }
    if tri_of.is_empty() {
        return Ok(Vec::new());
    }
    // Soup faces carrying each baffle triangle with its own patch label.
    let n_surface_patches = surface.patch_names.len() as u32;
    let mut copies: FxHashMap<u32, Vec<usize>> = FxHashMap::default();
    for f in 0..soup.n_faces() {
        let p = soup.face_patch[f];
        if p >= n_surface_patches || soup.face_start[f + 1] - soup.face_start[f] != 3 {
            continue;
        }
        if let Some(&t) = tri_of.get(&super::tri_key(soup.face(f))) {
            if surface.patch[t as usize] == p {
                copies.entry(t).or_default().push(f);
            }
        }
    }
    let mut zone_of_patch: Vec<Option<u32>> = vec![None; surface.patch_names.len()];
    let mut out: Vec<BaffleLabels> = Vec::new();
    let mut tris: Vec<(&u32, &Vec<usize>)> = copies.iter().filter(|(_, f)| f.len() == 2).collect();
    tris.sort_unstable();
    for (&t, faces) in tris {
        let p = surface.patch[t as usize] as usize;
        let name = &surface.patch_names[p];
        let slave = table.slave[p];
        match out.iter_mut().find(|b| b.patch == *name) {
            Some(b) => b.triangles += 1,
            None => out.push(BaffleLabels {
                patch: name.clone(),
                triangles: 1,
                split: slave.is_some(),
            }),
        }
        match slave {
            Some(sp) => {
                let tri = surface.triangles[t as usize];
                for &f in faces {
                    // A copy in the triangle's own cyclic order points its
                    // outward normal along the triangle's: its cell is on
                    // the back side.
                    let v = soup.face(f);
                    let k = v.iter().position(|&x| x == tri[0]).unwrap_or(0);
                    let same = v[(k + 1) % 3] == tri[1];
                    soup.face_patch[f] = if same { sp } else { p as u32 };
                }
            }
            None => {
                let z = match zone_of_patch[p] {
                    Some(z) => z,
                    None => {
                        if zone_names.iter().any(|n| n == name) {
                            bail!(
                                "{}: the baffle patch `{name}` would become a face zone of that name, which an interface already has; rename the patch",
                                lc.path.display()
                            );
                        }
                        zone_names.push(name.clone());
                        let z = (zone_names.len() - 1) as u32;
                        zone_of_patch[p] = Some(z);
                        z
                    }
                };
                for &f in faces {
                    soup.face_patch[f] = NO_PATCH;
                    face_zone[f] = z;
                }
            }
        }
    }
    debug_assert!(face_zone
        .iter()
        .all(|&z| z == builder::NO_ZONE || (z as usize) < zone_names.len()));
    Ok(out)
}

//! Splits a mesh with one cell zone per region into one mesh per region,
//! for OpenFOAM's multi-region layout (`constant/<region>/polyMesh`).
//! Faces between two regions become a `mappedWall` patch on each side,
//! named `<region>_to_<other>`, each sampling the other, as
//! `chtMultiRegionFoam` expects.

use super::builder::{build_polymesh_with, BuildOptions, MeshError};
use super::cells::{CellSoup, NO_PATCH};
use super::polymesh::{PatchKind, PatchSpec, PolyMesh};

/// One mesh per cell zone, named by the zone. Every cell must be in exactly
/// one zone.
pub fn split_regions(mesh: &PolyMesh) -> Result<Vec<(String, PolyMesh)>, MeshError> {
    let n_zones = mesh.cell_zones.len();
    let mut zone_of = vec![u32::MAX; mesh.n_cells];
    for (z, cz) in mesh.cell_zones.iter().enumerate() {
        for &c in &cz.cells {
            if zone_of[c as usize] != u32::MAX {
                return Err(MeshError::Malformed(format!(
                    "cell {c} is in two cell zones"
                )));
            }
            zone_of[c as usize] = z as u32;
        }
    }
    if let Some(c) = zone_of.iter().position(|&z| z == u32::MAX) {
        return Err(MeshError::Malformed(format!(
            "cell {c} is in no cell zone; every cell needs a region to split by"
        )));
    }
    let (cstart, cfaces) = mesh.cell_faces();
    let n_internal = mesh.n_internal_faces();
    let mut patch_of = vec![u32::MAX; mesh.n_faces()];
    for (p, patch) in mesh.patches.iter().enumerate() {
        patch_of[patch.start..patch.start + patch.size].fill(p as u32);
    }
    let names: Vec<&str> = mesh.cell_zones.iter().map(|z| z.name.as_str()).collect();
    let mut out = Vec::with_capacity(n_zones);
    for z in 0..n_zones as u32 {
        // Patches: the mesh's own, then one interface patch per other region.
        let mut specs: Vec<PatchSpec> = mesh
            .patches
            .iter()
            .map(|p| PatchSpec {
                name: p.name.clone(),
                kind: p.kind.clone(),
                in_groups: p
                    .in_groups
                    .iter()
                    .filter(|g| Some(g.as_str()) != p.kind.default_group())
                    .cloned()
                    .collect(),
            })
            .collect();
        let mut interface = vec![u32::MAX; n_zones];
        let mut soup = CellSoup::new();
        let mut point_id = vec![u32::MAX; mesh.points.len()];
        let mut verts = Vec::new();
        for c in 0..mesh.n_cells {
            if zone_of[c] != z {
                continue;
            }
            let faces = &cfaces[cstart[c] as usize..cstart[c + 1] as usize];
            let mut cell_faces: Vec<(Vec<u32>, u32)> = Vec::with_capacity(faces.len());
            for &f in faces {
                let f = f as usize;
                verts.clear();
                verts.extend_from_slice(mesh.face(f));
                let outward = mesh.owner[f] as usize == c;
                if !outward {
                    verts.reverse();
                }
                let patch = if f < n_internal {
                    let other = if outward {
                        mesh.neighbour[f]
                    } else {
                        mesh.owner[f]
                    } as usize;
                    let oz = zone_of[other] as usize;
                    if oz == z as usize {
                        NO_PATCH
                    } else {
                        if interface[oz] == u32::MAX {
                            specs.push(PatchSpec::new(
                                format!("{}_to_{}", names[z as usize], names[oz]),
                                PatchKind::MappedWall {
                                    sample_region: names[oz].to_string(),
                                    sample_patch: format!("{}_to_{}", names[oz], names[z as usize]),
                                },
                            ));
                            interface[oz] = (specs.len() - 1) as u32;
                        }
                        interface[oz]
                    }
                } else {
                    patch_of[f]
                };
                let local: Vec<u32> = verts
                    .iter()
                    .map(|&v| {
                        if point_id[v as usize] == u32::MAX {
                            point_id[v as usize] = soup.add_point(mesh.points[v as usize]);
                        }
                        point_id[v as usize]
                    })
                    .collect();
                cell_faces.push((local, patch));
            }
            soup.add_cell(cell_faces.iter().map(|(v, p)| (&v[..], *p)), 0);
        }
        // Keep only the patches this region uses.
        let mut used = vec![false; specs.len()];
        for &p in &soup.face_patch {
            if p != NO_PATCH {
                used[p as usize] = true;
            }
        }
        let mut remap = vec![u32::MAX; specs.len()];
        let mut kept = Vec::new();
        for (i, s) in specs.into_iter().enumerate() {
            if used[i] {
                remap[i] = kept.len() as u32;
                kept.push(s);
            }
        }
        for p in soup.face_patch.iter_mut() {
            if *p != NO_PATCH {
                *p = remap[*p as usize];
            }
        }
        let name = names[z as usize].to_string();
        // Boundary faces in the same place (a baffle's two sides) stay two.
        let opts = BuildOptions {
            baffle_pairs: true,
            ..Default::default()
        };
        let part = build_polymesh_with(&soup, &kept, std::slice::from_ref(&name), &opts)?;
        out.push((name, part));
    }
    Ok(out)
}

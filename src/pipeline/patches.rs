//! The case's boundary patches: one per surface patch (in surface order),
//! then the domain-box sides (sides sharing a name share a patch), then the
//! `NAME_slave` patches of baffles (`baffle = true`), then the inspection
//! patches of the stage-only modes.

use crate::config::{LoadedCase, PatchType, BOX_SIDES};
use crate::mesh::{PatchKind, PatchSpec};
use crate::surface::Surface;
use anyhow::bail;

/// Patch ids the stages label faces with.
#[derive(Debug, Clone)]
pub struct PatchTable {
    /// Every patch, in output order.
    pub specs: Vec<PatchSpec>,
    /// Patch of each domain-box side (`xmin, xmax, ymin, ymax, zmin, zmax`),
    /// when there is a box.
    pub box_side: Option<[u32; 6]>,
    /// Per surface patch: the `NAME_slave` patch that takes the back-side
    /// faces where the patch is a baffle with `baffle = true`.
    pub slave: Vec<Option<u32>>,
}

/// OpenFOAM patch kind of a configured patch type.
pub fn kind_of(t: PatchType) -> PatchKind {
    match t {
        PatchType::Wall => PatchKind::Wall,
        PatchType::Patch => PatchKind::Patch,
        PatchType::SymmetryPlane => PatchKind::SymmetryPlane,
        PatchType::Symmetry => PatchKind::Symmetry,
        PatchType::Empty => PatchKind::Empty,
    }
}

impl PatchTable {
    /// Builds the table; errors when a domain side reuses a surface patch name.
    pub fn new(lc: &LoadedCase, surface: &Surface) -> anyhow::Result<PatchTable> {
        let case = &lc.case;
        let mut specs: Vec<PatchSpec> = surface
            .patch_names
            .iter()
            .map(|n| {
                let t = case.patches.get(n).map(|p| p.kind).unwrap_or_default();
                PatchSpec::new(n.clone(), kind_of(t))
            })
            .collect();
        let box_side = match &case.domain {
            None => None,
            Some(d) => {
                let mut ids = [0u32; 6];
                for (k, side) in BOX_SIDES.iter().enumerate() {
                    let (name, t) = match d.sides.get(*side).or(d.default.as_ref()) {
                        Some(sp) => (sp.name.clone(), sp.kind),
                        None => ("domain".to_string(), PatchType::Patch),
                    };
                    if surface.patch_names.contains(&name) {
                        bail!(
                            "{}: domain side {side} is named `{name}`, which is also a surface patch; give it another name",
                            lc.path.display()
                        );
                    }
                    ids[k] = match specs.iter().position(|s| s.name == name) {
                        Some(i) => {
                            if specs[i].kind != kind_of(t) {
                                bail!(
                                    "{}: domain sides named `{name}` are given different types",
                                    lc.path.display()
                                );
                            }
                            i as u32
                        }
                        None => {
                            specs.push(PatchSpec::new(name, kind_of(t)));
                            (specs.len() - 1) as u32
                        }
                    };
                }
                // OpenFOAM rejects a symmetryPlane patch that is not planar.
                for k in 0..6 {
                    for j in k + 1..6 {
                        if ids[k] == ids[j]
                            && specs[ids[k] as usize].kind == PatchKind::SymmetryPlane
                            && j / 2 != k / 2
                        {
                            bail!(
                                "{}: domain sides {} and {} share the symmetryPlane patch `{}`, which OpenFOAM rejects as not planar; use type \"symmetry\" or name the sides apart",
                                lc.path.display(),
                                BOX_SIDES[k],
                                BOX_SIDES[j],
                                specs[ids[k] as usize].name
                            );
                        }
                    }
                }
                Some(ids)
            }
        };
        let mut slave = vec![None; surface.patch_names.len()];
        for (p, n) in surface.patch_names.iter().enumerate() {
            let Some(ps) = case.patches.get(n).filter(|ps| ps.baffle) else {
                continue;
            };
            let name = format!("{n}_slave");
            if specs.iter().any(|s| s.name == name) {
                bail!(
                    "{}: patches.{n}.baffle needs a patch named `{name}` for the baffle's back side, but that name is taken; rename the other patch",
                    lc.path.display()
                );
            }
            specs.push(PatchSpec::new(name, kind_of(ps.kind)));
            slave[p] = Some((specs.len() - 1) as u32);
        }
        Ok(PatchTable {
            specs,
            box_side,
            slave,
        })
    }

    /// Adds (once) an inspection patch such as the exposed octree faces of
    /// the castellated mode, and returns its id.
    pub fn extra(&mut self, name: &str) -> u32 {
        match self.specs.iter().position(|s| s.name == name) {
            Some(i) => i as u32,
            None => {
                self.specs.push(PatchSpec::new(name, PatchKind::Patch));
                (self.specs.len() - 1) as u32
            }
        }
    }
}

//! A small mixed mesh for the report tests: a 2×2×2 block of hexahedra
//! (x in [0,1]), beside it a 2×2×2 block of cubes each split into two
//! prisms along z (x in [1,2]), and on top of the prisms a 2×2×1 block of
//! cubes each split into six Kuhn tetrahedra (z in [1,1.5]). The Kuhn
//! split's diagonals on its bottom face match the prisms' diagonals, so the
//! mesh is conformal. Cells 0..8 are hexes, 8..24 prisms, 24..48 tets.

#![allow(dead_code)]

use glam::DVec3;
use hexdom::mesh::{build_polymesh, CellSoup, PatchKind, PatchSpec, PolyMesh, NO_PATCH};
use std::collections::HashMap;

pub const H: f64 = 0.5;

struct Soup {
    ids: HashMap<(i32, i32, i32), u32>,
    cells: Vec<Vec<Vec<u32>>>,
    points: Vec<DVec3>,
    zones: Vec<u32>,
}

impl Soup {
    fn p(&mut self, i: i32, j: i32, k: i32) -> u32 {
        let n = self.points.len() as u32;
        let id = *self.ids.entry((i, j, k)).or_insert(n);
        if id == n {
            self.points
                .push(DVec3::new(i as f64 * H, j as f64 * H, k as f64 * H));
        }
        id
    }

    /// Adds a convex cell from its faces, turning each face outward.
    fn cell(&mut self, faces: Vec<Vec<u32>>, zone: u32) {
        let mut verts: Vec<u32> = faces.iter().flatten().copied().collect();
        verts.sort_unstable();
        verts.dedup();
        let c = verts
            .iter()
            .map(|&v| self.points[v as usize])
            .sum::<DVec3>()
            / verts.len() as f64;
        let faces = faces
            .into_iter()
            .map(|mut f| {
                let p: Vec<DVec3> = f.iter().map(|&v| self.points[v as usize]).collect();
                let fc = p.iter().sum::<DVec3>() / p.len() as f64;
                let n = (p[1] - p[0]).cross(p[2] - p[0]);
                if n.dot(fc - c) < 0.0 {
                    f.reverse();
                }
                f
            })
            .collect();
        self.cells.push(faces);
        self.zones.push(zone);
    }
}

/// The mixed mesh; with `zones` the hexes are zone `solid`, the rest `fluid`.
pub fn mixed_mesh(zones: bool) -> PolyMesh {
    let mut s = Soup {
        ids: HashMap::new(),
        cells: vec![],
        points: vec![],
        zones: vec![],
    };
    for k in 0..2 {
        for j in 0..2 {
            for i in 0..2 {
                let c: Vec<u32> = (0..8)
                    .map(|b| s.p(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1)))
                    .collect();
                let f = |a: [usize; 4]| a.iter().map(|&x| c[x]).collect::<Vec<u32>>();
                let faces = vec![
                    f([0, 2, 3, 1]),
                    f([4, 5, 7, 6]),
                    f([0, 1, 5, 4]),
                    f([2, 6, 7, 3]),
                    f([0, 4, 6, 2]),
                    f([1, 3, 7, 5]),
                ];
                s.cell(faces, 0);
            }
        }
    }
    for k in 0..2 {
        for j in 0..2 {
            for i in 2..4 {
                // Split along the diagonal (i, j) - (i+1, j+1).
                for tri in [[(0, 0), (1, 0), (1, 1)], [(0, 0), (1, 1), (0, 1)]] {
                    let b: Vec<u32> = tri.iter().map(|&(a, c)| s.p(i + a, j + c, k)).collect();
                    let t: Vec<u32> = tri.iter().map(|&(a, c)| s.p(i + a, j + c, k + 1)).collect();
                    let mut faces = vec![b.clone(), t.clone()];
                    for e in 0..3 {
                        let n = (e + 1) % 3;
                        faces.push(vec![b[e], b[n], t[n], t[e]]);
                    }
                    s.cell(faces, 1);
                }
            }
        }
    }
    for j in 0..2 {
        for i in 2..4 {
            let k = 2;
            // Kuhn: one tet per order of the three unit steps.
            for perm in [
                [0, 1, 2],
                [0, 2, 1],
                [1, 0, 2],
                [1, 2, 0],
                [2, 0, 1],
                [2, 1, 0],
            ] {
                let mut at = [i, j, k];
                let mut v = vec![s.p(at[0], at[1], at[2])];
                for &ax in &perm {
                    at[ax] += 1;
                    v.push(s.p(at[0], at[1], at[2]));
                }
                let faces = vec![
                    vec![v[0], v[1], v[2]],
                    vec![v[0], v[1], v[3]],
                    vec![v[0], v[2], v[3]],
                    vec![v[1], v[2], v[3]],
                ];
                s.cell(faces, 1);
            }
        }
    }
    // Faces seen once are boundary faces.
    let mut seen: HashMap<Vec<u32>, usize> = HashMap::new();
    for f in s.cells.iter().flatten() {
        let mut k = f.clone();
        k.sort_unstable();
        *seen.entry(k).or_default() += 1;
    }
    let mut soup = CellSoup::new();
    soup.points = s.points.clone();
    for (c, faces) in s.cells.iter().enumerate() {
        let labelled: Vec<(Vec<u32>, u32)> = faces
            .iter()
            .map(|f| {
                let mut k = f.clone();
                k.sort_unstable();
                let patch = if seen[&k] == 1 { 0 } else { NO_PATCH };
                (f.clone(), patch)
            })
            .collect();
        let zone = if zones { s.zones[c] } else { 0 };
        soup.add_cell(labelled.iter().map(|(f, p)| (&f[..], *p)), zone);
    }
    let patches = vec![PatchSpec::new("walls", PatchKind::Wall)];
    let names: Vec<String> = if zones {
        vec!["solid".into(), "fluid".into()]
    } else {
        vec![]
    };
    build_polymesh(&soup, &patches, &names).expect("the mixed test mesh builds")
}

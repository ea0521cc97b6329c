//! Groups checked shells into cavity regions: each region is one enclosing
//! shell (positive volume, normals inward) and the body shells (negative
//! volume) directly inside it. Containment is decided by exact ray parity:
//! segment–triangle classification with `orient3d`, with another ray when
//! one touches an edge or vertex.

use glam::DVec3;

use super::shell::Shell;
use crate::geom::intersect::{segment_triangle, SegTri};
use crate::geom::{Aabb, Bvh};

/// One connected cavity: an enclosing shell and the bodies inside it.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Indices into the shell list; the enclosing shell first.
    pub shells: Vec<u32>,
    /// Enclosing volume minus the bodies'.
    pub volume: f64,
}

/// Why shells could not be grouped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NestError {
    #[error("shell {shell} (volume {volume:.6e}, vertex {vertex} at {coord:?}) is a body not inside any cavity shell: its orientation, or the octant faces', is inconsistent")]
    OrphanBody {
        shell: u32,
        volume: f64,
        vertex: u32,
        coord: DVec3,
    },
    #[error("cavity shell {inner} (vertex at {coord:?}) lies directly inside cavity shell {outer} with no body between: orientations are inconsistent")]
    NestedCavity {
        inner: u32,
        outer: u32,
        coord: DVec3,
    },
    #[error("body shell {inner} (vertex at {coord:?}) lies directly inside body shell {outer}: orientations are inconsistent")]
    NestedBody {
        inner: u32,
        outer: u32,
        coord: DVec3,
    },
    #[error("could not decide containment of shell {shell} from vertex {coord:?}: every ray touched another shell's edge or vertex (shells touch or intersect there?)")]
    Undecided { shell: u32, coord: DVec3 },
}

/// Groups `shells` (over `tris`) into regions. Returns the regions in order
/// of their enclosing shell. Precondition: shells are closed, disjoint and
/// do not intersect.
pub fn group_regions(
    points: &[DVec3],
    tris: &[[u32; 3]],
    shells: &[Shell],
) -> Result<Vec<Region>, NestError> {
    let shell_box: Vec<Aabb> = shells
        .iter()
        .map(|sh| {
            Aabb::from_points(
                sh.triangles
                    .iter()
                    .flat_map(|&t| tris[t as usize].iter().map(|&v| &points[v as usize])),
            )
        })
        .collect();
    let probe: Vec<u32> = shells
        .iter()
        .map(|sh| tris[sh.triangles[0] as usize][0])
        .collect();
    // Only a shell whose box holds a probe can contain that probe's shell;
    // usually that is the one octant shell, so the ray tests touch only its
    // triangles.
    let candidates: Vec<Vec<u32>> = (0..shells.len())
        .map(|s| {
            let p = points[probe[s] as usize];
            (0..shells.len() as u32)
                .filter(|&t| t as usize != s && shell_box[t as usize].contains(p))
                .collect()
        })
        .collect();
    let mut is_target = vec![false; shells.len()];
    for c in candidates.iter().flatten() {
        is_target[*c as usize] = true;
    }
    let mut shell_of = vec![u32::MAX; tris.len()];
    for (s, sh) in shells.iter().enumerate() {
        for &t in &sh.triangles {
            shell_of[t as usize] = s as u32;
        }
    }
    let targets: Vec<u32> = (0..tris.len() as u32)
        .filter(|&t| shell_of[t as usize] != u32::MAX && is_target[shell_of[t as usize] as usize])
        .collect();
    let all = shell_box.iter().fold(Aabb::EMPTY, |a, b| a.union(b));
    // A hair of slack so the float slab test never drops a box the exact
    // segment test would hit at its rim.
    let slack = all.diagonal() * 1e-9;
    let boxes: Vec<Aabb> = targets
        .iter()
        .map(|&t| {
            Aabb::from_points(tris[t as usize].iter().map(|&v| &points[v as usize])).inflated(slack)
        })
        .collect();
    let bvh = Bvh::build(&boxes);
    let reach = all.diagonal() * 4.0 + 1.0;

    // Immediate container of each shell: the smallest containing one.
    let mut container: Vec<Option<u32>> = vec![None; shells.len()];
    for s in 0..shells.len() {
        if candidates[s].is_empty() {
            continue;
        }
        let p = points[probe[s] as usize];
        let ray = Ray {
            points,
            tris,
            targets: &targets,
            shell_of: &shell_of,
            bvh: &bvh,
        };
        let inside = ray
            .containing(&candidates[s], p, reach)
            .ok_or(NestError::Undecided {
                shell: s as u32,
                coord: p,
            })?;
        container[s] = inside.into_iter().min_by(|&a, &b| {
            shells[a as usize]
                .volume
                .abs()
                .total_cmp(&shells[b as usize].volume.abs())
        });
    }

    let mut regions: Vec<Region> = Vec::new();
    let mut region_of = vec![usize::MAX; shells.len()];
    for (s, sh) in shells.iter().enumerate() {
        if sh.volume <= 0.0 {
            continue;
        }
        if let Some(c) = container[s] {
            if shells[c as usize].volume > 0.0 {
                let v = tris[sh.triangles[0] as usize][0];
                return Err(NestError::NestedCavity {
                    inner: s as u32,
                    outer: c,
                    coord: points[v as usize],
                });
            }
        }
        region_of[s] = regions.len();
        regions.push(Region {
            shells: vec![s as u32],
            volume: sh.volume,
        });
    }
    for (s, sh) in shells.iter().enumerate() {
        if sh.volume > 0.0 {
            continue;
        }
        let v = tris[sh.triangles[0] as usize][0];
        match container[s] {
            None => {
                return Err(NestError::OrphanBody {
                    shell: s as u32,
                    volume: sh.volume,
                    vertex: v,
                    coord: points[v as usize],
                })
            }
            Some(c) if shells[c as usize].volume <= 0.0 => {
                return Err(NestError::NestedBody {
                    inner: s as u32,
                    outer: c,
                    coord: points[v as usize],
                })
            }
            Some(c) => {
                let r = &mut regions[region_of[c as usize]];
                r.shells.push(s as u32);
                r.volume += sh.volume;
            }
        }
    }
    Ok(regions)
}

/// Ray parity against the triangles of candidate container shells.
struct Ray<'a> {
    points: &'a [DVec3],
    tris: &'a [[u32; 3]],
    /// Global triangle id of each BVH primitive.
    targets: &'a [u32],
    shell_of: &'a [u32],
    bvh: &'a Bvh,
}

impl Ray<'_> {
    /// Which of `cands` contain `p`, by the parity of proper crossings along
    /// a ray; `None` when every ray tried touched an edge or vertex.
    fn containing(&self, cands: &[u32], p: DVec3, reach: f64) -> Option<Vec<u32>> {
        // Fixed, irrational-looking directions: a degenerate hit on one is
        // unlikely to repeat on the next.
        const DIRS: [[f64; 3]; 6] = [
            [0.5773, 0.5921, 0.5627],
            [-0.3713, 0.8129, 0.4488],
            [0.7013, -0.1234, -0.6963],
            [-0.2311, -0.6047, 0.7622],
            [0.9311, 0.2903, -0.2213],
            [-0.6180, -0.3819, -0.6872],
        ];
        for d in DIRS {
            let dir = DVec3::from(d).normalize() * reach;
            let q = p + dir;
            let mut parity = vec![false; cands.len()];
            let mut degenerate = false;
            self.bvh.ray_cast(p, dir, 1.0, |i, _| {
                let g = self.targets[i as usize];
                let k = cands.iter().position(|&c| c == self.shell_of[g as usize])?;
                if degenerate {
                    return None;
                }
                let t = self.tris[g as usize].map(|v| self.points[v as usize]);
                match segment_triangle(p, q, t[0], t[1], t[2]) {
                    SegTri::Disjoint => {}
                    SegTri::Proper => parity[k] ^= true,
                    SegTri::Touch | SegTri::Coplanar => degenerate = true,
                }
                None
            });
            if !degenerate {
                return Some(
                    cands
                        .iter()
                        .zip(&parity)
                        .filter(|(_, &odd)| odd)
                        .map(|(&c, _)| c)
                        .collect(),
                );
            }
        }
        None
    }
}

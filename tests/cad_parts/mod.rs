//! CAD-like test parts, generated: closed, outward-oriented triangulated
//! surfaces with sharp convex and concave edges, through-holes and chamfers
//! (a flanged ring with four bolt holes, a box with a through-slot and a
//! groove), written as ASCII STL.
//!
//! A part is a set of solid cells of a structured grid (Cartesian, or polar
//! and periodic in the angle) whose vertex positions come from a map; the
//! surface is every cell face between a solid and an empty cell, outward,
//! split into two triangles. A chamfer is a removed corner row of cells
//! whose concave corner vertex is moved onto the line between its two
//! neighbours, so the two notch faces become one 45° plane.
#![allow(dead_code)]

use glam::DVec3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A closed triangulated surface: points and outward triangles.
pub struct Part {
    pub points: Vec<DVec3>,
    pub tris: Vec<[u32; 3]>,
}

impl Part {
    /// Volume enclosed (outward normals: positive).
    pub fn volume(&self) -> f64 {
        self.tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.points[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Every edge used exactly once each way (closed and oriented).
    pub fn is_closed_and_oriented(&self) -> bool {
        let mut e: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &self.tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *e.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
            }
        }
        let mut uses: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &self.tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        e.values().all(|&v| v == 0) && uses.values().all(|&n| n == 2)
    }

    /// Write as ASCII STL, one solid named `name`.
    pub fn write_stl(&self, dir: &Path, name: &str) -> PathBuf {
        let mut s = format!("solid {name}\n");
        for t in &self.tris {
            s += " facet normal 0 0 0\n  outer loop\n";
            for &i in t {
                let p = self.points[i as usize];
                s += &format!("   vertex {:?} {:?} {:?}\n", p.x, p.y, p.z);
            }
            s += "  endloop\n endfacet\n";
        }
        s += &format!("endsolid {name}\n");
        let path = dir.join(format!("{name}.stl"));
        std::fs::write(&path, s).unwrap();
        path
    }
}

/// The boundary of the solid cells of an `n[0] x n[1] x n[2]` grid;
/// `periodic_j` joins index `j = n[1]` to `j = 0`. `pos` maps a vertex's
/// indices to its position; (i, j, k) must map to a right-handed frame.
fn cell_surface(
    n: [usize; 3],
    periodic_j: bool,
    solid: &dyn Fn([usize; 3]) -> bool,
    pos: &dyn Fn([usize; 3]) -> DVec3,
) -> Part {
    let is_solid = |c: [i64; 3]| -> bool {
        let mut c = c;
        if periodic_j {
            c[1] = c[1].rem_euclid(n[1] as i64);
        }
        (0..3).all(|a| c[a] >= 0 && (c[a] as usize) < n[a])
            && solid([c[0] as usize, c[1] as usize, c[2] as usize])
    };
    let mut ids: HashMap<[usize; 3], u32> = HashMap::new();
    let mut points = Vec::new();
    let mut vid = |mut v: [usize; 3]| -> u32 {
        if periodic_j {
            v[1] %= n[1];
        }
        *ids.entry(v).or_insert_with(|| {
            points.push(pos(v));
            (points.len() - 1) as u32
        })
    };
    let mut tris = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let c = [i, j, k];
                if !solid(c) {
                    continue;
                }
                for a in 0..3 {
                    let (u, v) = ((a + 1) % 3, (a + 2) % 3);
                    for hi in [false, true] {
                        let mut nb = [i as i64, j as i64, k as i64];
                        nb[a] += if hi { 1 } else { -1 };
                        if is_solid(nb) {
                            continue;
                        }
                        let corner = |du: usize, dv: usize| {
                            let mut x = c;
                            x[a] += hi as usize;
                            x[u] += du;
                            x[v] += dv;
                            x
                        };
                        let mut q =
                            [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)].map(&mut vid);
                        if !hi {
                            q.reverse();
                        }
                        tris.push([q[0], q[1], q[2]]);
                        tris.push([q[0], q[2], q[3]]);
                    }
                }
            }
        }
    }
    Part { points, tris }
}

/// Flanged ring (z up): bore radius 0.3, hub to radius 0.5 and height 0.6,
/// flange to radius 1.0 and thickness 0.2, four square bolt holes through
/// the flange, 45° chamfers on the flange rim and the hub's top edge.
/// Cells of 0.1 (radius, height) by 7.5° (angle).
pub fn flanged_ring() -> Part {
    let (nr, nt, nz) = (7, 48, 6); // r 0.3..1.0, z 0..0.6
    let r = |i: usize| 0.3 + 0.1 * i as f64;
    let z = |k: usize| 0.1 * k as f64;
    let solid = |c: [usize; 3]| {
        let [i, j, k] = c;
        let hub = i < 2; // r < 0.5
        let flange = k < 2; // z < 0.2
                            // Chamfer notches: hub top outer row, flange rim top row.
        if hub && i == 1 && k == nz - 1 {
            return false;
        }
        if !hub && i == nr - 1 && k == 1 {
            return false;
        }
        // Bolt holes: r 0.6..0.8, two angle cells at 0°, 90°, 180°, 270°.
        let bolt = (3..5).contains(&i) && (j % 12 == 0 || j % 12 == 1);
        hub || (flange && !bolt)
    };
    let pos = |v: [usize; 3]| {
        let [i, j, k] = v;
        let (mut rr, mut zz) = (r(i), z(k));
        // Concave corners of the chamfer notches move onto the chamfer line.
        if i == 1 && k == nz - 1 {
            rr += 0.05;
            zz += 0.05;
        }
        if i == nr - 1 && k == 1 {
            rr += 0.05;
            zz += 0.05;
        }
        let t = std::f64::consts::TAU * j as f64 / nt as f64;
        DVec3::new(rr * t.cos(), rr * t.sin(), zz)
    };
    cell_surface([nr, nt, nz], true, &solid, &pos)
}

/// Box 1.2 x 0.8 x 0.4 (corner at the origin) with a through-slot
/// (x 0.4..0.8, y 0.3..0.5), a groove across the top (x 0.1..0.2, 0.1
/// deep) and a 45° chamfer along the top edge at y = 0.8. Cells of 0.1.
pub fn slotted_box() -> Part {
    let n = [12, 8, 4];
    let solid = |c: [usize; 3]| {
        let [i, j, k] = c;
        let slot = (4..8).contains(&i) && (3..5).contains(&j);
        let groove = i == 1 && k == 3;
        let notch = j == 7 && k == 3;
        !(slot || groove || notch)
    };
    let pos = |v: [usize; 3]| {
        let [_, j, k] = v;
        let mut p = DVec3::new(v[0] as f64, j as f64, k as f64) * 0.1;
        // The chamfer's concave corner (j = 7, k = 3); the move stays in
        // its x plane, so the groove's walls stay flat.
        if j == 7 && k == 3 {
            p += DVec3::new(0.0, 0.05, 0.05);
        }
        p
    };
    cell_surface(n, false, &solid, &pos)
}

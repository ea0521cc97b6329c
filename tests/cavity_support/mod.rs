//! Hand-built cavity inputs for the cavity tests: blocks of axis-aligned
//! cells on an integer grid (with hanging points where sizes differ), a box
//! hole among them, and small triangulated fronts inside the hole.

#![allow(dead_code)]

use std::collections::HashMap;

use glam::DVec3;
use hexdom::cavity::OctantFace;
use hexdom::mesh::{CellSoup, NO_PATCH};

/// An axis-aligned cube cell: lower corner and edge length, grid units.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    pub lo: [i64; 3],
    pub size: i64,
}

/// Cells over a shared, deduplicated point array (grid units times `scale`).
pub struct Block {
    pub cells: Vec<Cell>,
    pub keys: Vec<[i64; 3]>,
    pub points: Vec<DVec3>,
    pub scale: f64,
}

impl Block {
    /// Registers every cell corner as a point.
    pub fn new(cells: Vec<Cell>, scale: f64) -> Block {
        let mut index = HashMap::new();
        let mut keys = Vec::new();
        for c in &cells {
            for k in 0..8 {
                let key = [
                    c.lo[0] + c.size * (k & 1),
                    c.lo[1] + c.size * ((k >> 1) & 1),
                    c.lo[2] + c.size * ((k >> 2) & 1),
                ];
                index.entry(key).or_insert_with(|| {
                    keys.push(key);
                    keys.len() - 1
                });
            }
        }
        let points = keys
            .iter()
            .map(|k| DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) * scale)
            .collect();
        Block {
            cells,
            keys,
            points,
            scale,
        }
    }

    /// The six faces of cell `c`, each with every grid point on its
    /// perimeter (hanging points included), oriented out of the cell, and the
    /// outward axis as (axis, +1/-1).
    pub fn cell_faces(&self, c: usize) -> Vec<(Vec<u32>, usize, i64)> {
        let cell = self.cells[c];
        let mut out = Vec::new();
        for d in 0..3 {
            for side in [-1i64, 1] {
                let (u, v) = ((d + 1) % 3, (d + 2) % 3);
                let plane = cell.lo[d] + if side > 0 { cell.size } else { 0 };
                let (u0, v0) = (cell.lo[u], cell.lo[v]);
                let (u1, v1) = (u0 + cell.size, v0 + cell.size);
                // Perimeter position, counter-clockwise in (u, v).
                let mut on: Vec<(i64, i64, u32)> = Vec::new();
                for (i, k) in self.keys.iter().enumerate() {
                    if k[d] != plane || k[u] < u0 || k[u] > u1 || k[v] < v0 || k[v] > v1 {
                        continue;
                    }
                    let key = if k[v] == v0 && k[u] < u1 {
                        (0, k[u] - u0)
                    } else if k[u] == u1 && k[v] < v1 {
                        (1, k[v] - v0)
                    } else if k[v] == v1 && k[u] > u0 {
                        (2, u1 - k[u])
                    } else if k[u] == u0 && k[v] > v0 {
                        (3, v1 - k[v])
                    } else {
                        continue; // strictly inside the face
                    };
                    on.push((key.0, key.1, i as u32));
                }
                on.sort();
                let mut verts: Vec<u32> = on.into_iter().map(|x| x.2).collect();
                if side < 0 {
                    verts.reverse();
                }
                out.push((verts, d, side));
            }
        }
        out
    }

    /// Faces of the cells whose outside (just past the face centre) lies in
    /// the open box `hole` (grid units), as cavity input.
    pub fn exposed_faces(&self, hole: ([f64; 3], [f64; 3])) -> Vec<OctantFace> {
        let mut out = Vec::new();
        for c in 0..self.cells.len() {
            for (verts, d, side) in self.cell_faces(c) {
                if self.faces_hole(c, d, side, hole) {
                    out.push(OctantFace {
                        verts,
                        cell: c as u32,
                    });
                }
            }
        }
        out
    }

    fn faces_hole(&self, c: usize, d: usize, side: i64, hole: ([f64; 3], [f64; 3])) -> bool {
        let cell = self.cells[c];
        let mut q = [0.0; 3];
        for (a, qa) in q.iter_mut().enumerate() {
            *qa = cell.lo[a] as f64 + 0.5 * cell.size as f64;
        }
        q[d] += side as f64 * 0.5 * cell.size as f64 + side as f64 * 1e-3;
        (0..3).all(|a| q[a] > hole.0[a] && q[a] < hole.1[a])
    }

    /// All cells as a `CellSoup` (exposed and outer faces get patch 0, the
    /// rest `NO_PATCH`), and the soup face ids of the faces facing `hole`.
    pub fn soup(&self, hole: ([f64; 3], [f64; 3])) -> (CellSoup, Vec<u32>) {
        let mut soup = CellSoup::new();
        soup.points = self.points.clone();
        let mut exposed = Vec::new();
        for c in 0..self.cells.len() {
            let faces = self.cell_faces(c);
            let first = soup.n_faces() as u32;
            for (i, (_, d, side)) in faces.iter().enumerate() {
                if self.faces_hole(c, *d, *side, hole) {
                    exposed.push(first + i as u32);
                }
            }
            soup.add_cell(faces.iter().map(|f| (f.0.as_slice(), NO_PATCH)), 0);
        }
        (soup, exposed)
    }
}

/// Every cell of an `n`×`n`×`n` block of cubes of size `size` from the
/// origin, except those for which `skip(lo)` holds.
pub fn cube_block(n: i64, size: i64, skip: impl Fn([i64; 3]) -> bool) -> Vec<Cell> {
    let mut cells = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let lo = [i * size, j * size, k * size];
                if !skip(lo) {
                    cells.push(Cell { lo, size });
                }
            }
        }
    }
    cells
}

/// Splits `cell` into its eight children.
pub fn children(cell: Cell) -> Vec<Cell> {
    let h = cell.size / 2;
    (0..8)
        .map(|k| Cell {
            lo: [
                cell.lo[0] + h * (k & 1),
                cell.lo[1] + h * ((k >> 1) & 1),
                cell.lo[2] + h * ((k >> 2) & 1),
            ],
            size: h,
        })
        .collect()
}

/// Appends an octahedron of radius `r` about `c` to `points`; returns its
/// triangles with normals pointing out of it (into the cavity around it).
pub fn octahedron(points: &mut Vec<DVec3>, c: DVec3, r: f64) -> Vec<[u32; 3]> {
    let b = points.len() as u32;
    for d in [
        DVec3::X,
        -DVec3::X,
        DVec3::Y,
        -DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
    ] {
        points.push(c + d * r);
    }
    // +x 0, -x 1, +y 2, -y 3, +z 4, -z 5
    let t = [
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    t.iter().map(|t| [t[0] + b, t[1] + b, t[2] + b]).collect()
}

/// Appends a latitude–longitude hemisphere (z ≥ c.z) of radius `r` about
/// `c` to `points`, its rim exactly on the plane z = c.z; returns its
/// triangles (normals outward) and its rim vertex ids in counter-clockwise
/// order seen from +z.
pub fn hemisphere(
    points: &mut Vec<DVec3>,
    c: DVec3,
    r: f64,
    n_around: u32,
    n_rings: u32,
) -> (Vec<[u32; 3]>, Vec<u32>) {
    let base = points.len() as u32;
    let ring = |i: u32, j: u32| base + i * n_around + (j % n_around);
    for i in 0..n_rings {
        let phi = std::f64::consts::FRAC_PI_2 * i as f64 / n_rings as f64;
        for j in 0..n_around {
            let th = std::f64::consts::TAU * j as f64 / n_around as f64;
            let mut p = c + r * DVec3::new(phi.cos() * th.cos(), phi.cos() * th.sin(), phi.sin());
            if i == 0 {
                p.z = c.z;
            }
            points.push(p);
        }
    }
    let pole = points.len() as u32;
    points.push(c + DVec3::Z * r);
    let mut tris = Vec::new();
    for i in 0..n_rings - 1 {
        for j in 0..n_around {
            let (a, b, cc, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j + 1),
                ring(i + 1, j),
            );
            tris.push([a, b, cc]);
            tris.push([a, cc, d]);
        }
    }
    for j in 0..n_around {
        tris.push([ring(n_rings - 1, j), ring(n_rings - 1, j + 1), pole]);
    }
    let rim = (0..n_around).map(|j| ring(0, j)).collect();
    (tris, rim)
}

/// Volume enclosed by closed triangles with outward normals.
pub fn volume_outward(points: &[DVec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let (a, b, c) = (
                points[t[0] as usize],
                points[t[1] as usize],
                points[t[2] as usize],
            );
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// Area vector of a polygon (Newell), exact for planar polygons up to round-off.
pub fn polygon_area(points: &[DVec3], verts: &[u32]) -> DVec3 {
    let o = points[verts[0] as usize];
    let mut a = DVec3::ZERO;
    for i in 1..verts.len() - 1 {
        let (p, q) = (points[verts[i] as usize], points[verts[i + 1] as usize]);
        a += 0.5 * (p - o).cross(q - o);
    }
    a
}

/// Appends a quarter sphere (y ≥ c.y, z ≥ c.z) of radius `r` about `c`,
/// its rims exactly on the planes y = c.y and z = c.z; returns its triangles
/// (normals outward), its rim on z = c.z (from +x to -x) and its rim on
/// y = c.y (from +x over the pole to -x).
pub fn quarter_sphere(
    points: &mut Vec<DVec3>,
    c: DVec3,
    r: f64,
    n_th: u32,
    n_rings: u32,
) -> (Vec<[u32; 3]>, Vec<u32>, Vec<u32>) {
    let base = points.len() as u32;
    let w = n_th + 1;
    let ring = |i: u32, j: u32| base + i * w + j;
    for i in 0..n_rings {
        let phi = std::f64::consts::FRAC_PI_2 * i as f64 / n_rings as f64;
        for j in 0..w {
            let th = std::f64::consts::PI * j as f64 / n_th as f64;
            let mut p = c + r * DVec3::new(phi.cos() * th.cos(), phi.cos() * th.sin(), phi.sin());
            if i == 0 {
                p.z = c.z;
            }
            if j == 0 || j == n_th {
                p.y = c.y;
            }
            points.push(p);
        }
    }
    let pole = points.len() as u32;
    points.push(c + DVec3::Z * r);
    let mut tris = Vec::new();
    for i in 0..n_rings - 1 {
        for j in 0..n_th {
            let (a, b, cc, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j + 1),
                ring(i + 1, j),
            );
            tris.push([a, b, cc]);
            tris.push([a, cc, d]);
        }
    }
    for j in 0..n_th {
        tris.push([ring(n_rings - 1, j), ring(n_rings - 1, j + 1), pole]);
    }
    let rim_z = (0..w).map(|j| ring(0, j)).collect();
    let mut rim_y: Vec<u32> = (0..n_rings).map(|i| ring(i, 0)).collect();
    rim_y.push(pole);
    rim_y.extend((0..n_rings).rev().map(|i| ring(i, n_th)));
    (tris, rim_z, rim_y)
}

/// A uniform `n`³ grid of unit cubes with the cells where `removed(cell)`
/// holds carved out: the grid points and the kept cells' faces that face a
/// removed cell (oriented out of the kept cell), each with the kept cell's
/// linear id. Fast enough for large blocks (no hanging points).
pub fn carved_grid(n: i64, removed: impl Fn([i64; 3]) -> bool) -> (Vec<DVec3>, Vec<OctantFace>) {
    let m = n + 1;
    let pid = |x: i64, y: i64, z: i64| (x + m * (y + m * z)) as u32;
    let mut points = Vec::with_capacity((m * m * m) as usize);
    for z in 0..m {
        for y in 0..m {
            for x in 0..m {
                points.push(DVec3::new(x as f64, y as f64, z as f64));
            }
        }
    }
    let inside = |c: [i64; 3]| c.iter().all(|&x| (0..n).contains(&x));
    let mut faces = Vec::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let k = [x, y, z];
                if removed(k) {
                    continue;
                }
                for d in 0..3 {
                    for side in [-1i64, 1] {
                        let mut r = k;
                        r[d] += side;
                        if !inside(r) || !removed(r) {
                            continue;
                        }
                        let (u, v) = ((d + 1) % 3, (d + 2) % 3);
                        let at = |du: i64, dv: i64| {
                            let mut p = k;
                            p[d] += (side > 0) as i64;
                            p[u] += du;
                            p[v] += dv;
                            pid(p[0], p[1], p[2])
                        };
                        let mut verts = vec![at(0, 0), at(1, 0), at(1, 1), at(0, 1)];
                        if side < 0 {
                            verts.reverse();
                        }
                        faces.push(OctantFace {
                            verts,
                            cell: (x + n * (y + n * z)) as u32,
                        });
                    }
                }
            }
        }
    }
    (points, faces)
}

/// Appends a latitude–longitude sphere of radius `r` about `c`; returns its
/// triangles with normals outward.
pub fn sphere(
    points: &mut Vec<DVec3>,
    c: DVec3,
    r: f64,
    n_around: u32,
    n_rings: u32,
) -> Vec<[u32; 3]> {
    let base = points.len() as u32;
    // Rings 1..n_rings-1 between the poles.
    let ring = |i: u32, j: u32| base + 2 + (i - 1) * n_around + (j % n_around);
    points.push(c - DVec3::Z * r);
    points.push(c + DVec3::Z * r);
    for i in 1..n_rings {
        let phi = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / n_rings as f64;
        for j in 0..n_around {
            let th = std::f64::consts::TAU * j as f64 / n_around as f64;
            points.push(c + r * DVec3::new(phi.cos() * th.cos(), phi.cos() * th.sin(), phi.sin()));
        }
    }
    let mut tris = Vec::new();
    for j in 0..n_around {
        tris.push([base, ring(1, j + 1), ring(1, j)]);
        tris.push([ring(n_rings - 1, j), ring(n_rings - 1, j + 1), base + 1]);
    }
    for i in 1..n_rings - 1 {
        for j in 0..n_around {
            let (a, b, cc, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j + 1),
                ring(i + 1, j),
            );
            tris.push([a, b, cc]);
            tris.push([a, cc, d]);
        }
    }
    tris
}

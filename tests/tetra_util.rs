//! Shared helpers for the tetra tests: surface builders (with points merged
//! by coordinates), a seeded RNG, and the property checks every fill
//! must pass. Compiled into each `tetra_*` test through `#[path]`.
#![allow(dead_code)]

use glam::DVec3;
use hexdom::geom::predicates::orient3d;
use hexdom::tetra::{enclosed_volume, TetFill};
use std::collections::HashMap;

/// Triangle soup with points merged by coordinates (to 1e-9).
#[derive(Default)]
pub struct Shell {
    pub points: Vec<DVec3>,
    pub tris: Vec<[u32; 3]>,
    ids: HashMap<[i64; 3], u32>,
}

impl Shell {
    pub fn point(&mut self, p: DVec3) -> u32 {
        // Merge points equal to 1e-9 (builders reach a point by different
        // float paths); the first coordinates win.
        let key = [p.x, p.y, p.z].map(|c| (c * 1e9).round() as i64);
        if let Some(&i) = self.ids.get(&key) {
            return i;
        }
        let i = self.points.len() as u32;
        self.points.push(p);
        self.ids.insert(key, i);
        i
    }

    /// Add triangle `abc` (normal by the right-hand rule, into the region).
    pub fn tri(&mut self, a: DVec3, b: DVec3, c: DVec3) {
        let t = [self.point(a), self.point(b), self.point(c)];
        self.tris.push(t);
    }

    /// Rectangle `o + (i/nu) u + (j/nv) v` split into `nu × nv` quads, each
    /// cut into two triangles along the diagonal `diag(i, j)` picks; the
    /// normal is `u × v`.
    pub fn grid(
        &mut self,
        o: DVec3,
        u: DVec3,
        v: DVec3,
        nu: usize,
        nv: usize,
        diag: &mut dyn FnMut(usize, usize) -> bool,
    ) {
        let p = |i: usize, j: usize| o + u * (i as f64 / nu as f64) + v * (j as f64 / nv as f64);
        for i in 0..nu {
            for j in 0..nv {
                let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
                if diag(i, j) {
                    self.tri(a, b, c);
                    self.tri(a, c, d);
                } else {
                    self.tri(a, b, d);
                    self.tri(b, c, d);
                }
            }
        }
    }

    /// The six faces of box `[lo, hi]` gridded `n` cells per axis, normals
    /// pointing into the box (`inward`) or out of it.
    pub fn box_faces(
        &mut self,
        lo: DVec3,
        hi: DVec3,
        n: [usize; 3],
        inward: bool,
        diag: &mut dyn FnMut(usize, usize) -> bool,
    ) {
        let d = hi - lo;
        let e = [DVec3::X * d.x, DVec3::Y * d.y, DVec3::Z * d.z];
        let centre = (lo + hi) / 2.0;
        for axis in 0..3 {
            let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
            for side in [lo, lo + e[axis]] {
                let (u, v, nu, nv) = (e[a1], e[a2], n[a1], n[a2]);
                let fc = side + 0.5 * (u + v);
                let into = u.cross(v).dot(centre - fc) > 0.0;
                if into == inward {
                    self.grid(side, u, v, nu, nv, diag);
                } else {
                    self.grid(side, v, u, nv, nu, &mut |i, j| diag(j, i));
                }
            }
        }
    }
}

/// Icosphere subdivided `levels` times (`surface::shapes::icosphere_levels`),
/// radius `r` about `c`, with normals pointing out of the sphere.
pub fn icosphere(shell: &mut Shell, c: DVec3, r: f64, levels: u32) {
    let s = hexdom::surface::shapes::icosphere_levels(c, r, levels, "sphere");
    for t in 0..s.triangles.len() {
        let [a, b, cc] = s.corners(t);
        // The outward normal points away from the centre.
        assert!((b - a).cross(cc - a).dot(a + b + cc - 3.0 * c) > 0.0);
        shell.tri(a, b, cc);
    }
}

/// splitmix64: small, seeded, reproducible.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn bool(&mut self) -> bool {
        self.next_u64() & 1 == 1
    }
}

/// Assert every property a fill must have: all tets positive (exact), each
/// boundary triangle the face of exactly one tet lying on its normal side,
/// every other face shared by exactly two tets, and the tet volumes summing
/// to the enclosed volume to 1e-9 relative.
pub fn check_fill(points: &[DVec3], boundary: &[[u32; 3]], fill: &TetFill) {
    let n0 = points.len();
    let p = |i: u32| {
        if (i as usize) < n0 {
            points[i as usize]
        } else {
            fill.new_points[i as usize - n0]
        }
    };
    let mut faces: HashMap<[u32; 3], Vec<(usize, u32)>> = HashMap::new();
    let mut vol = 0.0;
    for (ti, t) in fill.tets.iter().enumerate() {
        for &i in t {
            assert!(
                (i as usize) < n0 + fill.new_points.len(),
                "tet {ti} has bad point {i}"
            );
        }
        let [a, b, c, d] = t.map(p);
        let o = orient3d(a, b, c, d);
        assert!(o > 0.0, "tet {ti} {t:?} not positive ({o})");
        vol += o / 6.0;
        for (k, opp) in [
            ([0, 1, 2], 3),
            ([0, 3, 1], 2),
            ([1, 3, 2], 0),
            ([0, 2, 3], 1),
        ] {
            let mut key = [t[k[0]], t[k[1]], t[k[2]]];
            key.sort_unstable();
            faces.entry(key).or_default().push((ti, t[opp]));
        }
    }
    for (bi, b) in boundary.iter().enumerate() {
        let mut key = *b;
        key.sort_unstable();
        let uses = faces.remove(&key).unwrap_or_default();
        assert_eq!(
            uses.len(),
            1,
            "boundary triangle {bi} used by {} tets",
            uses.len()
        );
        let [x, y, z] = b.map(p);
        assert!(
            orient3d(x, y, z, p(uses[0].1)) > 0.0,
            "boundary triangle {bi}: its tet lies on the wrong side"
        );
    }
    for (f, uses) in &faces {
        assert_eq!(
            uses.len(),
            2,
            "interior face {f:?} shared by {} tets",
            uses.len()
        );
    }
    let want = enclosed_volume(points, boundary);
    assert!(
        ((vol - want) / want).abs() < 1e-9,
        "volume {vol} != enclosed {want}"
    );
}

/// Size at the nearest dumped point (`tetra::dump` cavities carry the
/// size at each point), from a uniform hash grid.
pub fn nearest_size(points: &[DVec3], sizes: &[f64]) -> impl Fn(DVec3) -> f64 + Sync {
    let cell = sizes
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .max(1e-12)
        * 2.0;
    let key = move |p: DVec3| {
        let q = (p / cell).floor();
        (q.x as i64, q.y as i64, q.z as i64)
    };
    let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<usize>> = Default::default();
    for (i, p) in points.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(i);
    }
    let points = points.to_vec();
    let sizes = sizes.to_vec();
    move |p: DVec3| {
        let (x, y, z) = key(p);
        for r in 1..64i64 {
            let mut best = (f64::INFINITY, 0usize);
            for i in x - r..=x + r {
                for j in y - r..=y + r {
                    for k in z - r..=z + r {
                        for &n in grid.get(&(i, j, k)).into_iter().flatten() {
                            let d = (points[n] - p).length_squared();
                            if d < best.0 {
                                best = (d, n);
                            }
                        }
                    }
                }
            }
            if best.0.is_finite() {
                return sizes[best.1];
            }
        }
        sizes[0]
    }
}

/// A cavity stored in `tests/data` (dumped by the pipeline with
/// `HEXDOM_TETRA_DUMP`).
pub fn stored_cavity(name: &str) -> hexdom::tetra::dump::CavityDump {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    hexdom::tetra::dump::read_cavity(&path).expect("readable cavity dump")
}

/// Tets with two of their faces on boundary triangles of one outer cell
/// (the same outer centre): OpenFOAM flags two cells joined by more than
/// one face.
pub fn tets_on_one_outer_cell_twice(
    c: &hexdom::tetra::dump::CavityDump,
    tets: &[[u32; 4]],
) -> usize {
    let key = |mut t: [u32; 3]| {
        t.sort_unstable();
        t
    };
    let outer: HashMap<[u32; 3], [u64; 3]> = c
        .boundary
        .iter()
        .zip(&c.outer_centres)
        .filter(|(_, o)| o.is_finite())
        .map(|(t, o)| (key(*t), o.to_array().map(f64::to_bits)))
        .collect();
    tets.iter()
        .filter(|t| {
            let cells: Vec<[u64; 3]> = (0..4)
                .filter_map(|i| outer.get(&key([t[(i + 1) % 4], t[(i + 2) % 4], t[(i + 3) % 4]])))
                .copied()
                .collect();
            (0..cells.len()).any(|i| cells[i + 1..].contains(&cells[i]))
        })
        .count()
}

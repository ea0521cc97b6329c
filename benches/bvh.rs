//! Benchmark: the surface BVH — build over a 1.3 M-triangle sphere
//! (`HEXDOM_BENCH_LEVEL`, default 8 subdivisions of the icosahedron), then
//! nearest-triangle queries from points near the surface (what layer
//! proximity and remesh projection ask) and ray casts from points outside
//! toward the centre (what layer collision asks). Prints queries per second
//! (wall time, one thread: run it on an idle machine).

use glam::DVec3;
use hexdom::geom::aabb::Aabb;
use hexdom::geom::bvh::Bvh;
use hexdom::geom::triangle::{closest_point, ray_hit};
use hexdom::surface::shapes::icosphere_levels;
use std::time::Instant;

/// A deterministic point sequence (a 64-bit LCG), uniform in [-1, 1]³.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    fn dir(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(self.unit(), self.unit(), self.unit());
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

fn main() {
    let level: u32 = std::env::var("HEXDOM_BENCH_LEVEL")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    let s = icosphere_levels(DVec3::ZERO, 1.0, level, "s");
    let n = s.triangles.len();
    let tri = |i: u32| s.corners(i as usize);
    let t0 = Instant::now();
    let boxes: Vec<Aabb> = (0..n as u32)
        .map(|i| {
            let [a, b, c] = tri(i);
            Aabb::from_points([a, b, c].iter())
        })
        .collect();
    let bvh = Bvh::build(&boxes);
    let build = t0.elapsed().as_secs_f64();
    println!(
        "bvh: {n} triangles built in {build:.3} s ({:.2} M triangles/s)",
        n as f64 / build / 1e6
    );

    let queries = 200_000;
    let mut rng = Lcg(7);
    let pts: Vec<DVec3> = (0..queries)
        .map(|_| rng.dir() * (1.0 + 0.01 * rng.unit()))
        .collect();
    let t0 = Instant::now();
    let mut found = 0usize;
    for &p in &pts {
        let hit = bvh.nearest(p, 0.1, |i| {
            let [a, b, c] = tri(i);
            closest_point(p, a, b, c).distance_squared(p)
        });
        found += hit.is_some() as usize;
    }
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "nearest: {queries} queries in {secs:.3} s ({:.2} M/s), {found} found",
        queries as f64 / secs / 1e6
    );

    let t0 = Instant::now();
    let mut hits = 0usize;
    for &p in &pts {
        let o = p * 2.0;
        let d = -p;
        let hit = bvh.ray_cast(o, d, 2.0, |i, tmax| {
            let [a, b, c] = tri(i);
            ray_hit(o, d, a, b, c, tmax)
        });
        hits += hit.is_some() as usize;
    }
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "ray cast: {queries} rays in {secs:.3} s ({:.2} M/s), {hits} hit",
        queries as f64 / secs / 1e6
    );
    assert_eq!(
        found, queries,
        "every near-surface point has a nearest triangle"
    );
    assert_eq!(hits, queries, "every inward ray hits the sphere");
}

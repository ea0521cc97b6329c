//! Layer spacing: the requested cumulative heights of each column (geometric
//! from the first height, or with the growth solved from a total thickness,
//! optionally with the last layer raised toward the local surface size),
//! blended over `blend_rings` rings of columns where patches with
//! different specs meet (first height and growth; the layer count steps),
//! and the heights a
//! column actually gets once its thickness is limited.

use super::topology::Topology;
use super::{LayerParams, LayerSpec, Shortfall};
use crate::surface::Surface;

/// Requested heights of every column.
#[derive(Clone, Debug, Default)]
pub struct Plan {
    /// Requested layer count of each column.
    pub layers: Vec<u32>,
    /// Requested cumulative wall-normal heights of column `c`:
    /// `cum[cum_start[c]..cum_start[c + 1]]`, `layers[c] + 1` values from 0.
    pub cum_start: Vec<u32>,
    pub cum: Vec<f64>,
    pub shortfall: Vec<Shortfall>,
    /// Mean length of the wall edges at each column.
    pub edge_len: Vec<f64>,
}

impl Plan {
    /// Requested cumulative heights of column `c`.
    pub fn cum_of(&self, c: usize) -> &[f64] {
        &self.cum[self.cum_start[c] as usize..self.cum_start[c + 1] as usize]
    }

    /// Requested total thickness of column `c`.
    pub fn total(&self, c: usize) -> f64 {
        *self.cum_of(c).last().unwrap()
    }

    /// Cumulative heights column `c` gets with total thickness limited to
    /// `allowed`, written to `out` (cleared first). Returns the count of
    /// layers that fit.
    pub fn limited(&self, c: usize, allowed: f64, out: &mut Vec<f64>) -> u32 {
        out.clear();
        let req = self.cum_of(c);
        let total = *req.last().unwrap();
        // Round-off below the request is not a shortfall.
        if allowed >= total * (1.0 - 1e-9) {
            out.extend_from_slice(req);
            return self.layers[c];
        }
        match self.shortfall[c] {
            Shortfall::ScaleAll => {
                let s = allowed / total;
                out.extend(req.iter().map(|h| h * s));
                self.layers[c]
            }
            Shortfall::KeepFirstHeight => {
                let n = req
                    .iter()
                    .skip(1)
                    .take_while(|&&h| h <= allowed * (1.0 + 1e-9))
                    .count();
                if n == 0 {
                    out.extend_from_slice(&[0.0, allowed]);
                    1
                } else {
                    out.extend_from_slice(&req[..=n]);
                    n as u32
                }
            }
        }
    }
}

/// The growth ratio that makes `layers` layers from `h0` sum to `total`.
pub fn solve_growth(layers: u32, h0: f64, total: f64) -> f64 {
    let sum = |r: f64| (0..layers).map(|k| h0 * r.powi(k as i32)).sum::<f64>();
    let (mut lo, mut hi) = (1e-3f64, 1e3f64);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if sum(mid) < total {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

/// First height and growth of a spec (growth solved from the total
/// thickness when one is given; one layer is always `first_height`).
pub fn first_and_growth(s: &LayerSpec) -> (f64, f64) {
    match s.total_thickness {
        Some(t) if s.layers > 1 => (s.first_height, solve_growth(s.layers, s.first_height, t)),
        _ => (s.first_height, s.growth),
    }
}

/// Ring distance (column graph steps, up to `rings`) from every column to
/// the nearest column touching each spec group, and each column's spec
/// groups' first heights and growths blended by weight `1 - d / rings`:
/// equal at a seam, the column's own spec `rings` rings away, monotone in
/// between. Returns per column (first height, growth).
fn blended(topo: &Topology, params: &LayerParams, rings: u32) -> Vec<(f64, f64)> {
    let nc = topo.n_cols();
    // Spec groups: patches with equal specs blend as one.
    let mut groups: Vec<LayerSpec> = Vec::new();
    let mut group_of = vec![u32::MAX; params.specs.len()];
    for (p, s) in params.specs.iter().enumerate() {
        if let Some(s) = s {
            let g = groups.iter().position(|x| x == s).unwrap_or_else(|| {
                groups.push(*s);
                groups.len() - 1
            });
            group_of[p] = g as u32;
        }
    }
    let fg: Vec<(f64, f64)> = groups.iter().map(first_and_growth).collect();
    let touching = |c: usize| -> Vec<u32> {
        let mut g: Vec<u32> = topo
            .faces_of(c)
            .iter()
            .map(|&(f, _)| group_of[topo.faces[f as usize].patch as usize])
            .collect();
        g.sort_unstable();
        g.dedup();
        g
    };
    let mut out: Vec<(f64, f64)> = (0..nc)
        .map(|c| {
            let g = touching(c);
            let n = g.len() as f64;
            g.iter().fold((0.0, 0.0), |(h, r), &i| {
                (h + fg[i as usize].0 / n, r + fg[i as usize].1 / n)
            })
        })
        .collect();
    if groups.len() < 2 || rings == 0 {
        return out;
    }
    // A breadth-first search per group from the columns touching it,
    // `rings` deep: only columns near a seam see a second group.
    let touch: Vec<Vec<u32>> = (0..nc).map(touching).collect();
    if touch.iter().all(|t| t.len() < 2) {
        return out;
    }
    let mut dist: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nc];
    for g in 0..groups.len() as u32 {
        let mut d = rustc_hash::FxHashMap::<u32, u32>::default();
        let mut frontier: Vec<u32> = (0..nc as u32)
            .filter(|&c| touch[c as usize].contains(&g))
            .collect();
        for &c in &frontier {
            d.insert(c, 0);
        }
        for ring in 1..rings {
            let mut next = Vec::new();
            for &c in &frontier {
                for &u in topo.nbrs_of(c as usize) {
                    if let std::collections::hash_map::Entry::Vacant(e) = d.entry(u) {
                        e.insert(ring);
                        next.push(u);
                    }
                }
            }
            frontier = next;
        }
        for (c, k) in d {
            dist[c as usize].push((g, k));
        }
    }
    for c in 0..nc {
        if dist[c].len() < 2 {
            continue;
        }
        let (mut h, mut r, mut w) = (0.0, 0.0, 0.0);
        for &(g, k) in &dist[c] {
            let wt = 1.0 - k as f64 / rings as f64;
            h += wt * fg[g as usize].0;
            r += wt * fg[g as usize].1;
            w += wt;
        }
        out[c] = (h / w, r / w);
    }
    out
}

/// Requested heights of every column of `topo`. Precondition: specs validated.
pub fn plan(surface: &Surface, topo: &Topology, params: &LayerParams) -> Plan {
    let pts = &surface.points;
    let nc = topo.n_cols();
    let mut p = Plan {
        layers: Vec::with_capacity(nc),
        cum_start: Vec::with_capacity(nc + 1),
        cum: Vec::with_capacity(nc * 9),
        shortfall: Vec::with_capacity(nc),
        edge_len: Vec::with_capacity(nc),
    };
    let blend = blended(topo, params, params.blend_rings);
    p.cum_start.push(0);
    for (c, &(h0, r)) in blend.iter().enumerate() {
        let faces = topo.faces_of(c);
        let (mut n, mut last) = (0u32, None::<f64>);
        let mut shortfall = None;
        let mut elen = 0.0;
        for &(f, k) in faces {
            let of = &topo.faces[f as usize];
            let s = params.specs[of.patch as usize].as_ref().unwrap();
            n = n.max(s.layers);
            if let Some(x) = s.last_layer_to_surface {
                last = Some(last.map_or(x, |y: f64| y.max(x)));
            }
            shortfall.get_or_insert(s.shortfall);
            let q = pts[of.v[k as usize] as usize];
            elen += (pts[of.v[(k as usize + 1) % 3] as usize] - q).length()
                + (pts[of.v[(k as usize + 2) % 3] as usize] - q).length();
        }
        let m = faces.len() as f64;
        let elen = elen / (2.0 * m);
        let mut h = h0;
        let mut acc = 0.0;
        p.cum.push(0.0);
        for k in 0..n {
            let mut layer = h;
            if k + 1 == n {
                if let Some(frac) = last {
                    layer = (frac * elen).clamp(layer, layer * params.last_layer_max_jump);
                }
            }
            acc += layer;
            p.cum.push(acc);
            h *= r;
        }
        p.cum_start.push(p.cum.len() as u32);
        p.layers.push(n);
        p.shortfall.push(shortfall.unwrap_or_default());
        p.edge_len.push(elen);
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn growth_from_total_sums_to_total() {
        let r = solve_growth(8, 0.004, 0.2);
        let s: f64 = (0..8).map(|k| 0.004 * r.powi(k)).sum();
        assert!((s - 0.2).abs() < 1e-12, "{s}");
        assert!(r > 1.0);
    }

    #[test]
    fn keep_first_height_drops_outer_layers() {
        let p = Plan {
            layers: vec![3],
            cum_start: vec![0, 4],
            cum: vec![0.0, 1.0, 3.0, 7.0],
            shortfall: vec![Shortfall::KeepFirstHeight],
            edge_len: vec![1.0],
        };
        let mut out = Vec::new();
        assert_eq!(p.limited(0, 5.0, &mut out), 2);
        assert_eq!(out, vec![0.0, 1.0, 3.0]);
        assert_eq!(p.limited(0, 0.5, &mut out), 1);
        assert_eq!(out, vec![0.0, 0.5]);
        let mut q = p.clone();
        q.shortfall[0] = Shortfall::ScaleAll;
        assert_eq!(q.limited(0, 3.5, &mut out), 3);
        assert_eq!(out, vec![0.0, 0.5, 1.5, 3.5]);
    }
}

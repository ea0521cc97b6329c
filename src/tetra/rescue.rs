//! Last-resort closing of small pockets: when a connected group of open
//! front faces keeps failing, look for one interior point that sees every
//! face of the group (the pocket is star-shaped from it) and connect all
//! faces to it. The point is found by maximising the smallest signed
//! distance to the faces' planes (the Chebyshev centre of the kernel) with
//! a subgradient ascent; the signs that decide are then checked exactly,
//! and every new tet is checked against the front like any other.

use super::advance::Mesher;
use crate::geom::predicates::orient3d;
use glam::DVec3;

impl Mesher<'_> {
    /// Connected groups (through shared edges) of the open front faces.
    fn open_components(&self) -> Vec<Vec<u32>> {
        let ids = self.front.alive_ids();
        let mut comp_of: rustc_hash::FxHashMap<u32, usize> = Default::default();
        let mut comps = Vec::new();
        for &s in &ids {
            if comp_of.contains_key(&s) {
                continue;
            }
            let ci = comps.len();
            let mut comp = vec![s];
            comp_of.insert(s, ci);
            let mut k = 0;
            while k < comp.len() {
                let f = comp[k];
                k += 1;
                let v = self.front.faces[f as usize].v;
                for (u, w) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
                    for g in self.front.on_edge(u, w) {
                        if let std::collections::hash_map::Entry::Vacant(e) = comp_of.entry(g) {
                            e.insert(ci);
                            comp.push(g);
                        }
                    }
                }
            }
            comps.push(comp);
        }
        comps
    }

    /// Try a star fill on every small open pocket.
    pub(crate) fn star_pockets(&mut self) {
        for comp in self.open_components() {
            if comp.len() <= self.params.star_max_faces && self.star_fill(&comp) {
                self.stats.star_fills += 1;
            }
        }
    }

    /// Close pocket `comp` from one new centre point, if one sees all faces.
    fn star_fill(&mut self, comp: &[u32]) -> bool {
        let faces: Vec<[u32; 3]> = comp
            .iter()
            .map(|&f| self.front.faces[f as usize].v)
            .collect();
        let planes: Vec<(DVec3, DVec3)> = faces
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.pts[i as usize]);
                ((b - a).cross(c - a).normalize_or_zero(), a)
            })
            .collect();
        let phi = |x: DVec3| -> (f64, usize) {
            let mut best = (f64::INFINITY, 0);
            for (i, (n, a)) in planes.iter().enumerate() {
                let d = n.dot(x - *a);
                if d < best.0 {
                    best = (d, i);
                }
            }
            best
        };
        let (mut x, mut area, mut lsum) = (DVec3::ZERO, 0.0, 0.0);
        for t in &faces {
            let [a, b, c] = t.map(|i| self.pts[i as usize]);
            let ar = 0.5 * (b - a).cross(c - a).length();
            x += ar * (a + b + c) / 3.0;
            area += ar;
            lsum += (a - b).length() + (b - c).length() + (c - a).length();
        }
        if area <= 0.0 {
            return false;
        }
        x /= area;
        let l = lsum / (3 * faces.len()) as f64;
        let (mut best_x, mut best_phi) = (x, phi(x).0);
        let mut step = 0.25 * l;
        for _ in 0..600 {
            let (_, i) = phi(x);
            x += planes[i].0 * step;
            let p = phi(x).0;
            if p > best_phi {
                best_phi = p;
                best_x = x;
            }
            step *= 0.99;
        }
        if std::env::var_os("TETRA_DEBUG").is_some() {
            eprintln!("star: {} faces, best phi {best_phi} (l {l})", faces.len());
        }
        if best_phi.is_nan() || best_phi <= 0.0 {
            return false;
        }
        let c = best_x;
        // Exact: every face must see the centre strictly on its inner side.
        if faces.iter().any(|t| {
            let [a, b, cc] = t.map(|i| self.pts[i as usize]);
            orient3d(a, b, cc, c) <= 0.0
        }) {
            return false;
        }
        let cid = self.pts.len() as u32;
        let mut near = Vec::new();
        for (k, t) in faces.iter().enumerate() {
            let tp = [t[0], t[1], t[2]].map(|i| self.pts[i as usize]);
            let tp = [tp[0], tp[1], tp[2], c];
            let lo = tp[0].min(tp[1]).min(tp[2]).min(tp[3]);
            let hi = tp[0].max(tp[1]).max(tp[2]).max(tp[3]);
            self.faces_in_box(lo, hi, &mut near);
            if !self.tet_is_free([t[0], t[1], t[2], cid], tp, &near, comp[k]) {
                if std::env::var_os("TETRA_DEBUG").is_some() {
                    eprintln!("star: tet on face {k} conflicts");
                }
                return false;
            }
        }
        let cid2 = self.add_point(c);
        debug_assert_eq!(cid, cid2);
        for &f in comp {
            if self.front.faces[f as usize].alive {
                self.accept(f, cid2);
            }
        }
        true
    }
}

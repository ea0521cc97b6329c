//! A triangle half-edge structure with `u32` handles for the remesher.
//!
//! Half-edges come in pairs: `h ^ 1` is the twin of `h`, and `h >> 1` is the
//! undirected edge both belong to, so per-edge data lives in one `Vec`
//! indexed by edge. Every face is a triangle, so `prev(h) = next(next(h))`.
//! A half-edge on the border of the mesh has no face (`NONE`) and no `next`,
//! so the border loops need no upkeep: a border edge can be split and
//! collapsed (never flipped) with only its one face rewired. Deleted elements are only flagged; `compact`-free
//! output is produced by the caller walking live faces.
//!
//! This file is connectivity only: the three local operations (split, flip,
//! collapse) rewire handles and never look at coordinates beyond storing
//! the position of a new vertex.

use glam::DVec3;

/// The null handle.
pub const NONE: u32 = u32::MAX;

/// Triangle half-edge mesh. Fields are public to the remesher's modules.
#[derive(Clone, Debug, Default)]
pub struct HalfEdgeMesh {
    pub pos: Vec<DVec3>,
    /// One outgoing half-edge of each vertex that has a face.
    pub v_out: Vec<u32>,
    pub v_dead: Vec<bool>,
    /// Target vertex of each half-edge.
    pub he_to: Vec<u32>,
    /// Next half-edge around the face; `NONE` on the border.
    pub he_next: Vec<u32>,
    /// Face of each half-edge; `NONE` on the border.
    pub he_face: Vec<u32>,
    pub e_dead: Vec<bool>,
    /// One half-edge of each face.
    pub f_he: Vec<u32>,
    pub f_dead: Vec<bool>,
}

impl HalfEdgeMesh {
    /// Builds the structure from triangles over `pos`. Precondition: every
    /// undirected edge is used by at most two triangles, in opposite
    /// directions (the caller cuts the surface where that fails).
    pub fn from_triangles(pos: Vec<DVec3>, tris: &[[u32; 3]]) -> HalfEdgeMesh {
        let nv = pos.len();
        let mut m = HalfEdgeMesh {
            pos,
            v_out: vec![NONE; nv],
            v_dead: vec![false; nv],
            ..Default::default()
        };
        let mut index: rustc_hash::FxHashMap<(u32, u32), u32> = Default::default();
        index.reserve(tris.len() * 3 / 2 + 1);
        for t in tris {
            let f = m.f_he.len() as u32;
            let mut hs = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                let e = *index.entry(key).or_insert_with(|| {
                    let e = m.e_dead.len() as u32;
                    m.e_dead.push(false);
                    // Half-edge 2e runs lo → hi, 2e + 1 runs hi → lo.
                    m.he_to.extend_from_slice(&[key.1, key.0]);
                    m.he_next.extend_from_slice(&[NONE, NONE]);
                    m.he_face.extend_from_slice(&[NONE, NONE]);
                    e
                });
                hs[k] = 2 * e + u32::from(a > b);
            }
            for k in 0..3 {
                m.he_next[hs[k] as usize] = hs[(k + 1) % 3];
                m.he_face[hs[k] as usize] = f;
                m.v_out[t[k] as usize] = hs[k];
            }
            m.f_he.push(hs[0]);
            m.f_dead.push(false);
        }
        for v in 0..nv {
            if m.v_out[v] == NONE {
                m.v_dead[v] = true;
            }
        }
        m
    }

    #[inline]
    pub fn n_edges(&self) -> usize {
        self.e_dead.len()
    }

    #[inline]
    pub fn to(&self, h: u32) -> u32 {
        self.he_to[h as usize]
    }

    /// Source vertex of `h`.
    #[inline]
    pub fn from(&self, h: u32) -> u32 {
        self.he_to[(h ^ 1) as usize]
    }

    #[inline]
    pub fn next(&self, h: u32) -> u32 {
        self.he_next[h as usize]
    }

    #[inline]
    pub fn prev(&self, h: u32) -> u32 {
        self.next(self.next(h))
    }

    #[inline]
    pub fn face(&self, h: u32) -> u32 {
        self.he_face[h as usize]
    }

    /// True when the edge of `h` has a face on one side only.
    #[inline]
    pub fn is_border_edge(&self, h: u32) -> bool {
        self.face(h) == NONE || self.face(h ^ 1) == NONE
    }

    /// The three vertices of face `f`, in order.
    #[inline]
    pub fn face_vertices(&self, f: u32) -> [u32; 3] {
        let h = self.f_he[f as usize];
        let n = self.next(h);
        [self.from(h), self.to(h), self.to(n)]
    }

    /// The outgoing half-edges of `v` in fan order; on the border the fan
    /// starts at the edge with no face behind it and ends with the border
    /// half-edge that has no face.
    pub fn outgoing(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        let start = self.v_out[v as usize];
        if start == NONE {
            return;
        }
        // Walk forward (h → twin(prev h)) from the stored half-edge; an
        // interior fan closes in one pass. Only a border fan, which stops
        // at its face-less half-edge, needs the part before `start` too.
        let mut h = start;
        loop {
            out.push(h);
            debug_assert!(
                out.len() < 100_000,
                "half-edge fan of vertex {v} does not close"
            );
            if self.face(h) == NONE {
                break;
            }
            h = self.prev(h) ^ 1;
            if h == start {
                return;
            }
        }
        // Border: rotate back (h → next(twin h)) from `start` to the fan's
        // first half-edge, then put that part in front.
        let n_fwd = out.len();
        let mut h = start;
        loop {
            let t = h ^ 1;
            if self.face(t) == NONE {
                break;
            }
            h = self.next(t);
            out.push(h);
            debug_assert!(
                out.len() < 100_000,
                "half-edge fan of vertex {v} does not close"
            );
        }
        out[n_fwd..].reverse();
        out.rotate_left(n_fwd);
    }

    /// True when `v` lies on the border of the mesh.
    pub fn is_border_vertex(&self, v: u32, scratch: &mut Vec<u32>) -> bool {
        self.outgoing(v, scratch);
        scratch
            .iter()
            .any(|&h| self.face(h) == NONE || self.face(h ^ 1) == NONE)
    }

    /// The half-edge from `a` to `b`, if any.
    pub fn find(&self, a: u32, b: u32, scratch: &mut Vec<u32>) -> Option<u32> {
        self.outgoing(a, scratch);
        scratch.iter().copied().find(|&h| self.to(h) == b)
    }

    /// Every half-edge into `a` now ends at `b` (a collapse's first step).
    fn move_edges(&mut self, a: u32, b: u32) {
        let mut ring = Vec::new();
        self.outgoing(a, &mut ring);
        for &o in &ring {
            self.he_to[(o ^ 1) as usize] = b;
        }
    }

    /// Marks edge `e` dead, its half-edges in no face.
    fn remove_edge(&mut self, e: u32) {
        self.e_dead[e as usize] = true;
        for k in [2 * e, 2 * e + 1] {
            self.he_face[k as usize] = NONE;
            self.he_next[k as usize] = NONE;
        }
    }

    /// Marks vertex `a` dead.
    fn remove_vertex(&mut self, a: u32) {
        self.v_dead[a as usize] = true;
        self.v_out[a as usize] = NONE;
    }

    fn new_edge(&mut self) -> u32 {
        let e = self.e_dead.len() as u32;
        self.e_dead.push(false);
        self.he_to.extend_from_slice(&[NONE, NONE]);
        self.he_next.extend_from_slice(&[NONE, NONE]);
        self.he_face.extend_from_slice(&[NONE, NONE]);
        2 * e
    }

    fn new_face(&mut self, h: u32) -> u32 {
        let f = self.f_he.len() as u32;
        self.f_he.push(h);
        self.f_dead.push(false);
        f
    }

    fn set_face(&mut self, f: u32, a: u32, b: u32, c: u32) {
        self.he_next[a as usize] = b;
        self.he_next[b as usize] = c;
        self.he_next[c as usize] = a;
        for h in [a, b, c] {
            self.he_face[h as usize] = f;
        }
        self.f_he[f as usize] = a;
    }

    /// Splits the edge of `h` (a → b) at a new vertex placed at `p`.
    /// Returns the new vertex; afterwards `h` runs a → m and the new edge
    /// `m → b` is returned second (it should inherit `h`'s edge data). The
    /// two edges to the opposite corners are the third and fourth returns
    /// (the fourth `NONE` on a border edge). Precondition: `h` has a face.
    pub fn split(&mut self, h: u32, p: DVec3) -> (u32, u32, u32, u32) {
        let t = h ^ 1;
        let f1 = self.face(t);
        if f1 == NONE {
            // A border edge: only the face of `h` is cut in two; t (m → a)
            // and e2 ^ 1 (b → m) stay on the border: no face, no next.
            let (m, e2, e1) = self.split_face_of(h, p);
            return (m, e2, e1, NONE);
        }
        let (tn, tp) = (self.next(t), self.prev(t));
        let d = self.to(tn);
        let (m, e2, e1) = self.split_face_of(h, p);
        let e3 = self.new_edge(); // d → m
        self.he_to[e3 as usize] = m;
        self.he_to[(e3 ^ 1) as usize] = d;
        let f3 = self.new_face(e2 ^ 1);
        self.set_face(f1, t, tn, e3);
        self.set_face(f3, e2 ^ 1, e3 ^ 1, tp);
        (m, e2, e1, e3)
    }

    /// The half of [`Self::split`] on the face of `h` (a, b, c): a new
    /// vertex m at `p`, `h` shortened to a → m and its twin to m → a, the
    /// new edges e2 (m → b) and e1 (m → c), the face cut into (a, m, c)
    /// and (m, b, c). Returns (m, e2, e1); the twin's face is left to the
    /// caller.
    fn split_face_of(&mut self, h: u32, p: DVec3) -> (u32, u32, u32) {
        let t = h ^ 1;
        let (hn, hp) = (self.next(h), self.prev(h));
        let (a, b) = (self.from(h), self.to(h));
        let c = self.to(hn);
        let f0 = self.face(h);
        let m = self.pos.len() as u32;
        self.pos.push(p);
        self.v_dead.push(false);
        self.v_out.push(NONE);
        let e1 = self.new_edge(); // m → c
        let e2 = self.new_edge(); // m → b
        self.he_to[h as usize] = m;
        self.he_to[t as usize] = a;
        self.he_to[e1 as usize] = c;
        self.he_to[(e1 ^ 1) as usize] = m;
        self.he_to[e2 as usize] = b;
        self.he_to[(e2 ^ 1) as usize] = m;
        let f2 = self.new_face(e2);
        self.set_face(f0, h, e1, hp);
        self.set_face(f2, e2, hn, e1 ^ 1);
        self.v_out[m as usize] = e2;
        self.v_out[b as usize] = hn;
        self.v_out[a as usize] = h;
        (m, e2, e1)
    }

    /// Flips the interior edge of `h` between faces (a, b, c) and (b, a, d)
    /// so it joins c and d. Precondition: c and d are not yet joined.
    pub fn flip(&mut self, h: u32) {
        let t = h ^ 1;
        let (hn, hp) = (self.next(h), self.prev(h));
        let (tn, tp) = (self.next(t), self.prev(t));
        let (a, b) = (self.from(h), self.to(h));
        let (c, d) = (self.to(hn), self.to(tn));
        let (f0, f1) = (self.face(h), self.face(t));
        self.he_to[h as usize] = c;
        self.he_to[t as usize] = d;
        self.set_face(f0, hp, tn, h);
        self.set_face(f1, tp, hn, t);
        self.v_out[a as usize] = tn;
        self.v_out[b as usize] = hn;
    }

    /// Collapses the edge of `h` (a → b): `a` is removed and its edges
    /// move to `b`; the faces of the edge (two, or one on the border)
    /// disappear. Precondition:
    /// the link condition holds (checked by [`Self::collapse_ok`]). Returns
    /// the pairs `(kept, removed)` of edges merged at the two opposite
    /// corners, so the caller can merge their data into `kept`.
    pub fn collapse(&mut self, h: u32) -> [(u32, u32); 2] {
        let t = h ^ 1;
        if self.is_border_edge(h) {
            return self.collapse_border(h);
        }
        let (hn, hp) = (self.next(h), self.prev(h));
        let (tn, tp) = (self.next(t), self.prev(t));
        let (a, b) = (self.from(h), self.to(h));
        let (c, d) = (self.to(hn), self.to(tn));
        self.move_edges(a, b);
        // Face (a, b, c): edge c–a (hp) disappears; hn (b → c) takes the
        // place of hp's twin (a → c, now b → c) in the face beyond.
        self.absorb(hn, hp ^ 1);
        // Face (b, a, d): edge a–d (tn) disappears; tp (d → b) takes the
        // place of tn's twin (d → a, now d → b).
        self.absorb(tp, tn ^ 1);
        for f in [self.face(h), self.face(t)] {
            self.f_dead[f as usize] = true;
        }
        for e in [h >> 1, hp >> 1, tn >> 1] {
            self.remove_edge(e);
        }
        self.remove_vertex(a);
        // hn ^ 1 runs c → b and tp ^ 1 runs b → d: both survive.
        self.v_out[b as usize] = tp ^ 1;
        self.v_out[c as usize] = hn ^ 1;
        self.v_out[d as usize] = tp;
        [(hn >> 1, hp >> 1), (tp >> 1, tn >> 1)]
    }

    /// [`Self::collapse`] of a border edge (its one face on either side):
    /// that face disappears, `a`'s edges move to `b`, and of the face's
    /// two other edges the one at `b` is kept. The second pair returned
    /// repeats the first.
    fn collapse_border(&mut self, h: u32) -> [(u32, u32); 2] {
        let (a, b) = (self.from(h), self.to(h));
        self.move_edges(a, b);
        // `g` is the side with the face; `at_b` its edge at b (kept, as
        // the half-edge inside the face), `at_a` the one at a (removed).
        let g = if self.face(h) != NONE { h } else { h ^ 1 };
        let (at_b, at_a) = if g == h {
            (self.next(g), self.prev(g))
        } else {
            (self.prev(g), self.next(g))
        };
        let c = if g == h {
            self.to(at_b)
        } else {
            self.from(at_b)
        };
        self.absorb(at_b, at_a ^ 1);
        let f = self.face(g);
        self.f_dead[f as usize] = true;
        for e in [g >> 1, at_a >> 1] {
            self.remove_edge(e);
        }
        self.remove_vertex(a);
        // The kept edge's two half-edges, one from b and one from c.
        let (from_b, from_c) = if g == h {
            (at_b, at_b ^ 1)
        } else {
            (at_b ^ 1, at_b)
        };
        self.v_out[b as usize] = from_b;
        self.v_out[c as usize] = from_c;
        [(at_b >> 1, at_a >> 1), (at_b >> 1, at_a >> 1)]
    }

    /// Makes `keep` take the place of `gone` in `gone`'s face (same ends
    /// once the collapse has renamed a to b); `gone`'s pair is then unused.
    fn absorb(&mut self, keep: u32, gone: u32) {
        let f = self.face(gone);
        self.he_face[keep as usize] = f;
        if f == NONE {
            self.he_next[keep as usize] = NONE;
        } else {
            let n1 = self.next(gone);
            let n2 = self.next(n1);
            self.he_next[keep as usize] = n1;
            self.he_next[n2 as usize] = keep;
            if self.f_he[f as usize] == gone {
                self.f_he[f as usize] = keep;
            }
        }
        // Vertices whose stored outgoing edge was `gone` get `keep`.
        let src = self.from(gone);
        if self.v_out[src as usize] == gone {
            self.v_out[src as usize] = keep;
        }
    }

    /// Link condition for collapsing the edge of `h`: the only vertices
    /// adjacent to both ends are the opposite corners, and an interior
    /// edge does not join two border vertices.
    pub fn collapse_ok(&self, h: u32, s1: &mut Vec<u32>, s2: &mut Vec<u32>) -> bool {
        match (self.face(h) == NONE, self.face(h ^ 1) == NONE) {
            (true, true) => return false,
            (false, false) => {}
            _ => return self.collapse_border_ok(h, s1, s2),
        }
        let (a, b) = (self.from(h), self.to(h));
        let c = self.to(self.next(h));
        let d = self.to(self.next(h ^ 1));
        if c == d {
            return false;
        }
        self.outgoing(a, s1);
        self.outgoing(b, s2);
        let a_border = s1.iter().any(|&o| self.face(o) == NONE);
        let b_border = s2.iter().any(|&o| self.face(o) == NONE);
        if a_border && b_border {
            return false;
        }
        for &oa in s1.iter() {
            let x = self.to(oa);
            if x == b || x == c || x == d {
                continue;
            }
            if s2.iter().any(|&ob| self.to(ob) == x) {
                return false;
            }
        }
        // The faces beside the two opposite corners must not collapse to a
        // double edge: c and d keep at least three neighbours.
        for v in [c, d] {
            self.outgoing(v, s2);
            if s2.len() <= 3 {
                return false;
            }
        }
        true
    }

    /// Link condition for collapsing the border edge of `h` (a → b, its
    /// face on either side): `a` and `b` share no neighbour but the face's
    /// third corner `c`, the face's two other edges are not both on the
    /// border, and `c` keeps a face. Leaves `a`'s fan in `s1`.
    fn collapse_border_ok(&self, h: u32, s1: &mut Vec<u32>, s2: &mut Vec<u32>) -> bool {
        let (a, b) = (self.from(h), self.to(h));
        let g = if self.face(h) != NONE { h } else { h ^ 1 };
        let (gn, gp) = (self.next(g), self.prev(g));
        let c = self.to(gn);
        if self.is_border_edge(gn) && self.is_border_edge(gp) {
            return false;
        }
        self.outgoing(c, s2);
        let c_border = s2.iter().any(|&o| self.face(o) == NONE);
        if s2.len() <= if c_border { 2 } else { 3 } {
            return false;
        }
        self.outgoing(b, s2);
        self.outgoing(a, s1);
        for &oa in s1.iter() {
            let x = self.to(oa);
            if x == b || x == c {
                continue;
            }
            if s2.iter().any(|&ob| self.to(ob) == x) {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn octahedron() -> HalfEdgeMesh {
        let p = vec![
            DVec3::X,
            DVec3::Y,
            -DVec3::X,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        let t = [
            [0, 1, 4],
            [1, 2, 4],
            [2, 3, 4],
            [3, 0, 4],
            [1, 0, 5],
            [2, 1, 5],
            [3, 2, 5],
            [0, 3, 5],
        ];
        HalfEdgeMesh::from_triangles(p, &t)
    }

    fn check(m: &HalfEdgeMesh) {
        for (f, dead) in m.f_dead.iter().enumerate() {
            if *dead {
                continue;
            }
            let h = m.f_he[f];
            assert_eq!(m.face(h), f as u32);
            assert_eq!(m.next(m.next(m.next(h))), h);
            for g in [h, m.next(h), m.prev(h)] {
                assert_eq!(m.to(g), m.from(m.next(g)));
                assert!(!m.e_dead[(g >> 1) as usize]);
            }
        }
        let mut s = Vec::new();
        for v in 0..m.pos.len() {
            if m.v_dead[v] {
                continue;
            }
            m.outgoing(v as u32, &mut s);
            assert!(s.len() >= 3);
            for &h in &s {
                assert_eq!(m.from(h), v as u32);
            }
        }
    }

    fn euler(m: &HalfEdgeMesh) -> i64 {
        let v = m.v_dead.iter().filter(|d| !**d).count() as i64;
        let e = m.e_dead.iter().filter(|d| !**d).count() as i64;
        let f = m.f_dead.iter().filter(|d| !**d).count() as i64;
        v - e + f
    }

    /// A unit square cut into four triangles round its centre (vertex 4).
    fn square_fan() -> HalfEdgeMesh {
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::Y,
            DVec3::new(0.5, 0.5, 0.0),
        ];
        let t = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        HalfEdgeMesh::from_triangles(p, &t)
    }

    /// On an open fan (a square cut into four triangles round its centre)
    /// a border vertex's fan starts where no face is behind it and ends
    /// with its face-less half-edge, from any stored outgoing half-edge.
    #[test]
    fn border_fans_are_ordered() {
        let mut m = square_fan();
        let mut s = Vec::new();
        m.outgoing(4, &mut s);
        assert_eq!(s.len(), 4);
        for v in 0..4u32 {
            let mut all = Vec::new();
            m.outgoing(v, &mut all);
            for &start in &all.clone() {
                m.v_out[v as usize] = start;
                m.outgoing(v, &mut s);
                assert_eq!(s, all, "vertex {v} from {start}");
            }
            assert_eq!(all.len(), 3);
            assert_ne!(m.face(all[0]), NONE);
            assert_eq!(m.face(all[0] ^ 1), NONE);
            assert_eq!(m.face(*all.last().unwrap()), NONE);
        }
    }

    /// A border edge splits into two border edges with one new face, and
    /// collapses back from either side, the mesh staying a valid disk.
    #[test]
    fn border_edges_split_and_collapse() {
        let mut m = square_fan();
        let mut s = Vec::new();
        let faces = |m: &HalfEdgeMesh| m.f_dead.iter().filter(|d| !**d).count();
        for from_face_side in [true, false] {
            let h = m.find(0, 1, &mut s).unwrap();
            assert_ne!(m.face(h), NONE);
            let (v, e2, _, e3) = m.split(h, DVec3::new(0.5, 0.0, 0.0));
            assert_eq!(e3, NONE);
            check(&m);
            assert_eq!(euler(&m), 1);
            assert_eq!(faces(&m), 5);
            m.outgoing(v, &mut s);
            assert_eq!(s.len(), 3);
            // Collapse v into 1 along the face side (e2 runs v → 1), or
            // 1 into v from the side with no face (e2's twin).
            let g = if from_face_side { e2 } else { e2 ^ 1 };
            let (mut s1, mut s2) = (Vec::new(), Vec::new());
            assert!(m.collapse_ok(g, &mut s1, &mut s2));
            m.collapse(g);
            check(&m);
            assert_eq!(euler(&m), 1);
            assert_eq!(faces(&m), 4);
            if !from_face_side {
                assert!(m.v_dead[1] && !m.v_dead[v as usize]);
            }
        }
    }

    #[test]
    fn split_flip_collapse_keep_a_sphere() {
        let mut m = octahedron();
        check(&m);
        assert_eq!(euler(&m), 2);
        let (v, _, _, _) = m.split(0, DVec3::ZERO);
        check(&m);
        assert_eq!(euler(&m), 2);
        let mut s = Vec::new();
        m.outgoing(v, &mut s);
        assert_eq!(s.len(), 4);
        // Flip an edge from the new vertex, then collapse one.
        let h = s[0];
        let (c, d) = (m.to(m.next(h)), m.to(m.next(h ^ 1)));
        if m.find(c, d, &mut Vec::new()).is_none() {
            m.flip(h);
            check(&m);
        }
        let (mut s1, mut s2) = (Vec::new(), Vec::new());
        let mut done = false;
        for e in 0..m.n_edges() as u32 {
            if !m.e_dead[e as usize] && m.collapse_ok(2 * e, &mut s1, &mut s2) {
                m.collapse(2 * e);
                done = true;
                break;
            }
        }
        assert!(done);
        check(&m);
        assert_eq!(euler(&m), 2);
    }
}

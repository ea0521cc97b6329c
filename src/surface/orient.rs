//! Orientation is the program's job: every closed manifold body is made
//! consistently oriented with its normals pointing out of it, whatever the
//! file said; an open or non-manifold shell is checked and, where some of
//! its triangles run against their neighbours, refused with how many and
//! where (its intended side cannot be told).
//!
//! Pure topology decides consistency (two triangles on a manifold edge must
//! run along it in opposite directions); the sign of the enclosed volume
//! decides "out" for a closed shell.

use super::edges::EdgeMap;
use super::Surface;
use crate::geom::Aabb;
use glam::DVec3;

/// What orienting changed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OrientReport {
    /// Closed bodies turned inside out as a whole (all normals pointed in).
    pub bodies_reversed: usize,
    /// Triangles of closed bodies flipped to agree with their neighbours.
    pub triangles_repaired: usize,
    /// A corner of the first triangle flipped, for the log.
    pub first_at: Option<DVec3>,
}

/// Why a surface could not be oriented.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum OrientError {
    #[error("patch `{patch}`: {count} of the {total} triangles of an open or non-manifold sheet point the other way from their neighbours (e.g. triangle {triangle} at ({:.6}, {:.6}, {:.6})); only closed manifold bodies are re-oriented: fix the normals of that sheet", .point.x, .point.y, .point.z)]
    Inconsistent {
        patch: String,
        count: usize,
        total: usize,
        triangle: usize,
        point: DVec3,
    },
    #[error("patch `{patch}`: the sheet through triangle {triangle} at ({:.6}, {:.6}, {:.6}) is one-sided (a Moebius band): no orientation is consistent", .point.x, .point.y, .point.z)]
    NonOrientable {
        patch: String,
        triangle: usize,
        point: DVec3,
    },
}

/// Orients `surface` in place: each shell (triangles joined through edges
/// with exactly two uses) is made consistent; a closed one (every edge of
/// it used twice) is repaired and turned so that its normals point out of
/// the volume it encloses; an open or non-manifold one that is not already
/// consistent is an error.
pub fn orient(surface: &mut Surface) -> Result<OrientReport, OrientError> {
    let n = surface.triangles.len();
    let edges = EdgeMap::build(&surface.triangles);
    let mut report = OrientReport::default();
    let mut seen = vec![false; n];
    // Whether each triangle must be reversed to agree with its shell's seed.
    let mut flip = vec![false; n];
    let mut stack = Vec::new();
    let mut members = Vec::new();
    let corner = |s: &Surface, t: usize| s.points[s.triangles[t][0] as usize];
    for seed in 0..n {
        if seen[seed] {
            continue;
        }
        members.clear();
        let mut closed = true;
        seen[seed] = true;
        stack.push(seed);
        while let Some(t) = stack.pop() {
            members.push(t);
            for &e in &edges.tri_edges[t] {
                let uses = edges.uses_of(e as usize);
                if uses.len() != 2 {
                    closed = false;
                    continue;
                }
                let (me, other) = if uses[0].triangle as usize == t {
                    (uses[0], uses[1])
                } else {
                    (uses[1], uses[0])
                };
                let u = other.triangle as usize;
                // Agreement: the two run along the edge in opposite
                // directions once their flips are applied.
                let want = (me.forward != flip[t]) == other.forward;
                if !seen[u] {
                    seen[u] = true;
                    flip[u] = want;
                    stack.push(u);
                } else if flip[u] != want {
                    return Err(OrientError::NonOrientable {
                        patch: patch_name(surface, t),
                        triangle: t,
                        point: corner(surface, t),
                    });
                }
            }
        }
        members.sort_unstable();
        let flipped = members.iter().filter(|&&t| flip[t]).count();
        if closed {
            let out = signed_volume(surface, &members, &flip) >= 0.0;
            if !out {
                for &t in &members {
                    flip[t] = !flip[t];
                }
            }
            let now = members.iter().filter(|&&t| flip[t]).count();
            if now == members.len() {
                report.bodies_reversed += 1;
            } else {
                report.triangles_repaired += now;
            }
            if let Some(&t) = members.iter().find(|&&t| flip[t]) {
                report.first_at.get_or_insert(corner(surface, t));
            }
        } else if flipped > 0 {
            // The minority is the odd one out.
            let minority = flipped <= members.len() - flipped;
            let odd: Vec<usize> = members
                .iter()
                .copied()
                .filter(|&t| flip[t] == minority)
                .collect();
            let t = odd[0];
            return Err(OrientError::Inconsistent {
                patch: patch_name(surface, t),
                count: odd.len(),
                total: members.len(),
                triangle: t,
                point: corner(surface, t),
            });
        } else {
            // Consistent as given: keep it.
            continue;
        }
        for &t in &members {
            if flip[t] {
                surface.triangles[t].swap(1, 2);
            }
        }
    }
    Ok(report)
}

/// Turns every open sheet that has an unmeshed region on its front and a
/// meshed one on its back (a hemisphere on the ground, a half hull closed
/// by the domain box, its normals pointing into the body) so that its
/// normals point into the meshed region, as a closed body's point out of
/// it. Sheets between two meshed regions (interfaces) or two unmeshed ones
/// are left as given. Returns the number of triangles flipped; `set` must
/// be the regions of `surface` and is stale afterwards when that is not 0.
pub fn face_sheets_to_meshed(
    surface: &mut Surface,
    set: &super::regions::RegionSet,
    meshed: impl Fn(usize) -> bool,
) -> usize {
    use super::regions::Side;
    let topo = super::topology::Topology::build(surface);
    let mut flipped = 0;
    for shell in topo.shells.iter().filter(|s| !s.closed) {
        let t0 = shell.triangles[0];
        let (f, b) = (
            set.region_of(t0, Side::Front),
            set.region_of(t0, Side::Back),
        );
        let uniform = shell
            .triangles
            .iter()
            .all(|&t| set.region_of(t, Side::Front) == f && set.region_of(t, Side::Back) == b);
        if uniform && f != b && !meshed(f) && meshed(b) {
            for &t in &shell.triangles {
                surface.triangles[t as usize].swap(1, 2);
            }
            flipped += shell.triangles.len();
        }
    }
    flipped
}

fn patch_name(surface: &Surface, t: usize) -> String {
    surface
        .patch
        .get(t)
        .and_then(|&p| surface.patch_names.get(p as usize))
        .cloned()
        .unwrap_or_else(|| "?".into())
}

/// Volume enclosed by `members` with `flip` applied, about their box
/// centre (limits cancellation far from the origin).
fn signed_volume(surface: &Surface, members: &[usize], flip: &[bool]) -> f64 {
    let mut bb = Aabb::EMPTY;
    for &t in members {
        for p in surface.corners(t) {
            bb.grow(p);
        }
    }
    let o = bb.center();
    members
        .iter()
        .map(|&t| {
            let [a, b, c] = surface.corners(t).map(|p| p - o);
            let v = a.dot(b.cross(c)) / 6.0;
            if flip[t] {
                -v
            } else {
                v
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> Surface {
        Surface::unit_tet("body")
    }

    #[test]
    fn inward_body_is_reversed_and_outward_kept() {
        let mut s = tetra();
        let r = orient(&mut s).unwrap();
        assert_eq!(r, OrientReport::default());
        assert_eq!(s.triangles, tetra().triangles);
        for t in &mut s.triangles {
            t.swap(0, 1);
        }
        let r = orient(&mut s).unwrap();
        assert_eq!(r.bodies_reversed, 1);
        assert_eq!(r.triangles_repaired, 0);
        let topo = crate::surface::topology::Topology::build(&s);
        assert!(topo.is_closed_manifold() && topo.shells[0].volume > 0.0);
    }

    #[test]
    fn one_flipped_triangle_of_a_body_is_repaired() {
        let mut s = tetra();
        s.triangles[2].swap(0, 1);
        let r = orient(&mut s).unwrap();
        assert_eq!((r.bodies_reversed, r.triangles_repaired), (0, 1));
        assert_eq!(s.triangles[2], [2, 3, 1]);
        let topo = crate::surface::topology::Topology::build(&s);
        assert!(topo.is_closed_manifold() && topo.shells[0].volume > 0.0);
    }

    #[test]
    fn inconsistent_open_sheet_is_refused_with_count_and_place() {
        // Three triangles of a fan, the middle one flipped.
        let mut s = Surface {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y, -DVec3::X, -DVec3::Y],
            triangles: vec![[0, 1, 2], [0, 3, 2], [0, 3, 4]],
            patch: vec![0; 3],
            patch_names: vec!["plate".into()],
        };
        let e = orient(&mut s).unwrap_err();
        assert!(
            matches!(
                e,
                OrientError::Inconsistent {
                    count: 1,
                    total: 3,
                    triangle: 1,
                    ..
                }
            ),
            "{e}"
        );
        let text = e.to_string();
        assert!(
            text.contains("plate") && text.contains("1 of the 3"),
            "{text}"
        );
    }
}

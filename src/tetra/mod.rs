//! The frontal (advancing-front) tetrahedral mesher that fills a cavity
//! while keeping every boundary face exactly, and its tet-only quality pass.
//!
//! Entry point: [`fill`]. The front starts as the cavity boundary (closed,
//! consistently oriented shells whose normals point into the cavity); each
//! step closes one front face with a tetrahedron whose apex is an ideal new
//! point or an existing front point, accepted only when exact predicates
//! show it meets the front nowhere but in shared vertices, edges and faces.
//! Failing faces escalate (`advance`); stuck regions are emptied and
//! re-advanced, small pockets get a star-shaped fill, and what stays open
//! gets cones from a kernel point or a vertex (`seal`), then a carve of
//! its constrained Delaunay tetrahedralization, face by face (`carve`),
//! and relaxed rounds that only the exact checks can refuse (`rescue`);
//! the whole fill is bounded in work. What the advance leaves stuck goes to
//! the Delaunay resort (`delaunay`): the Delaunay tetrahedralization of the
//! cavity's own points (ties broken by symbolic weights so that octant
//! squares split as the cavity split them), its boundary recovered by edge
//! removals and 2-3 flips (`recover`), the pocket round any triangle still
//! missing emptied and filled by the advance; only if that fails too does
//! the fill end in `Stuck`. With `DelaunayUse::First` the Delaunay fill
//! comes before any advance, guarded: a result with faces over 70 degrees
//! or flat tets is held against the default path's and the better kept.
//! The result is improved by smoothing and flips (`improve`) and by the
//! non-orthogonality repair (`ortho`).

mod adjacency;
mod advance;
mod carve;
mod check;
mod delaunay;
pub mod dump;
mod flips;
mod front;
mod grid;
pub mod improve;
mod kernel;
pub mod merge;
pub mod ortho;
pub mod quality;
mod recover;
mod refill;
mod rescue;
mod resort;
mod seal;
mod untwin;

use glam::DVec3;
use std::path::Path;
use std::time::Instant;

/// Settings of the frontal mesher.
#[derive(Clone, Debug)]
pub struct TetParams {
    /// Highest escalation class a face may reach before it counts as stuck.
    pub max_class: u8,
    /// Rounds of "delete the tets around the stuck region and re-advance".
    pub max_restarts: u32,
    /// Largest pocket (in faces) tried with a star-shaped fill.
    pub star_max_faces: usize,
    /// Smoothing sweeps over interior points (0 = none).
    pub smooth_sweeps: u32,
    /// Flip passes (2-3 / 3-2); 0 = none.
    pub flip_passes: u32,
    /// Run the non-orthogonality repair (`ortho`) after the quality pass.
    pub ortho_repair: bool,
    /// Check the result (positive tets, faces matched) before returning it.
    pub verify: bool,
    /// Last-resort rounds after the restarts (`rescue::relaxed_rounds`,
    /// at most 3); 0 = none.
    pub relaxed_rounds: u32,
    /// Rounds of the final last resort (`seal`: cones from a kernel point
    /// or a pocket vertex, widening the hole each round); 0 = none.
    pub seal_rounds: u32,
    /// Let `seal` carve the pockets no cone closes into their constrained
    /// Delaunay tetrahedralization (`carve`).
    pub carve: bool,
    /// Bound on the whole fill's work: at most this many candidate checks
    /// per boundary triangle (counted as 2000 more triangles than it has),
    /// after which the fill ends with `Stuck` instead of running on.
    pub work_per_face: usize,
    /// Where the Delaunay fill (`delaunay`, `recover`) comes in.
    pub delaunay: DelaunayUse,
}

/// When the fill uses the Delaunay tetrahedralization of the cavity's
/// points with its boundary recovered by flips. `HEXDOM_DELAUNAY=first`,
/// `resort` or `off` overrides it (a debug hook).
///
/// `First`, with the worst spots of its fill re-filled by the advance
/// (`refill`), gives a better worst face than the default on the sphere
/// (54.05 against 55.12 degrees), sphere_in_ellipsoid (55.13 against
/// 55.16) and suboff_half (59.91 against 61.94), fewer cells, and fills
/// the sphere's cavity 3.8 times as fast; where recovery leaves a boundary
/// triangle missing (CAD parts with sharp edges, fans and thin layers) it
/// hands the cavity to the advance at once, whose fill is then the
/// default's. It is not the default: on suboff's cavity (with the
/// pyramids) it is barely faster (4.9 s against 5.2 s) and the mesh's
/// worst face is worse (60.37 against 59.91 degrees), and on cube_in_box's
/// fluid cavity the recovery that falls short costs more time than the
/// fill saves (16.5 s against 11.4 s).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DelaunayUse {
    /// Never.
    Off,
    /// When the advance ends stuck, on the whole cavity (the default).
    Resort,
    /// Before the advance; the advance fills the whole
    /// cavity where recovery falls short, and the pocket round a flat tet
    /// of the fill. Guarded: a
    /// finished fill (after the quality pass and the repair) with a face
    /// over 70 degrees or a tet under `quality::MIN_QUALITY` is held
    /// against the advance's fill of the whole cavity and the better kept
    /// (`TetStats::delaunay_guarded`).
    First,
}

impl Default for TetParams {
    fn default() -> Self {
        TetParams {
            max_class: 7,
            max_restarts: 8,
            star_max_faces: 400,
            smooth_sweeps: 6,
            flip_passes: 6,
            ortho_repair: true,
            verify: true,
            relaxed_rounds: 3,
            seal_rounds: 6,
            carve: true,
            work_per_face: 2000,
            delaunay: DelaunayUse::Resort,
        }
    }
}

/// How a counter of [`TetStats`] reaches the report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shown {
    /// Not listed: a size of the result or of the work done.
    No,
    /// A fallback: listed, and counted in [`TetStats::fallback_total`].
    Fallback,
    /// Listed with the fallbacks as their extent, not a fallback itself.
    WithFallbacks,
    /// The quality pass's work, listed after the fallbacks.
    Work,
}

/// Declares [`TetStats`] from one list of its counters, each with how it
/// is shown, so that the counts by name, the fallbacks, their total and
/// the sum of two stats all read that list: a new counter is one entry.
/// The figures that do not simply add follow as plain fields.
macro_rules! tet_stats {
    (
        counters { $($(#[$doc:meta])* $name:ident: $shown:ident,)* }
        figures { $($figures:tt)* }
    ) => {
        /// What the mesher did, in numbers.
        #[derive(Clone, Debug, Default)]
        pub struct TetStats {
            $($(#[$doc])* pub $name: usize,)*
            $($figures)*
        }

        impl TetStats {
            /// Every counter as `(name, how it is shown, count)`, in the
            /// order declared (the report's order).
            fn counters(&self) -> Vec<(&'static str, Shown, usize)> {
                vec![$((stringify!($name), Shown::$shown, self.$name)),*]
            }

            /// Adds `b`'s counters to these.
            fn add_counters(&mut self, b: &TetStats) {
                $(self.$name += b.$name;)*
            }
        }
    };
}

tet_stats! {
    counters {
        /// Tetrahedra in the result.
        tets: No,
        /// Interior points added.
        new_points: No,
        /// Total escalation steps over all faces.
        escalations: No,
        /// Candidate tets examined (the fill's unit of work).
        candidate_checks: No,
        /// Faces that needed at least one escalation (a second try).
        escalated_faces: WithFallbacks,
        /// Rounds of deleting tets around a stuck region and re-advancing.
        restarts: Fallback,
        /// Tetrahedra deleted by those rounds.
        tets_deleted: WithFallbacks,
        /// Pockets closed by a star-shaped fill around one new centre point.
        star_fills: Fallback,
        /// Pockets (not star-shaped) closed greedily from their own points.
        pocket_fills: Fallback,
        /// Last-resort rounds: the tets around what stays open after the
        /// restarts are deleted and the hole re-advanced with only the exact
        /// validity checks and a lowered quality floor.
        relaxed_rounds: Fallback,
        /// Pockets still open after the relaxed rounds that the last resort
        /// (`seal`) closed as one cone from a kernel point or a pocket vertex.
        sealed_pockets: Fallback,
        /// Pockets no cone closed that the carve filled, wholly or in part,
        /// with their constrained Delaunay tetrahedralization.
        carved_pockets: Fallback,
        /// Cavities filled by their Delaunay tetrahedralization with the
        /// boundary recovered by flips (`delaunay`, `recover`).
        delaunay_fills: Fallback,
        /// Delaunay-first fills the guard turned down (faces over 70
        /// degrees or flat tets after the quality pass and repair), so
        /// that the advance filled the cavity too and the better was kept.
        delaunay_guarded: Fallback,
        /// Holes round the worst faces of a Delaunay-first fill that the
        /// advance filled anew, better (`refill`).
        refilled_holes: Work,
        /// 2-3 flips done by the quality pass.
        flips23: Work,
        /// 3-2 flips done by the quality pass.
        flips32: Work,
        /// Interior point moves accepted by smoothing.
        smooth_moves: Work,
        /// Flips, point moves and interior points inserted by the
        /// non-orthogonality repair.
        ortho_flips: Work,
        ortho_moves: Work,
        ortho_inserted: Work,
    }
    figures {
        /// Worst mean-ratio quality before and after the quality pass.
        pub min_quality_before: f64,
        pub min_quality_after: f64,
        /// Largest non-orthogonality (degrees) across faces shared by two tets
        /// and boundary faces with a known outer cell centre.
        pub max_non_orthogonality: f64,
        /// Wall time of the front advance (with rescues) and of the quality pass, s.
        pub time_advance: f64,
        pub time_improve: f64,
    }
}

impl TetStats {
    /// How many times the fill needed something beyond the plain advance
    /// to close: restarts, star, pocket, relaxed, sealed, carved and
    /// Delaunay fills.
    pub fn fallback_total(&self) -> usize {
        self.listed(&[Shown::Fallback]).map(|(_, n)| n).sum()
    }

    /// The fallbacks and the quality pass's work, as `(name, count)`: what
    /// the report and `report.json` list per region.
    pub fn counts(&self) -> Vec<(&'static str, usize)> {
        let shown = [Shown::Fallback, Shown::WithFallbacks, Shown::Work];
        self.listed(&shown).collect()
    }

    /// Fallbacks used of every kind, with their extent, as `(name, count)`.
    pub fn fallbacks(&self) -> Vec<(&'static str, usize)> {
        self.listed(&[Shown::Fallback, Shown::WithFallbacks])
            .collect()
    }

    /// The counters shown as one of `shown`, as `(name, count)`.
    fn listed<'a>(&self, shown: &'a [Shown]) -> impl Iterator<Item = (&'static str, usize)> + 'a {
        self.counters()
            .into_iter()
            .filter(move |c| shown.contains(&c.1))
            .map(|(name, _, n)| (name, n))
    }
}

/// Stats of several fills (one region's cavities) added up: counts and
/// times add, worst qualities take the worse, the largest angle the larger.
impl std::ops::AddAssign<&TetStats> for TetStats {
    fn add_assign(&mut self, b: &TetStats) {
        let first = self.tets == 0 && self.time_advance == 0.0;
        self.add_counters(b);
        if first {
            self.min_quality_before = b.min_quality_before;
            self.min_quality_after = b.min_quality_after;
        } else {
            self.min_quality_before = self.min_quality_before.min(b.min_quality_before);
            self.min_quality_after = self.min_quality_after.min(b.min_quality_after);
        }
        self.max_non_orthogonality = self.max_non_orthogonality.max(b.max_non_orthogonality);
        self.time_advance += b.time_advance;
        self.time_improve += b.time_improve;
    }
}

impl std::ops::AddAssign for TetStats {
    fn add_assign(&mut self, b: TetStats) {
        *self += &b;
    }
}

/// The tetrahedra filling a cavity.
#[derive(Clone, Debug)]
pub struct TetFill {
    /// Interior points; their ids continue at `points.len()` of the input.
    pub new_points: Vec<DVec3>,
    /// Tetrahedra, positively oriented: `orient3d(a, b, c, d) > 0`.
    pub tets: Vec<[u32; 4]>,
    pub stats: TetStats,
}

/// Why a cavity could not be filled.
#[derive(Debug, thiserror::Error)]
pub enum TetraError {
    #[error("cavity boundary: triangle {tri} refers to point {point}, but only {n_points} points were given")]
    BadIndex {
        tri: usize,
        point: u32,
        n_points: usize,
    },
    #[error("cavity boundary: triangle {tri} is degenerate (zero area) near {at}")]
    Degenerate { tri: usize, at: DVec3 },
    #[error("cavity boundary is not closed and consistently oriented: edge {a}-{b} near {at} is used {forward} times one way and {backward} times the other")]
    NotClosed {
        a: u32,
        b: u32,
        at: DVec3,
        forward: usize,
        backward: usize,
    },
    #[error("cavity boundary encloses a non-positive volume ({volume}); normals must point into the cavity")]
    BadVolume { volume: f64 },
    #[error("cavity boundary: {given} outer cell centres given for {triangles} triangles (give none or one per triangle)")]
    OuterCentres { given: usize, triangles: usize },
    #[error("frontal mesher stuck: {} front faces remain open, the first near {at}; {}", faces.len(), written_note(written))]
    Stuck {
        at: DVec3,
        faces: Vec<[DVec3; 3]>,
        /// Where `fill` wrote the open front (legacy VTK, for ParaView).
        written: Option<std::path::PathBuf>,
    },
    #[error("tetrahedra failed verification: {what}")]
    Verify { what: String },
}

fn written_note(p: &Option<std::path::PathBuf>) -> String {
    match p {
        Some(p) => format!("the open front is written to {}", p.display()),
        None => "the open front could not be written".into(),
    }
}

impl TetraError {
    /// Write the open front faces of a `Stuck` error as a legacy-VTK file
    /// (for ParaView); other errors write nothing and return `Ok(false)`.
    pub fn write_stuck_front(&self, path: &Path) -> std::io::Result<bool> {
        match self {
            TetraError::Stuck { faces, .. } => {
                dump::write_vtk_triangles(path, faces)?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }
}

/// Signed volume enclosed by triangles whose normals point into the region.
pub fn enclosed_volume(points: &[DVec3], boundary: &[[u32; 3]]) -> f64 {
    -boundary
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| points[i as usize]);
            a.dot(b.cross(c))
        })
        .sum::<f64>()
        / 6.0
}

/// A fill problem: the cavity boundary and, where known, the centre of the
/// cell on the far side of each boundary triangle (the last prism of a
/// layer stack, an octant), so that the mesher can judge and lower the
/// non-orthogonality of the boundary faces too.
#[derive(Clone, Copy, Debug)]
pub struct TetInput<'a> {
    /// Boundary points (never moved).
    pub points: &'a [DVec3],
    /// Closed, consistently oriented shells, normals into the cavity.
    pub boundary: &'a [[u32; 3]],
    /// Empty, or one per boundary triangle: the centre of the cell outside
    /// it, NaN where there is none (a bare wall, a domain-plane cap).
    pub outer_centres: &'a [DVec3],
}

impl<'a> TetInput<'a> {
    /// A cavity with no outer cells known.
    pub fn new(points: &'a [DVec3], boundary: &'a [[u32; 3]]) -> Self {
        TetInput {
            points,
            boundary,
            outer_centres: &[],
        }
    }

    /// The same cavity with the outer cell centre of each boundary triangle.
    pub fn with_outer_centres(self, outer_centres: &'a [DVec3]) -> Self {
        TetInput {
            outer_centres,
            ..self
        }
    }
}

fn validate(points: &[DVec3], boundary: &[[u32; 3]]) -> Result<(), TetraError> {
    use crate::geom::predicates::orient2d_dropped;
    use rustc_hash::FxHashMap;
    let mut edges: FxHashMap<(u32, u32), (usize, usize)> = FxHashMap::default();
    for (ti, t) in boundary.iter().enumerate() {
        for &p in t {
            if p as usize >= points.len() {
                return Err(TetraError::BadIndex {
                    tri: ti,
                    point: p,
                    n_points: points.len(),
                });
            }
        }
        let [a, b, c] = t.map(|i| points[i as usize]);
        if t[0] == t[1]
            || t[1] == t[2]
            || t[0] == t[2]
            || (0..3).all(|d| orient2d_dropped(a, b, c, d) == 0.0)
        {
            return Err(TetraError::Degenerate {
                tri: ti,
                at: (a + b + c) / 3.0,
            });
        }
        for i in 0..3 {
            let (u, v) = (t[i], t[(i + 1) % 3]);
            let e = edges.entry((u.min(v), u.max(v))).or_default();
            if u < v {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    for (&(a, b), &(f, r)) in &edges {
        if f != r {
            return Err(TetraError::NotClosed {
                a,
                b,
                at: (points[a as usize] + points[b as usize]) / 2.0,
                forward: f,
                backward: r,
            });
        }
    }
    let volume = enclosed_volume(points, boundary);
    if volume.is_nan() || volume <= 0.0 {
        return Err(TetraError::BadVolume { volume });
    }
    Ok(())
}

/// Debug hook: with `HEXDOM_TETRA_DUMP` set to a folder, the fill problem
/// is written there for replay (see `dump::read_cavity`).
fn dump_cavity_if_asked(input: &TetInput, size: &(dyn Fn(DVec3) -> f64 + Sync)) {
    if let Some(dir) = std::env::var_os("HEXDOM_TETRA_DUMP") {
        let path = Path::new(&dir).join(format!("cavity_{}.bin", input.boundary.len()));
        let written = dump::write_cavity(
            &path,
            input.points,
            input.boundary,
            input.outer_centres,
            size,
        );
        if let Err(e) = written {
            tracing::warn!("could not write {}: {e}", path.display());
        }
    }
}

/// Fill the cavity of `input` with tetrahedra.
///
/// `input.points` are the boundary points (never moved); `input.boundary`
/// triangles form closed, 2-manifold, consistently oriented shells with
/// every normal pointing into the region to fill; `input.outer_centres`
/// (optional) lets the non-orthogonality repair judge the boundary faces
/// against the cells beyond them; `size` gives the wanted edge length at a
/// point. Returns new interior points (ids from `points.len()`) and
/// positively oriented tets in which every boundary triangle is exactly one
/// tet face and every other face is shared by two tets. Fails with a
/// `TetraError` saying where, if the input is malformed or the front stuck.
pub fn fill(
    input: &TetInput,
    size: &(dyn Fn(DVec3) -> f64 + Sync),
    params: &TetParams,
) -> Result<TetFill, TetraError> {
    let TetInput {
        points,
        boundary,
        outer_centres,
    } = *input;
    validate(points, boundary)?;
    if !outer_centres.is_empty() && outer_centres.len() != boundary.len() {
        return Err(TetraError::OuterCentres {
            given: outer_centres.len(),
            triangles: boundary.len(),
        });
    }
    dump_cavity_if_asked(input, size);
    let t0 = Instant::now();
    let by_delaunay = |stats: &mut TetStats| {
        let none = ortho::OuterCells::default();
        delaunay_fill(
            points,
            boundary,
            size,
            params,
            ResortKind::Whole,
            &none,
            stats,
        )
    };
    let mode = match std::env::var("HEXDOM_DELAUNAY").as_deref() {
        Ok("first") => DelaunayUse::First,
        Ok("resort") => DelaunayUse::Resort,
        Ok("off") => DelaunayUse::Off,
        _ => params.delaunay,
    };
    let params = &TetParams {
        delaunay: mode,
        ..params.clone()
    };
    let outer = ortho::OuterCells::new(points, boundary, outer_centres);
    let cavity = Cavity {
        points,
        boundary,
        size,
        outer: &outer,
        by_delaunay: &by_delaunay,
    };
    let n0 = points.len();
    let first = if params.delaunay == DelaunayUse::First {
        let mut stats = TetStats::default();
        delaunay_fill(
            points,
            boundary,
            size,
            params,
            ResortKind::First,
            &outer,
            &mut stats,
        )
        .map(|(p, t)| {
            let f = finish(n0, p, t, stats, t0, &outer, params);
            refined(f, &outer, size, params)
        })
    } else {
        None
    };
    let done = match first {
        Some(f) if f.sound() => f,
        Some(f) => guarded(f, &cavity, params),
        None => {
            // Handed over by the Delaunay-first fill or not tried: the
            // advance, with the Delaunay resort should it stick.
            let resort = TetParams {
                delaunay: match params.delaunay {
                    DelaunayUse::First => DelaunayUse::Resort,
                    other => other,
                },
                ..params.clone()
            };
            // The refill is for the Delaunay fill's worst spots: a
            // cavity handed over gets the advance's fill as the default
            // mode makes it. A refill of it ran for minutes on the
            // thin-layer CAD cavities (tests/tetra_thin.rs), hole after
            // hole of needles, and mended one of the building's 41 faces
            // over 70 degrees.
            let (p, t, s) = advance_or_resort(&cavity, &resort)?;
            finish(n0, p, t, s, t0, &outer, params)
        }
    };
    let Finished {
        pts,
        mut tets,
        mut stats,
        ..
    } = done;
    let new_points = used_new_points(n0, &pts, &mut tets);
    stats.tets = tets.len();
    stats.new_points = new_points.len();
    let out = TetFill {
        new_points,
        tets,
        stats,
    };
    if params.verify {
        verify(points, boundary, &out)?;
    }
    Ok(out)
}

/// The Delaunay resort as the default path calls it: points and tets of the
/// whole cavity, or None where it fails.
type DelaunayResort<'a> = dyn Fn(&mut TetStats) -> Option<(Vec<DVec3>, Vec<[u32; 4]>)> + 'a;

/// The cavity one fill works on, with what every way of filling it needs.
#[derive(Clone, Copy)]
struct Cavity<'a> {
    points: &'a [DVec3],
    boundary: &'a [[u32; 3]],
    size: &'a (dyn Fn(DVec3) -> f64 + Sync),
    outer: &'a ortho::OuterCells,
    /// The Delaunay resort of the whole cavity.
    by_delaunay: &'a DelaunayResort<'a>,
}

/// The guard: a Delaunay-first fill `f` with faces over checkMesh's limit
/// or flat tets is never returned without the default path's fill (the
/// advance, the Delaunay resort if it sticks) to hold it against; the
/// better of the two is kept.
fn guarded(f: Finished, cavity: &Cavity, params: &TetParams) -> Finished {
    tracing::debug!(
        "tetra delaunay-first fill: {} faces over 70 deg, worst {:.2} deg, worst mean ratio {:.2e}; the advance fills the cavity too",
        f.severe,
        f.stats.max_non_orthogonality,
        f.stats.min_quality_after
    );
    let t1 = Instant::now();
    let resort = TetParams {
        delaunay: DelaunayUse::Resort,
        ..params.clone()
    };
    let Cavity {
        points,
        outer,
        size,
        ..
    } = *cavity;
    let other = advance_or_resort(cavity, &resort).map(|(p, t, s)| {
        let n0 = points.len();
        refined(finish(n0, p, t, s, t1, outer, params), outer, size, params)
    });
    let mut kept = match other {
        Ok(g) => {
            let (mut kept, dropped) = if g.rank() < f.rank() { (g, f) } else { (f, g) };
            kept.stats.time_advance += dropped.stats.time_advance;
            kept.stats.time_improve += dropped.stats.time_improve;
            kept
        }
        Err(e) => {
            tracing::debug!("tetra advance after the delaunay-first fill: {e}");
            f
        }
    };
    kept.stats.delaunay_guarded += 1;
    kept
}

/// The interior points (ids from `n0` on) some tet of `tets` uses, in id
/// order; the tets are renumbered to them. Points left behind by deleted
/// tets are dropped; the boundary points (ids below `n0`) keep their ids.
fn used_new_points(n0: usize, pts: &[DVec3], tets: &mut [[u32; 4]]) -> Vec<DVec3> {
    let mut remap = vec![u32::MAX; pts.len()];
    for t in tets.iter() {
        for &p in t {
            remap[p as usize] = 0;
        }
    }
    let mut new_points = Vec::new();
    for i in n0..pts.len() {
        if remap[i] == 0 {
            remap[i] = (n0 + new_points.len()) as u32;
            new_points.push(pts[i]);
        }
    }
    for t in tets.iter_mut() {
        for p in t.iter_mut() {
            if *p as usize >= n0 {
                *p = remap[*p as usize];
            }
        }
    }
    new_points
}

/// A fill after its quality pass and non-orthogonality repair, with the
/// figures the Delaunay-first guard judges it by.
struct Finished {
    pts: Vec<DVec3>,
    tets: Vec<[u32; 4]>,
    stats: TetStats,
    /// Faces over checkMesh's limit of 70 degrees (`ortho::non_orthogonality`).
    severe: usize,
    /// Tets on two faces of one outer cell (`untwin`): checkMesh flags the
    /// two cells joined twice, and fails the tet's aspect ratio where it is
    /// flat (the wing's was).
    twins: usize,
}

impl Finished {
    /// Every face within checkMesh's limit and no tet flatter than any the
    /// advance may make (`quality::MIN_QUALITY`: checkMesh fails such a
    /// cell on its aspect ratio or skewness).
    fn sound(&self) -> bool {
        self.twins == 0 && self.severe == 0 && self.stats.min_quality_after >= quality::MIN_QUALITY
    }

    /// What the guard compares, lower better: tets joining two faces of
    /// one outer cell or flat tets at all, then the worst angle (what a
    /// solver feels), then the faces over 70 degrees, then the tets.
    fn rank(&self) -> (bool, f64, usize, usize) {
        (
            self.twins > 0 || self.stats.min_quality_after < quality::MIN_QUALITY,
            self.stats.max_non_orthogonality,
            self.severe,
            self.tets.len(),
        )
    }
}

/// `f` with the holes round its worst faces re-filled by the advance
/// (`refill`), and its figures measured again if any was.
fn refined(
    mut f: Finished,
    outer: &ortho::OuterCells,
    size: &(dyn Fn(DVec3) -> f64 + Sync),
    params: &TetParams,
) -> Finished {
    let n = refill::refill_worst(&mut f.pts, &mut f.tets, outer, size, params, &mut f.stats);
    if n > 0 {
        f.stats.refilled_holes += n;
        let (worst, severe) = ortho::non_orthogonality(&f.pts, &f.tets, outer);
        f.stats.max_non_orthogonality = worst;
        f.severe = severe;
        f.stats.min_quality_after = improve::min_quality(&f.pts, &f.tets);
        f.twins = untwin::count(&f.tets, outer);
    }
    f
}

/// The quality pass (`improve`) and the non-orthogonality repair (`ortho`)
/// on a fill begun at `t0` whose points from `n_fixed` on are its own.
fn finish(
    n_fixed: usize,
    mut pts: Vec<DVec3>,
    mut tets: Vec<[u32; 4]>,
    mut stats: TetStats,
    t0: Instant,
    outer: &ortho::OuterCells,
    params: &TetParams,
) -> Finished {
    stats.time_advance = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    improve::improve(&mut pts, n_fixed, &mut tets, params, &mut stats);
    if params.ortho_repair {
        let os = ortho::repair(&mut pts, n_fixed, &mut tets, outer);
        stats.ortho_flips += os.flips23 + os.flips32 + os.edge_removals;
        stats.ortho_moves += os.moves;
        stats.ortho_inserted += os.inserted;
        stats.min_quality_after = improve::min_quality(&pts, &tets);
    }
    let (worst, severe) = ortho::non_orthogonality(&pts, &tets, outer);
    stats.max_non_orthogonality = worst;
    // Only the Delaunay-first guard reads it.
    let twins = if params.delaunay == DelaunayUse::First {
        untwin::count(&tets, outer)
    } else {
        0
    };
    stats.time_improve = t1.elapsed().as_secs_f64();
    Finished {
        pts,
        tets,
        stats,
        severe,
        twins,
    }
}

/// What a Delaunay fill is of, which decides what it does with what it
/// cannot recover and with its flat tets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ResortKind {
    /// The whole cavity, before any advance: a triangle not recovered
    /// hands the cavity to the advance; flat tets and tets on two faces of
    /// one outer cell are opened into the pocket the advance fills.
    First,
    /// The pocket the advance's restarts left open: what recovery leaves
    /// and the flat tets go to the advance, as a smaller pocket.
    Pocket,
    /// The whole cavity, after the advance stuck on it and the pocket's
    /// resort failed: flat tets kept for the quality pass.
    Whole,
}

/// The Delaunay fill of the cavity (`delaunay`), with what boundary
/// recovery leaves (a pocket round the triangles not recovered) filled by
/// the frontal advance: the points (the cavity's, then any new ones) and
/// tets, or None if either part fails.
fn delaunay_fill(
    points: &[DVec3],
    boundary: &[[u32; 3]],
    size: &(dyn Fn(DVec3) -> f64 + Sync),
    params: &TetParams,
    kind: ResortKind,
    outer: &ortho::OuterCells,
    stats: &mut TetStats,
) -> Option<(Vec<DVec3>, Vec<[u32; 4]>)> {
    let first = kind == ResortKind::First;
    let t = Instant::now();
    let o = match resort::fill_rounds(points, boundary) {
        Ok(Some(o)) => o,
        Ok(None) => {
            tracing::debug!("tetra delaunay fill: the inside leaks past the boundary");
            return None;
        }
        Err(e) => {
            tracing::debug!("tetra delaunay fill: {e}");
            return None;
        }
    };
    tracing::debug!(
        "tetra delaunay fill: {} tets, {} boundary triangles not recovered, pocket of {} faces, {:.3} s",
        o.tets.len(),
        o.missing,
        o.pocket.len(),
        t.elapsed().as_secs_f64()
    );
    if first && o.missing > 0 {
        // Recovery falls short where the cavity is CAD-like (sharp edges,
        // fans, thin layers): there the advance fills better, and sooner
        // than a pocket, the quality pass and the repair here would.
        tracing::debug!("tetra delaunay-first fill: {} boundary triangles not recovered; the advance fills the cavity", o.missing);
        return None;
    }
    let mut tets = o.tets;
    let mut pocket = o.pocket;
    // Not on the whole cavity's resort: it runs after the advance has
    // stuck on this very cavity (the thin-layer CAD cavities of
    // tests/tetra_thin.rs), and a pocket handed back to it was not tried
    // there, so it keeps its flat tets for the quality pass. The open
    // pocket's resort has the whole cavity's behind it.
    let opened = if kind != ResortKind::Whole {
        open_flat_tets(points, outer, &mut tets, &mut pocket)
    } else {
        0
    };
    if opened > 0 {
        tracing::debug!(
            "tetra delaunay fill: {opened} flat tets opened, pocket of {} faces",
            pocket.len()
        );
    }
    let mut pts = points.to_vec();
    if !pocket.is_empty() {
        if let Err(e) = validate(points, &pocket) {
            tracing::debug!("tetra delaunay pocket: {e}");
            return None;
        }
        // The pocket is the last resort: every rescue at least at its
        // default, whatever the caller turned down.
        let d = TetParams::default();
        let pocket_params = TetParams {
            max_class: params.max_class.max(d.max_class),
            max_restarts: params.max_restarts.max(d.max_restarts),
            star_max_faces: params.star_max_faces.max(d.star_max_faces),
            relaxed_rounds: params.relaxed_rounds.max(d.relaxed_rounds),
            seal_rounds: params.seal_rounds.max(d.seal_rounds),
            carve: true,
            work_per_face: params.work_per_face.max(d.work_per_face),
            ..params.clone()
        };
        let mut m = advance::Mesher::new(points, &pocket, size, &pocket_params);
        if let Err(e) = m.run() {
            tracing::debug!("tetra delaunay pocket: {e}");
            return None;
        }
        let (p, t, s) = m.finish();
        *stats += &s;
        pts = p;
        tets.extend(t);
        if kind != ResortKind::Whole {
            // The pocket's rescues may close one in (the wing's trailing
            // edge did); a Delaunay-first fill that keeps one meets the
            // guard (`Finished::twins`).
            let (mended, left) = untwin::untwin(&pts, &mut tets, outer);
            if mended + left > 0 {
                tracing::debug!("tetra delaunay pocket: {mended} tets on two faces of one outer cell flipped away, {left} left");
            }
        }
    }
    stats.delaunay_fills += 1;
    Some((pts, tets))
}

/// The face `fc` (local corners) of tet `t`, ordered so that the tet lies
/// on its positive side (a hole's face, normal into the hole).
fn face_towards(points: &[DVec3], t: [u32; 4], fc: [usize; 3]) -> [u32; 3] {
    let mut f = fc.map(|i| t[i]);
    let opp = t[6 - fc[0] - fc[1] - fc[2]];
    let [a, b, c] = f.map(|x| points[x as usize]);
    if crate::geom::predicates::orient3d(a, b, c, points[opp as usize]) < 0.0 {
        f.swap(0, 1);
    }
    f
}

/// Below this mean ratio a tet of the Delaunay fill counts as flat: four
/// boundary points nearly on one plane (two wall triangles meeting at
/// almost 180 degrees, a tet folded over them) that no flip or point move
/// in the quality pass can mend, as all its corners are fixed.
const FLAT_DELAUNAY: f64 = quality::MIN_QUALITY;

/// Below this mean ratio a Delaunay tet on two boundary faces counts as
/// folded over them (both halves of a split hexahedron top, a fold of the
/// wall), whatever the outer cells: the wing's trailing edge gave one of
/// aspect ratio 5,584 that joined two cells by two faces.
const FOLDED_DELAUNAY: f64 = 0.05;

/// The boundary faces (sorted) of `tets`: faces used once that are not
/// faces of `pocket` (what is left open).
fn pocket_walls(tets: &[[u32; 4]], pocket: &[[u32; 3]]) -> rustc_hash::FxHashSet<[u32; 3]> {
    use check::{sorted3, TET_FACES};
    let mut uses: rustc_hash::FxHashMap<[u32; 3], u32> = rustc_hash::FxHashMap::default();
    for t in tets {
        for fc in TET_FACES {
            *uses.entry(sorted3(fc.map(|i| t[i]))).or_default() += 1;
        }
    }
    let open: rustc_hash::FxHashSet<[u32; 3]> = pocket.iter().map(|f| sorted3(*f)).collect();
    uses.into_iter()
        .filter(|(k, n)| *n == 1 && !open.contains(k))
        .map(|(k, _)| k)
        .collect()
}

/// Takes the flat tets of a Delaunay fill out with every tet that shares a
/// face with one of them, and adds the hole to `pocket` (faces with the
/// hole on their positive side, as the cavity boundary's), so that the
/// advance fills it with points of its own. Returns how many flat tets
/// there were.
fn open_flat_tets(
    points: &[DVec3],
    outer: &ortho::OuterCells,
    tets: &mut Vec<[u32; 4]>,
    pocket: &mut Vec<[u32; 3]>,
) -> usize {
    use check::{sorted3, TET_FACES};
    use rustc_hash::{FxHashMap, FxHashSet};
    // A tet on two boundary faces of one outer cell (both halves of a
    // hexahedron's split top) would join the two cells by two faces,
    // which checkMesh flags (and fails on the aspect ratio where the tet
    // is flat, as such tets mostly are).
    let on_one_cell = |t: [u32; 4]| untwin::twin_faces(outer, t).is_some();
    let walls: FxHashSet<[u32; 3]> = pocket_walls(tets, pocket);
    let on_two_walls = |t: [u32; 4]| {
        TET_FACES
            .iter()
            .filter(|fc| walls.contains(&sorted3(fc.map(|j| t[j]))))
            .count()
            >= 2
    };
    let flat: Vec<usize> = (0..tets.len())
        .filter(|&i| {
            let q = quality::tet_quality(points, tets[i]);
            q < FLAT_DELAUNAY
                || on_one_cell(tets[i])
                || (q < FOLDED_DELAUNAY && on_two_walls(tets[i]))
        })
        .collect();
    if flat.is_empty() {
        return 0;
    }
    let faces: FxHashSet<[u32; 3]> = flat
        .iter()
        .flat_map(|&i| TET_FACES.map(|fc| sorted3(fc.map(|j| tets[i][j]))))
        .collect();
    let (out, kept): (Vec<[u32; 4]>, Vec<[u32; 4]>) = tets.iter().partition(|t| {
        TET_FACES
            .iter()
            .any(|fc| faces.contains(&sorted3(fc.map(|j| t[j]))))
    });
    *tets = kept;
    // Faces of the tets taken out: those used twice are inside the hole;
    // one already in the pocket (the other way round) joins the two holes.
    let mut uses: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    for t in &out {
        for fc in TET_FACES {
            *uses.entry(sorted3(fc.map(|i| t[i]))).or_default() += 1;
        }
    }
    let mut old: FxHashMap<[u32; 3], usize> = pocket
        .iter()
        .enumerate()
        .map(|(i, f)| (sorted3(*f), i))
        .collect();
    let mut drop = vec![false; pocket.len()];
    let mut added = Vec::new();
    for t in &out {
        for fc in TET_FACES {
            let key = sorted3(fc.map(|i| t[i]));
            if uses[&key] == 2 {
                continue;
            }
            if let Some(i) = old.remove(&key) {
                drop[i] = true;
                continue;
            }
            added.push(face_towards(points, *t, fc));
        }
    }
    let mut i = 0;
    pocket.retain(|_| {
        i += 1;
        !drop[i - 1]
    });
    pocket.extend(added);
    flat.len()
}

/// Rings of tets round the faces the restarts leave open that are taken
/// out before the pocket's Delaunay resort. The open front itself is the
/// advance's worst: on the building's spire (with the crown's deep
/// valleys split the other way) its 104 faces gave a Delaunay recovery that
/// left 27 of its 71 missing triangles missing, and the pocket then handed
/// to the advance had points 1.6e-16 apart; two rings out, all 234 faces
/// were recovered and the building meshed at 74.1
/// degrees, Mesh OK, where the whole cavity's resort failed checkMesh
/// (five flat cells, aspect ratio 6.6e8).
const POCKET_RESORT_RINGS: usize = 2;

/// The frontal advance with its rescues; if the restarts leave faces
/// open and the Delaunay resort is on, the Delaunay fill of the pocket
/// they leave (widened by `POCKET_RESORT_RINGS`), else of the whole
/// cavity, and only if both fail the advance's last resorts.
#[allow(clippy::type_complexity)]
fn advance_or_resort(
    cavity: &Cavity,
    params: &TetParams,
) -> Result<(Vec<DVec3>, Vec<[u32; 4]>, TetStats), TetraError> {
    let Cavity {
        points,
        boundary,
        size,
        outer,
        by_delaunay,
    } = *cavity;
    let mut m = advance::Mesher::new(points, boundary, size, params);
    let resort = params.delaunay == DelaunayUse::Resort;
    if !m.run_restarts(resort) && resort {
        // The open pocket alone first, widened by `POCKET_RESORT_RINGS`
        // rings of the advance's tets: the rest of its tets stay.
        m.delete_around_open(POCKET_RESORT_RINGS);
        let pocket: Vec<[u32; 3]> = m
            .front
            .alive_ids()
            .iter()
            .map(|&f| m.front.faces[f as usize].v)
            .collect();
        let mut stats = TetStats::default();
        let filled = delaunay_fill(
            &m.pts,
            &pocket,
            size,
            params,
            ResortKind::Pocket,
            outer,
            &mut stats,
        );
        if let Some((p, t)) = filled {
            tracing::debug!(
                "tetra delaunay resort: the open pocket of {} faces filled with {} tets",
                pocket.len(),
                t.len()
            );
            let (_, mut tets, mut s) = m.finish();
            tets.extend(t);
            s += &stats;
            return Ok((p, tets, s));
        }
        let mut stats = TetStats {
            restarts: m.stats.restarts,
            escalated_faces: m.stats.escalated_faces,
            ..TetStats::default()
        };
        if let Some((p, t)) = by_delaunay(&mut stats) {
            return Ok((p, t, stats));
        }
    }
    if let Err(mut e) = m.last_resorts() {
        // Say where: the open front goes to a file (the dump directory if
        // set, else the temp directory) named in the error.
        if let TetraError::Stuck { faces, written, .. } = &mut e {
            let dir = std::env::var_os("HEXDOM_TETRA_DUMP")
                .map(std::path::PathBuf::from)
                .unwrap_or_else(std::env::temp_dir);
            let path = dir.join(format!("hexdom_stuck_front_{}.vtk", boundary.len()));
            match dump::write_vtk_triangles(&path, faces) {
                Ok(()) => *written = Some(path),
                Err(err) => tracing::warn!("could not write {}: {err}", path.display()),
            }
        }
        return Err(e);
    }
    Ok(m.finish())
}

/// Check a fill: every tet positive (exact), every boundary triangle used by
/// exactly one tet on its normal side, every other face by exactly two.
pub fn verify(points: &[DVec3], boundary: &[[u32; 3]], fill: &TetFill) -> Result<(), TetraError> {
    use crate::geom::predicates::orient3d;
    use rustc_hash::FxHashMap;
    let p = |i: u32| {
        if (i as usize) < points.len() {
            points[i as usize]
        } else {
            fill.new_points[i as usize - points.len()]
        }
    };
    let err = |what: String| Err(TetraError::Verify { what });
    // face -> (count, oriented copy of the last use, from the tet's outside)
    let mut faces: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    for (ti, t) in fill.tets.iter().enumerate() {
        let [a, b, c, d] = t.map(p);
        if orient3d(a, b, c, d) <= 0.0 {
            return err(format!(
                "tet {ti} {t:?} is not positive, near {}",
                (a + b + c + d) / 4.0
            ));
        }
        for fc in check::TET_FACES {
            *faces.entry(check::sorted3(fc.map(|i| t[i]))).or_default() += 1;
        }
    }
    for (bi, b) in boundary.iter().enumerate() {
        match faces.remove(&check::sorted3(*b)) {
            Some(1) => {}
            n => {
                return err(format!(
                    "boundary triangle {bi} {b:?} is used by {} tets",
                    n.unwrap_or(0)
                ))
            }
        }
    }
    if let Some((f, n)) = faces.iter().find(|(_, &n)| n != 2) {
        return err(format!(
            "interior face {f:?} is shared by {n} tets, near {}",
            p(f[0])
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The counters by name are listed once each, in the report's order
    /// (`report.json`'s `tet_counts`), and the total counts only the
    /// fallbacks, not their extent.
    #[test]
    fn counters_are_listed_once_in_the_report_order() {
        let s = TetStats {
            tets: 100,
            escalated_faces: 3,
            tets_deleted: 40,
            restarts: 1,
            delaunay_fills: 2,
            ortho_inserted: 9,
            ..Default::default()
        };
        let names: Vec<_> = s.counts().iter().map(|c| c.0).collect();
        assert_eq!(
            names,
            [
                "escalated_faces",
                "restarts",
                "tets_deleted",
                "star_fills",
                "pocket_fills",
                "relaxed_rounds",
                "sealed_pockets",
                "carved_pockets",
                "delaunay_fills",
                "delaunay_guarded",
                "refilled_holes",
                "flips23",
                "flips32",
                "smooth_moves",
                "ortho_flips",
                "ortho_moves",
                "ortho_inserted",
            ]
        );
        assert_eq!(s.fallbacks().len(), 10);
        assert_eq!(s.fallback_total(), 1 + 2);
        let mut sum = s.clone();
        sum += &s;
        assert_eq!(sum.tets, 200);
        assert_eq!(
            sum.counts().iter().map(|c| c.1).sum::<usize>(),
            2 * (3 + 40 + 1 + 2 + 9)
        );
    }
}

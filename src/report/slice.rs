//! A picture of the mesh cut by an axis-aligned plane: every cell the plane
//! crosses is drawn as the polygon where the plane cuts it, filled by cell
//! shape and outlined, so layers, octants and the tetrahedral band show at
//! a glance without ParaView.
//!
//! Which vertices lie on which side is decided by an exact comparison of
//! the vertex coordinate with the plane's value (a vertex exactly on the
//! plane counts as above it). A cell is cut when it has vertices on both
//! sides; so a plane through a layer of mesh nodes draws the cells just
//! below it (their top faces) once, not both neighbours.
//!
//! The cut polygon's points are the crossings of the cell's edges with the
//! plane, ordered by angle about their centroid in the plane. That order is
//! right for a convex cell and for a star-shaped cell whose cut is
//! star-shaped about that centroid — octants with split faces (the
//! crossings of a hanging edge lie on the straight side of the octant),
//! prisms and tetrahedra all are; a strongly non-convex polyhedron could be
//! drawn with a wrong outline, never with a wrong colour or count.

use super::font::{draw_text, text_width, GLYPH_H};
use super::ReportError;
use crate::mesh::quality::cell_shape;
pub use crate::mesh::quality::ShapeClass;
use crate::mesh::{PatchKind, PolyMesh};
use rayon::prelude::*;
use std::fmt;
use std::path::Path;
use std::str::FromStr;
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform,
};

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    fn letter(self) -> char {
        match self {
            Axis::X => 'x',
            Axis::Y => 'y',
            Axis::Z => 'z',
        }
    }

    /// The two in-plane axes (u to the right, v up): (y, z) for x, (x, z)
    /// for y, (x, y) for z.
    pub fn in_plane(self) -> (usize, usize) {
        match self {
            Axis::X => (1, 2),
            Axis::Y => (0, 2),
            Axis::Z => (0, 1),
        }
    }
}

/// The plane `axis = value`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub axis: Axis,
    pub value: f64,
}

impl FromStr for Plane {
    type Err = ReportError;

    /// Parses `x=0.5`, `Y = -1`, `z=0` (spaces allowed).
    fn from_str(s: &str) -> Result<Plane, ReportError> {
        let bad = || ReportError::BadPlane(s.to_string());
        let (a, v) = s.split_once('=').ok_or_else(bad)?;
        let axis = match a.trim().to_ascii_lowercase().as_str() {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            _ => return Err(bad()),
        };
        let value: f64 = v.trim().parse().map_err(|_| bad())?;
        if !value.is_finite() {
            return Err(bad());
        }
        Ok(Plane { axis, value })
    }
}

impl fmt::Display for Plane {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.axis.letter(), self.value)
    }
}

/// Fill colours of the classes.
impl ShapeClass {
    /// Fill colour (Okabe–Ito palette, told apart with the common forms of
    /// colour blindness): sky blue, orange, bluish green, reddish purple,
    /// yellow.
    pub fn rgb(self) -> [u8; 3] {
        match self {
            ShapeClass::Hex => [86, 180, 233],
            ShapeClass::Prism => [230, 159, 0],
            ShapeClass::Tet => [0, 158, 115],
            ShapeClass::Pyramid => [204, 121, 167],
            ShapeClass::Polyhedron => [240, 228, 66],
        }
    }
}

/// The polygon where the plane cuts one cell, in in-plane coordinates (see
/// [`Axis::in_plane`]), ordered counter-clockwise.
#[derive(Clone, Debug)]
pub struct CutPolygon {
    pub cell: u32,
    pub class: ShapeClass,
    pub points: Vec<[f64; 2]>,
}

/// What [`render_slice`] drew.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SliceStats {
    /// Cells drawn (cut by the plane and inside the window), by class.
    pub hex: usize,
    pub prism: usize,
    pub tet: usize,
    pub pyramid: usize,
    pub polyhedron: usize,
    /// All cells the plane cuts, inside the window or not.
    pub cells_cut: usize,
    /// The window drawn, `[umin, vmin, umax, vmax]`, and the image size:
    /// the window fills the top `map_height_px` rows, the legend band the
    /// rest of `height_px`.
    pub window: [f64; 4],
    pub width_px: u32,
    pub height_px: u32,
    pub map_height_px: u32,
}

impl SliceStats {
    /// Cells drawn of one class.
    pub fn count(&self, c: ShapeClass) -> usize {
        [
            self.hex,
            self.prism,
            self.tet,
            self.pyramid,
            self.polyhedron,
        ][c.slot()]
    }

    /// All cells drawn.
    pub fn drawn(&self) -> usize {
        ShapeClass::ALL.iter().map(|&c| self.count(c)).sum()
    }

    fn add(&mut self, c: ShapeClass) {
        let slots = [
            &mut self.hex,
            &mut self.prism,
            &mut self.tet,
            &mut self.pyramid,
            &mut self.polyhedron,
        ];
        *slots[c.slot()] += 1;
    }
}

/// The cut polygon of every cell the plane crosses, in cell order.
///
/// Only cells with a face that has vertices on both sides are visited (a
/// per-point side flag, then per face, then per cell), so the cost is one
/// pass over the faces plus work proportional to the cut. Cells that only
/// touch the plane (the cut has no area) are left out.
pub fn cut_cells(mesh: &PolyMesh, plane: Plane) -> Vec<CutPolygon> {
    let k = plane.axis.index();
    let c = plane.value;
    let (iu, iv) = plane.axis.in_plane();
    // Exact comparison: no rounding decides the side of a vertex.
    let above: Vec<bool> = mesh.points.par_iter().map(|p| p[k] >= c).collect();
    let face_cut: Vec<bool> = (0..mesh.n_faces())
        .into_par_iter()
        .map(|f| {
            let vs = mesh.face(f);
            let s0 = above[vs[0] as usize];
            vs.iter().any(|&v| above[v as usize] != s0)
        })
        .collect();
    let (off, faces) = mesh.cell_faces();
    (0..mesh.n_cells)
        .into_par_iter()
        .filter_map(|cell| {
            let cf = &faces[off[cell] as usize..off[cell + 1] as usize];
            if !cf.iter().any(|&f| face_cut[f as usize]) {
                return None;
            }
            // Each crossed edge once (it is on two of the cell's faces).
            let mut edges: Vec<(u32, u32)> = Vec::with_capacity(16);
            let mut pts: Vec<[f64; 2]> = Vec::with_capacity(16);
            for &f in cf {
                if !face_cut[f as usize] {
                    continue;
                }
                let vs = mesh.face(f as usize);
                for i in 0..vs.len() {
                    let (a, b) = (vs[i], vs[(i + 1) % vs.len()]);
                    if above[a as usize] == above[b as usize] {
                        continue;
                    }
                    let key = (a.min(b), a.max(b));
                    if edges.contains(&key) {
                        continue;
                    }
                    edges.push(key);
                    // Interpolate from the lower end so the same edge gives
                    // the same point from both of its faces and cells.
                    let (lo, hi) = if above[key.0 as usize] {
                        (mesh.points[key.1 as usize], mesh.points[key.0 as usize])
                    } else {
                        (mesh.points[key.0 as usize], mesh.points[key.1 as usize])
                    };
                    let t = (c - lo[k]) / (hi[k] - lo[k]);
                    let q = lo + t * (hi - lo);
                    pts.push([q[iu], q[iv]]);
                }
            }
            let points = order_polygon(pts)?;
            let class = ShapeClass::of(cell_shape(cf.iter().map(|&f| mesh.face(f as usize))));
            Some(CutPolygon {
                cell: cell as u32,
                class,
                points,
            })
        })
        .collect()
}

/// Orders points by angle about their centroid (counter-clockwise) and
/// drops repeats; `None` when fewer than three distinct points or no area
/// remain (the cell only touches the plane).
fn order_polygon(mut pts: Vec<[f64; 2]>) -> Option<Vec<[f64; 2]>> {
    pts.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    pts.dedup();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let cx = pts.iter().map(|p| p[0]).sum::<f64>() / n;
    let cy = pts.iter().map(|p| p[1]).sum::<f64>() / n;
    let mut keyed: Vec<(f64, [f64; 2])> = pts
        .into_iter()
        .map(|p| ((p[1] - cy).atan2(p[0] - cx), p))
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let poly: Vec<[f64; 2]> = keyed.into_iter().map(|(_, p)| p).collect();
    let area = polygon_area(&poly);
    (area > 0.0).then_some(poly)
}

/// Signed area (positive counter-clockwise).
fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let mut a = 0.0;
    for i in 0..p.len() {
        let (q, r) = (p[i], p[(i + 1) % p.len()]);
        a += q[0] * r[1] - r[0] * q[1];
    }
    0.5 * a
}

/// A window around the walls the plane cuts: the in-plane bounding box of
/// the wall faces (patches of kind wall or mapped wall) with vertices on
/// both sides of the plane, grown by `margin` times its larger side on
/// every side — for a picture of the body and its layers rather than the
/// whole domain. `None` when the plane cuts no wall face.
pub fn wall_window(mesh: &PolyMesh, plane: Plane, margin: f64) -> Option<[f64; 4]> {
    let k = plane.axis.index();
    let (iu, iv) = plane.axis.in_plane();
    let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
    for p in mesh
        .patches
        .iter()
        .filter(|p| matches!(p.kind, PatchKind::Wall | PatchKind::MappedWall { .. }))
    {
        for f in p.start..p.start + p.size {
            let vs = mesh.face(f);
            let s0 = mesh.points[vs[0] as usize][k] >= plane.value;
            if vs
                .iter()
                .all(|&v| (mesh.points[v as usize][k] >= plane.value) == s0)
            {
                continue;
            }
            for &v in vs {
                let q = mesh.points[v as usize];
                b[0] = b[0].min(q[iu]);
                b[1] = b[1].min(q[iv]);
                b[2] = b[2].max(q[iu]);
                b[3] = b[3].max(q[iv]);
            }
        }
    }
    if b[0] > b[2] {
        return None;
    }
    let m = margin.max(0.0) * (b[2] - b[0]).max(b[3] - b[1]);
    Some([b[0] - m, b[1] - m, b[2] + m, b[3] + m])
}

/// Largest image side accepted, in pixels.
const MAX_SIDE: u32 = 16384;

/// Cuts `mesh` by `plane` and writes a PNG of the cut cells to `path`.
///
/// `window` is `[umin, vmin, umax, vmax]` in the plane's coordinates (see
/// [`Axis::in_plane`]; `None`: the cut's bounding box with a small
/// margin); the image is `width_px` wide and as tall as the window's aspect
/// needs. Cells are filled by shape class, outlined in a thin dark line,
/// with a legend band under the picture: coloured boxes, labels, counts
/// and the plane.
/// Returns what was drawn; errors on a bad window or size, a plane that
/// cuts nothing, or a file that cannot be written.
pub fn render_slice(
    mesh: &PolyMesh,
    plane: Plane,
    window: Option<[f64; 4]>,
    width_px: u32,
    path: &Path,
) -> Result<SliceStats, ReportError> {
    if !(64..=MAX_SIDE).contains(&width_px) {
        return Err(ReportError::BadSize(format!(
            "width {width_px} px is outside 64..={MAX_SIDE}"
        )));
    }
    if let Some(w) = window {
        if !w.iter().all(|x| x.is_finite()) || w[0] >= w[2] || w[1] >= w[3] {
            return Err(ReportError::BadWindow(w));
        }
    }
    let polys = cut_cells(mesh, plane);
    if polys.is_empty() {
        let k = plane.axis.index();
        let lo = mesh
            .points
            .iter()
            .map(|p| p[k])
            .fold(f64::INFINITY, f64::min);
        let hi = mesh
            .points
            .iter()
            .map(|p| p[k])
            .fold(f64::NEG_INFINITY, f64::max);
        return Err(ReportError::NothingCut {
            plane: plane.to_string(),
            axis: plane.axis.letter(),
            lo,
            hi,
        });
    }
    let win = window.unwrap_or_else(|| {
        let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
        for p in polys.iter().flat_map(|p| &p.points) {
            b[0] = b[0].min(p[0]);
            b[1] = b[1].min(p[1]);
            b[2] = b[2].max(p[0]);
            b[3] = b[3].max(p[1]);
        }
        let m = 0.02 * (b[2] - b[0]).max(b[3] - b[1]);
        [b[0] - m, b[1] - m, b[2] + m, b[3] + m]
    });
    let (du, dv) = (win[2] - win[0], win[3] - win[1]);
    let height = (width_px as f64 * dv / du).round();
    if height > MAX_SIDE as f64 {
        return Err(ReportError::BadSize(format!(
            "the window is {:.3} times taller than wide: the image would be {height} px tall (at most {MAX_SIDE}); give a wider window",
            dv / du
        )));
    }
    let map_height_px = (height as u32).max(16);
    let scale = legend_scale(width_px);
    let height_px = map_height_px + legend_height(scale);
    let mut pix = Pixmap::new(width_px, height_px)
        .ok_or_else(|| ReportError::BadSize(format!("{width_px} x {height_px} px")))?;
    pix.fill(Color::WHITE);
    let sx = width_px as f64 / du;
    let sy = map_height_px as f64 / dv;
    let to_px = |p: [f64; 2]| (((p[0] - win[0]) * sx) as f32, ((win[3] - p[1]) * sy) as f32);

    let mut stats = SliceStats {
        cells_cut: polys.len(),
        window: win,
        width_px,
        height_px,
        map_height_px,
        ..Default::default()
    };
    let mut fills: Vec<PathBuilder> = (0..ShapeClass::ALL.len())
        .map(|_| PathBuilder::new())
        .collect();
    let mut sizes_px: Vec<f64> = Vec::with_capacity(polys.len());
    for poly in &polys {
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for p in &poly.points {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let inside = lo[0] <= win[2] && hi[0] >= win[0] && lo[1] <= win[3] && hi[1] >= win[1];
        if !inside {
            continue;
        }
        stats.add(poly.class);
        sizes_px.push((polygon_area(&poly.points) * sx * sy).sqrt());
        let pb = &mut fills[poly.class.slot()];
        let (x, y) = to_px(poly.points[0]);
        pb.move_to(x, y);
        for &p in &poly.points[1..] {
            let (x, y) = to_px(p);
            pb.line_to(x, y);
        }
        pb.close();
    }
    // Filled without anti-aliasing so neighbours tile without seams; the
    // outlines on top carry the edges.
    let mut paint = Paint {
        anti_alias: false,
        ..Paint::default()
    };
    let mut outline = PathBuilder::new();
    for (slot, pb) in fills.into_iter().enumerate() {
        let Some(path) = pb.finish() else { continue };
        let [r, g, b] = ShapeClass::ALL[slot].rgb();
        paint.set_color_rgba8(r, g, b, 255);
        pix.fill_path(
            &path,
            &paint,
            FillRule::Winding,
            Transform::identity(),
            None,
        );
        outline.push_path(&path);
    }
    // Thin outlines where cells are small on screen, so the colours stay
    // visible; one pixel where they are large.
    let median = if sizes_px.is_empty() {
        10.0
    } else {
        let m = sizes_px.len() / 2;
        *sizes_px.select_nth_unstable_by(m, |a, b| a.total_cmp(b)).1
    };
    let line_w = (0.12 * median).clamp(0.3, 1.0) as f32;
    if let Some(path) = outline.finish() {
        paint.anti_alias = true;
        paint.set_color_rgba8(30, 30, 30, 255);
        let stroke = Stroke {
            width: line_w,
            line_cap: LineCap::Butt,
            line_join: LineJoin::Miter,
            ..Stroke::default()
        };
        pix.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
    draw_legend(&mut pix, &stats, plane, map_height_px, scale);
    pix.save_png(path).map_err(|e| ReportError::Write {
        path: path.to_path_buf(),
        msg: e.to_string(),
    })?;
    Ok(stats)
}

/// Image pixels per font pixel of the legend.
fn legend_scale(width_px: u32) -> u32 {
    (width_px / 640).clamp(1, 4)
}

/// Height of the legend band.
fn legend_height(scale: u32) -> u32 {
    (GLYPH_H + 8) * scale
}

/// The legend band under the picture (from row `top`): a box per shape
/// class with its label and count, then the plane, on white above a rule.
fn draw_legend(pix: &mut Pixmap, stats: &SliceStats, plane: Plane, top: u32, scale: u32) {
    let box_side = GLYPH_H * scale;
    let pad = 4 * scale;
    let mut paint = Paint {
        anti_alias: false,
        ..Paint::default()
    };
    let fill = |pix: &mut Pixmap, paint: &Paint, x: u32, y: u32, w: u32, h: u32| {
        if let Some(r) = Rect::from_xywh(x as f32, y as f32, w as f32, h as f32) {
            pix.fill_rect(r, paint, Transform::identity(), None);
        }
    };
    paint.set_color_rgba8(255, 255, 255, 255);
    fill(pix, &paint, 0, top, pix.width(), legend_height(scale));
    paint.set_color_rgba8(30, 30, 30, 255);
    fill(pix, &paint, 0, top, pix.width(), scale);
    let y = top + (legend_height(scale) - box_side) / 2 + scale / 2;
    let mut x = pad;
    let ink = Color::from_rgba8(20, 20, 20, 255);
    for c in ShapeClass::ALL {
        paint.set_color_rgba8(30, 30, 30, 255);
        fill(pix, &paint, x, y, box_side, box_side);
        let [r, g, b] = c.rgb();
        paint.set_color_rgba8(r, g, b, 255);
        fill(
            pix,
            &paint,
            x + scale,
            y + scale,
            box_side - 2 * scale,
            box_side - 2 * scale,
        );
        x += box_side + pad;
        let text = format!("{} {}", c.label(), stats.count(c));
        draw_text(pix, x as f32, y as f32, scale, &text, ink);
        x += text_width(&text, scale) + 3 * pad;
    }
    draw_text(pix, x as f32, y as f32, scale, &plane.to_string(), ink);
}

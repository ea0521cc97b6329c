//! OpenFOAM case writer: `constant/polyMesh` in ascii or binary, the
//! minimal `system/` dictionaries, `<case>.foam`, and the multi-region
//! layout (`constant/<region>/polyMesh`, `constant/regionProperties`,
//! `system/<region>/`) that chtMultiRegionFoam expects.
//!
//! A case is written into a staging folder beside the target and swapped
//! in at the end (`case_dir`), so a failure never leaves a half-written
//! case, and only hexdom's own entries of an existing case are replaced.

use super::case_dir::{OutputTarget, Staging};
use super::{IoError, WriteFigures};
use crate::mesh::polymesh::{PatchKind, PolyMesh};
use std::fmt::Write as _;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Ascii or binary polyMesh files.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Format {
    #[default]
    Ascii,
    Binary,
}

/// How to write a case.
#[derive(Clone, Debug, Default)]
pub struct WriteOptions {
    pub format: Format,
    /// Write into `dir` when it already exists (only hexdom's own entries
    /// of it are replaced).
    pub overwrite: bool,
    /// Regions written as `solid` in `regionProperties` (the others are fluid).
    pub solid_regions: Vec<String>,
}

/// Writes a single-region case to `dir` (`constant/polyMesh`, the
/// `system/` files that are absent, `<name>.foam`), staged beside it and
/// swapped in at the end (see [`super::case_dir`]). Errors when `dir`
/// exists and `opts.overwrite` is off; with it, only hexdom's own entries
/// of `dir` are replaced.
pub fn write_case(dir: &Path, mesh: &PolyMesh, opts: &WriteOptions) -> Result<(), IoError> {
    let staging = begin(dir, opts)?;
    stage_case(staging.root(), staging.target(), mesh, opts)?;
    staging.commit()
}

/// Writes a multi-region case: `constant/<region>/polyMesh` per region,
/// `constant/regionProperties`, `system/<region>/{fvSchemes,fvSolution}`
/// where absent, staged and swapped in as [`write_case`] does. Region
/// names must be distinct, non-empty words.
pub fn write_case_regions(
    dir: &Path,
    regions: &[(String, PolyMesh)],
    opts: &WriteOptions,
) -> Result<(), IoError> {
    let staging = begin(dir, opts)?;
    stage_case_regions(staging.root(), staging.target(), regions, opts)?;
    staging.commit()
}

fn begin(dir: &Path, opts: &WriteOptions) -> Result<Staging, IoError> {
    if dir.exists() && !opts.overwrite {
        return Err(IoError::Exists(dir.to_path_buf()));
    }
    OutputTarget::prepare(dir, true)?.stage()
}

/// Writes the single-region case files into the staging folder `root`:
/// `constant/polyMesh`, and the `system/` files and `<name>.foam` that
/// `target` does not have yet. Returns what the polyMesh writer did.
pub fn stage_case(
    root: &Path,
    target: &OutputTarget,
    mesh: &PolyMesh,
    opts: &WriteOptions,
) -> Result<WriteFigures, IoError> {
    let fig = write_polymesh(&root.join("constant/polyMesh"), mesh, opts.format)?;
    write_system(&root.join("system"), &target.dir().join("system"), true)?;
    write_foam_file(root, target)?;
    Ok(fig)
}

/// [`stage_case`] for the multi-region layout; returns the polyMesh
/// writers' figures added up.
pub fn stage_case_regions(
    root: &Path,
    target: &OutputTarget,
    regions: &[(String, PolyMesh)],
    opts: &WriteOptions,
) -> Result<WriteFigures, IoError> {
    for (i, (name, _)) in regions.iter().enumerate() {
        if !is_word(name) {
            return Err(IoError::Invalid(format!(
                "region name '{name}' is not an OpenFOAM word"
            )));
        }
        if regions[..i].iter().any(|(n, _)| n == name) {
            return Err(IoError::Invalid(format!("region '{name}' given twice")));
        }
    }
    let system = target.dir().join("system");
    let mut fig = WriteFigures::default();
    for (name, mesh) in regions {
        fig = fig.plus(write_polymesh(
            &root.join("constant").join(name).join("polyMesh"),
            mesh,
            opts.format,
        )?);
        write_system(&root.join("system").join(name), &system.join(name), false)?;
    }
    write_system(&root.join("system"), &system, true)?;
    let mut s = header(
        "dictionary",
        "constant",
        "regionProperties",
        Format::Ascii,
        None,
    );
    s.push_str("regions\n(\n");
    let (solid, fluid): (Vec<&String>, Vec<&String>) = regions
        .iter()
        .map(|(n, _)| n)
        .partition(|n| opts.solid_regions.contains(n));
    for (kind, list) in [("fluid", fluid), ("solid", solid)] {
        let names: Vec<&str> = list.iter().map(|s| s.as_str()).collect();
        let _ = writeln!(s, "    {kind:<8} ({})", names.join(" "));
    }
    s.push_str(
        ");\n\n// ************************************************************************* //\n",
    );
    write_file(&root.join("constant/regionProperties"), s.as_bytes())?;
    write_foam_file(root, target)?;
    Ok(fig)
}

/// `<name>.foam` (empty; ParaView opens the case by it), unless the target
/// has one.
fn write_foam_file(root: &Path, target: &OutputTarget) -> Result<(), IoError> {
    let name = format!("{}.foam", target.name());
    if target.dir().join(&name).exists() {
        return Ok(());
    }
    write_file(&root.join(name), b"")
}

fn is_word(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| !c.is_whitespace() && !"\"'/;{}()[]#$\\".contains(c))
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    if let Some(p) = path.parent() {
        fs::create_dir_all(p).map_err(|e| IoError::io(p, e))?;
    }
    fs::write(path, bytes).map_err(|e| IoError::io(path, e))
}

/// The `FoamFile` header of a file.
fn header(class: &str, location: &str, object: &str, format: Format, note: Option<&str>) -> String {
    let mut s = String::new();
    s.push_str(
        "/*--------------------------------*- C++ -*----------------------------------*\\\n",
    );
    s.push_str("  Written by hexdom, a hex-dominant mesh generator (OpenFOAM format)\n");
    s.push_str(
        "\\*---------------------------------------------------------------------------*/\n",
    );
    s.push_str("FoamFile\n{\n    version     2.0;\n");
    let _ = writeln!(
        s,
        "    format      {};",
        if format == Format::Binary {
            "binary"
        } else {
            "ascii"
        }
    );
    if format == Format::Binary {
        s.push_str("    arch        \"LSB;label=32;scalar=64\";\n");
    }
    let _ = writeln!(s, "    class       {class};");
    if let Some(n) = note {
        let _ = writeln!(s, "    note        \"{n}\";");
    }
    let _ = writeln!(s, "    location    \"{location}\";");
    let _ = writeln!(s, "    object      {object};");
    s.push_str(
        "}\n// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //\n\n",
    );
    s
}

const FOOTER: &str =
    "\n\n// ************************************************************************* //\n";

struct File {
    w: BufWriter<fs::File>,
    path: PathBuf,
    /// Bytes put so far.
    bytes: u64,
}

impl File {
    fn create(path: &Path) -> Result<File, IoError> {
        let f = fs::File::create(path).map_err(|e| IoError::io(path, e))?;
        Ok(File {
            w: BufWriter::with_capacity(1 << 20, f),
            path: path.to_path_buf(),
            bytes: 0,
        })
    }
    fn put(&mut self, b: &[u8]) -> Result<(), IoError> {
        self.bytes += b.len() as u64;
        self.w.write_all(b).map_err(|e| IoError::io(&self.path, e))
    }
    /// Flushes and syncs the file; returns its bytes.
    fn finish(mut self) -> Result<u64, IoError> {
        self.w.flush().map_err(|e| IoError::io(&self.path, e))?;
        let f = self
            .w
            .into_inner()
            .map_err(|e| IoError::io(&self.path, e.into_error()))?;
        f.sync_all().map_err(|e| IoError::io(&self.path, e))?;
        Ok(self.bytes)
    }
}

/// Writes a binary list: `\nN\n(` raw bytes `)`, or just the count when
/// empty (OpenFOAM reads no delimiters for an empty binary list).
fn put_binary_list<T: Copy>(
    out: &mut File,
    items: &[T],
    le: impl Fn(T, &mut Vec<u8>),
) -> Result<(), IoError> {
    out.put(format!("\n{}\n", items.len()).as_bytes())?;
    if !items.is_empty() {
        out.put(b"(")?;
        let mut buf = Vec::with_capacity(1 << 16);
        for chunk in items.chunks(1 << 12) {
            buf.clear();
            for &x in chunk {
                le(x, &mut buf);
            }
            out.put(&buf)?;
        }
        out.put(b")")?;
    }
    Ok(())
}

/// [`put_binary_list`] of labels: on a little-endian machine their bytes
/// go out as they are in memory, with no copy.
fn put_binary_labels(out: &mut File, labels: &[u32]) -> Result<(), IoError> {
    if cfg!(target_endian = "big") {
        return put_binary_list(out, labels, |x, b| b.extend_from_slice(&x.to_le_bytes()));
    }
    out.put(format!("\n{}\n", labels.len()).as_bytes())?;
    if !labels.is_empty() {
        out.put(b"(")?;
        out.put(bytemuck::cast_slice(labels))?;
        out.put(b")")?;
    }
    Ok(())
}

/// An ascii list: its length, then each item as `item` writes it, the
/// text going out in pieces of about 64 KiB.
fn put_ascii_list<T>(
    out: &mut File,
    items: impl ExactSizeIterator<Item = T>,
    item: impl Fn(&mut String, T),
) -> Result<(), IoError> {
    out.put(format!("{}\n(\n", items.len()).as_bytes())?;
    let mut s = String::with_capacity(1 << 17);
    for x in items {
        item(&mut s, x);
        if s.len() > (1 << 16) {
            out.put(s.as_bytes())?;
            s.clear();
        }
    }
    out.put(s.as_bytes())?;
    out.put(b")")
}

/// Writes `constant/polyMesh` (or a region's) into `dir`. Returns the
/// bytes written (counted as they go out) and the time taken, fsync of
/// each file included; both and the rate are also logged at debug level
/// (`HEXDOM_LOG=hexdom::io=debug`).
pub fn write_polymesh(
    dir: &Path,
    mesh: &PolyMesh,
    format: Format,
) -> Result<WriteFigures, IoError> {
    let t0 = std::time::Instant::now();
    let bytes = write_polymesh_files(dir, mesh, format)?;
    let fig = WriteFigures {
        bytes,
        seconds: t0.elapsed().as_secs_f64(),
    };
    tracing::debug!(
        ?format,
        bytes,
        secs = fig.seconds,
        mb_per_s = fig.mb_per_s(),
        "write_polymesh"
    );
    Ok(fig)
}

/// The polyMesh files; returns their bytes.
fn write_polymesh_files(dir: &Path, mesh: &PolyMesh, format: Format) -> Result<u64, IoError> {
    fs::create_dir_all(dir).map_err(|e| IoError::io(dir, e))?;
    // The FoamFile location: the path from `constant` on (as OpenFOAM writes it).
    let comps: Vec<String> = dir
        .components()
        .map(|c| c.as_os_str().to_string_lossy().to_string())
        .collect();
    let from = comps
        .iter()
        .rposition(|c| c == "constant")
        .unwrap_or(comps.len().saturating_sub(2));
    let location = comps[from..].join("/");
    if let Some(p) = mesh.points.iter().position(|p| !p.is_finite()) {
        return Err(IoError::Invalid(format!(
            "point {p} is not finite: ({} {} {})",
            mesh.points[p].x, mesh.points[p].y, mesh.points[p].z
        )));
    }
    let note = format!(
        "nPoints:{}  nCells:{}  nFaces:{}  nInternalFaces:{}",
        mesh.points.len(),
        mesh.n_cells,
        mesh.n_faces(),
        mesh.n_internal_faces()
    );

    // The four big files are written each on its own thread: their
    // formatting runs side by side and their fsyncs overlap. Each file's
    // bytes are what one thread writes; errors are reported in file order.
    let (location, note) = (&location[..], &note[..]);
    let files: [&(dyn Fn() -> Result<u64, IoError> + Sync); 4] = [
        &|| write_points(dir, location, mesh, format),
        &|| write_faces(dir, location, mesh, format),
        &|| write_labels(dir, location, note, "owner", &mesh.owner, format),
        &|| write_labels(dir, location, note, "neighbour", &mesh.neighbour, format),
    ];
    let written: Vec<Result<u64, IoError>> = std::thread::scope(|s| {
        let running: Vec<_> = files.iter().map(|f| s.spawn(*f)).collect();
        running
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    let mut bytes = 0;
    for w in written {
        bytes += w?;
    }

    // boundary
    let mut s = header(
        "polyBoundaryMesh",
        location,
        "boundary",
        Format::Ascii,
        None,
    );
    let _ = writeln!(s, "{}\n(", mesh.patches.len());
    for p in &mesh.patches {
        let _ = writeln!(s, "    {}\n    {{", p.name);
        let _ = writeln!(s, "        type            {};", p.kind.type_name());
        if !p.in_groups.is_empty() {
            let _ = writeln!(
                s,
                "        inGroups        {}({});",
                p.in_groups.len(),
                p.in_groups.join(" ")
            );
        }
        let _ = writeln!(s, "        nFaces          {};", p.size);
        let _ = writeln!(s, "        startFace       {};", p.start);
        if let PatchKind::MappedWall {
            sample_region,
            sample_patch,
        } = &p.kind
        {
            s.push_str("        sampleMode      nearestPatchFace;\n");
            let _ = writeln!(s, "        sampleRegion    {sample_region};");
            let _ = writeln!(s, "        samplePatch     {sample_patch};");
            s.push_str("        offsetMode      uniform;\n        offset          (0 0 0);\n");
        }
        s.push_str("    }\n");
    }
    s.push(')');
    s.push_str(FOOTER);
    write_file(&dir.join("boundary"), s.as_bytes())?;
    bytes += s.len() as u64;

    let cells: Vec<_> = mesh
        .cell_zones
        .iter()
        .map(|z| (&z.name, &z.cells[..], None))
        .collect();
    bytes += write_zones(dir, location, "cellZones", "cellLabels", &cells)?;
    let flips: Vec<Vec<u32>> = mesh
        .face_zones
        .iter()
        .map(|z| z.flip.iter().map(|&b| b as u32).collect())
        .collect();
    let faces: Vec<_> = mesh
        .face_zones
        .iter()
        .zip(&flips)
        .map(|(z, f)| (&z.name, &z.faces[..], Some(&f[..])))
        .collect();
    bytes += write_zones(dir, location, "faceZones", "faceLabels", &faces)?;
    Ok(bytes)
}

/// Writes the list file `name` into `dir`: its header `head`, the list
/// `body` puts, the footer; returns its bytes.
fn write_list_file(
    dir: &Path,
    name: &str,
    head: String,
    body: impl FnOnce(&mut File) -> Result<(), IoError>,
) -> Result<u64, IoError> {
    let mut out = File::create(&dir.join(name))?;
    out.put(head.as_bytes())?;
    body(&mut out)?;
    out.put(FOOTER.as_bytes())?;
    out.finish()
}

/// `points`; returns its bytes.
fn write_points(
    dir: &Path,
    location: &str,
    mesh: &PolyMesh,
    format: Format,
) -> Result<u64, IoError> {
    let head = header("vectorField", location, "points", format, None);
    write_list_file(dir, "points", head, |out| match format {
        Format::Binary => put_binary_list(out, &mesh.points, |p, b| {
            for x in [p.x, p.y, p.z] {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }),
        Format::Ascii => put_ascii_list(out, mesh.points.iter(), |s, p| {
            let _ = writeln!(s, "({:?} {:?} {:?})", p.x, p.y, p.z);
        }),
    })
}

/// `faces`: a faceList in ascii, a faceCompactList in binary (as OpenFOAM
/// writes them); returns its bytes.
fn write_faces(
    dir: &Path,
    location: &str,
    mesh: &PolyMesh,
    format: Format,
) -> Result<u64, IoError> {
    let class = match format {
        Format::Binary => "faceCompactList",
        Format::Ascii => "faceList",
    };
    let head = header(class, location, "faces", format, None);
    write_list_file(dir, "faces", head, |out| match format {
        Format::Binary => {
            put_binary_labels(out, &mesh.face_offsets)?;
            put_binary_labels(out, &mesh.face_verts)
        }
        Format::Ascii => {
            let faces = (0..mesh.n_faces()).map(|f| mesh.face(f));
            put_ascii_list(out, faces, |s, v| {
                let _ = write!(s, "{}(", v.len());
                for (i, x) in v.iter().enumerate() {
                    if i > 0 {
                        s.push(' ');
                    }
                    let _ = write!(s, "{x}");
                }
                s.push_str(")\n");
            })
        }
    })
}

/// A labelList file (`owner`, `neighbour`); returns its bytes.
fn write_labels(
    dir: &Path,
    location: &str,
    note: &str,
    name: &str,
    labels: &[u32],
    format: Format,
) -> Result<u64, IoError> {
    let head = header("labelList", location, name, format, Some(note));
    write_list_file(dir, name, head, |out| match format {
        Format::Binary => put_binary_labels(out, labels),
        Format::Ascii => put_ascii_list(out, labels.iter(), |s, l| {
            let _ = writeln!(s, "{l}");
        }),
    })
}

/// One zone to write: its name, its labels and (face zones) its flip map.
type ZoneEntry<'a> = (&'a String, &'a [u32], Option<&'a [u32]>);

/// Writes the zone file `object` (`cellZones` or `faceZones`, of type
/// `cellZone` or `faceZone`): each zone's name, its labels under `labels`
/// and, for face zones, its flip map. Zones are small; they are written in
/// ascii whatever the format. Returns the file's bytes.
fn write_zones(
    dir: &Path,
    location: &str,
    object: &str,
    labels: &str,
    zones: &[ZoneEntry],
) -> Result<u64, IoError> {
    let kind = object.trim_end_matches('s');
    let mut s = header("regIOobject", location, object, Format::Ascii, None);
    let _ = writeln!(s, "{}\n(", zones.len());
    for (name, ids, flip) in zones {
        let _ = writeln!(s, "{name}\n{{\n    type {kind};");
        let _ = write!(s, "{labels:<16}List<label> ");
        label_list_inline(&mut s, ids);
        if let Some(flip) = flip {
            s.push_str(";\nflipMap         List<bool> ");
            label_list_inline(&mut s, flip);
        }
        s.push_str(";\n}\n");
    }
    s.push(')');
    s.push_str(FOOTER);
    write_file(&dir.join(object), s.as_bytes())?;
    Ok(s.len() as u64)
}

fn label_list_inline(s: &mut String, labels: &[u32]) {
    let _ = write!(s, "{}\n(\n", labels.len());
    for l in labels {
        let _ = writeln!(s, "{l}");
    }
    s.push(')');
}

/// Writes `controlDict` (when `control`), `fvSchemes` and `fvSolution`
/// into `dir`, each only when `existing` (the target's folder) lacks it:
/// a user's own dictionaries are never replaced. The files are ready for
/// `potentialFoam` and `simpleFoam`: schemes for the usual steady
/// incompressible terms, solvers for `p`, `U`, `Phi` and the turbulence
/// fields, and a `potentialFlow` dictionary.
fn write_system(dir: &Path, existing: &Path, control: bool) -> Result<(), IoError> {
    let loc = if control {
        "system".to_string()
    } else {
        format!(
            "system/{}",
            dir.file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default()
        )
    };
    let absent = |name: &str| !existing.join(name).exists();
    if control && absent("controlDict") {
        let mut s = header("dictionary", &loc, "controlDict", Format::Ascii, None);
        s.push_str(
            "application     simpleFoam;\nstartFrom       startTime;\nstartTime       0;\n\
             stopAt          endTime;\nendTime         1;\ndeltaT          1;\n\
             writeControl    timeStep;\nwriteInterval   1;\npurgeWrite      0;\n\
             writeFormat     ascii;\nwritePrecision  6;\nwriteCompression off;\n\
             timeFormat      general;\ntimePrecision   6;\nrunTimeModifiable true;",
        );
        s.push_str(FOOTER);
        write_file(&dir.join("controlDict"), s.as_bytes())?;
    }
    if absent("fvSchemes") {
        let mut s = header("dictionary", &loc, "fvSchemes", Format::Ascii, None);
        s.push_str(FV_SCHEMES);
        s.push_str(FOOTER);
        write_file(&dir.join("fvSchemes"), s.as_bytes())?;
    }
    if absent("fvSolution") {
        let mut s = header("dictionary", &loc, "fvSolution", Format::Ascii, None);
        s.push_str(FV_SOLUTION);
        s.push_str(FOOTER);
        write_file(&dir.join("fvSolution"), s.as_bytes())?;
    }
    Ok(())
}

/// Steady incompressible schemes: second order where it is safe on a
/// hex-dominant mesh with tetrahedra (limited gradients and corrected
/// normal gradients for the non-orthogonal faces of the tet band).
/// Gradients are least squares, which are exact for a linear field on
/// every cell shape; Gauss linear is not on skewed cells (it takes a
/// face's value where the line between the two cell centres crosses the
/// face, not at the face's centre), and through the non-orthogonal
/// correction that error reaches the fluxes: potential flow round
/// examples/sphere.toml reaches a wall speed of 1.5018 (exact 1.5) with
/// least squares against 1.5121 with Gauss linear, and 1.5029 against
/// 1.5225 with the fill's tets merged into polyhedra (`tetra.merge`).
const FV_SCHEMES: &str = "\
ddtSchemes
{
    default         steadyState;
}

gradSchemes
{
    default         leastSquares;
    limited         cellLimited leastSquares 1;
    grad(U)         $limited;
    grad(k)         $limited;
    grad(epsilon)   $limited;
    grad(omega)     $limited;
    grad(nuTilda)   $limited;
}

divSchemes
{
    default         none;
    div(phi,U)      bounded Gauss linearUpwind grad(U);
    turbulence      bounded Gauss upwind;
    div(phi,k)      $turbulence;
    div(phi,epsilon) $turbulence;
    div(phi,omega)  $turbulence;
    div(phi,nuTilda) $turbulence;
    div(div(phi,U)) Gauss linear;
    div((nuEff*dev2(T(grad(U))))) Gauss linear;
}

laplacianSchemes
{
    default         Gauss linear limited corrected 0.5;
}

interpolationSchemes
{
    default         linear;
}

snGradSchemes
{
    default         limited corrected 0.5;
}

wallDist
{
    method          meshWave;
}";

/// Solvers for the pressure-like fields (`p`, `Phi`) and the transported
/// ones; `potentialFlow` for potentialFoam, `SIMPLE` for simpleFoam with
/// the classic under-relaxation (p 0.3, U 0.7), which stays stable on the
/// tetrahedra of the cavity band where SIMPLEC's larger steps did not.
const FV_SOLUTION: &str = "\
solvers
{
    p
    {
        solver          GAMG;
        smoother        GaussSeidel;
        tolerance       1e-7;
        relTol          0.01;
    }

    Phi
    {
        $p;
        relTol          0;
    }

    \"(U|k|epsilon|omega|nuTilda)\"
    {
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-6;
        relTol          0.1;
    }
}

potentialFlow
{
    nNonOrthogonalCorrectors 3;
}

SIMPLE
{
    nNonOrthogonalCorrectors 1;

    residualControl
    {
        p               1e-4;
        U               1e-5;
        \"(k|epsilon|omega|nuTilda)\" 1e-5;
    }
}

PIMPLE
{
    nOuterCorrectors 1;
}

relaxationFactors
{
    fields
    {
        p               0.3;
    }
    equations
    {
        U               0.7;
        \".*\"            0.7;
    }
}";

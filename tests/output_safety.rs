//! Output safety, end to end through the `hexdom` binary: a user's files in
//! the output folder survive, a folder or file that is not a case is
//! refused before meshing, a killed run leaves the earlier case intact and
//! its leftovers are cleaned, names OpenFOAM cannot read are refused, a cell
//! count the machine cannot hold stops the run at once, corrupt meshes and
//! STL files are refused with the reason. Every test builds its own folder.

use std::fs;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn hexdom() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hexdom"))
}

fn run(cmd: &mut Command) -> (i32, String) {
    let Output {
        status,
        stdout,
        stderr,
    } = cmd.output().expect("hexdom runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&stdout),
        String::from_utf8_lossy(&stderr)
    );
    (status.code().expect("exited, not killed"), text)
}

/// A small sphere in a box: a second or two to mesh. `extra` is appended.
fn sphere_case(size: f64, extra: &str) -> String {
    format!(
        r#"
[[geometry]]
shape = "sphere"
radius = 0.5
patch = "sphere"

[patches.sphere]
type = "wall"
size = {size}
layers = {{ count = 2, first_height = 0.02 }}

[domain]
min = [-1.5, -1.5, -1.5]
max = [1.5, 1.5, 1.5]
sides.xmin = {{ name = "inlet", type = "patch" }}
sides.xmax = {{ name = "outlet", type = "patch" }}
default = {{ name = "sides", type = "symmetry" }}

[sizing]
max_size = 0.5

[[regions]]
name = "fluid"
point = [-1.4, 0.0, 0.0]
{extra}
"#
    )
}

/// A bare box (no geometry): the quickest case to mesh.
fn box_case() -> String {
    r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 1.0]
default = { name = "walls", type = "wall" }

[sizing]
max_size = 0.25

[[regions]]
name = "fluid"
point = [0.5, 0.5, 0.5]
"#
    .into()
}

fn write(path: &Path, text: &str) {
    if let Some(p) = path.parent() {
        fs::create_dir_all(p).unwrap();
    }
    fs::write(path, text).unwrap();
}

/// Names in `dir` that look like hexdom's staging folders.
fn staging_dirs(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".hexdom-"))
        .collect()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn meshing_into_an_openfoam_case_keeps_the_users_files() {
    let d = tempfile::tempdir().unwrap();
    let case_file = d.path().join("case.toml");
    write(&case_file, &sphere_case(0.25, ""));
    let out = d.path().join("flow");
    let user = [
        ("0/U", "user U"),
        ("0/p", "user p"),
        ("system/controlDict", "user controlDict"),
        ("system/decomposeParDict", "user decomposeParDict"),
        ("constant/transportProperties", "user transport"),
        ("notes.txt", "user notes"),
    ];
    for (f, t) in user {
        write(&out.join(f), t);
    }
    write(&out.join("constant/polyMesh/points"), "an old mesh");
    write(&out.join("constant/polyMesh/sets/old"), "an old set");
    let (code, text) = run(hexdom()
        .arg("-q")
        .arg("mesh")
        .arg(&case_file)
        .arg("-o")
        .arg(&out));
    assert_eq!(code, 0, "{text}");
    for (f, t) in user {
        assert_eq!(fs::read_to_string(out.join(f)).unwrap(), t, "{f} changed");
    }
    // hexdom owns polyMesh whole: the old mesh and its sets are replaced.
    assert!(!out.join("constant/polyMesh/sets").exists());
    assert!(fs::read_to_string(out.join("constant/polyMesh/points"))
        .unwrap()
        .contains("vectorField"));
    for f in [
        "constant/polyMesh/faces",
        "constant/polyMesh/boundary",
        "system/fvSchemes",
        "system/fvSolution",
        "report.json",
        "report.png",
        "flow.foam",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(staging_dirs(d.path()).is_empty(), "{:?}", names(d.path()));
}

#[test]
fn a_folder_that_is_not_a_case_is_refused_before_meshing_unless_forced() {
    let d = tempfile::tempdir().unwrap();
    let case_file = d.path().join("case.toml");
    write(&case_file, &sphere_case(0.25, ""));
    let out = d.path().join("photos");
    write(&out.join("holiday.jpg"), "not a mesh");
    let t = std::time::Instant::now();
    let (code, text) = run(hexdom().arg("mesh").arg(&case_file).arg("-o").arg(&out));
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("not an OpenFOAM case"), "{text}");
    assert!(text.contains("holiday.jpg"), "{text}");
    assert!(text.contains("--force"), "{text}");
    // Refused before meshing: no stage ran.
    assert!(!text.contains("layers"), "{text}");
    assert!(t.elapsed().as_secs_f64() < 5.0);
    assert_eq!(names(&out), vec!["holiday.jpg"]);
    assert!(staging_dirs(d.path()).is_empty());

    let (code, text) = run(hexdom()
        .arg("-q")
        .arg("mesh")
        .arg(&case_file)
        .arg("-o")
        .arg(&out)
        .arg("--force"));
    assert_eq!(code, 0, "{text}");
    assert_eq!(
        fs::read_to_string(out.join("holiday.jpg")).unwrap(),
        "not a mesh"
    );
    assert!(out.join("constant/polyMesh/owner").is_file());
    assert!(out.join("photos.foam").is_file());
}

#[test]
fn meshing_into_the_current_folder_never_deletes_the_case_file() {
    let d = tempfile::tempdir().unwrap();
    let here = d.path().join("project");
    let text = sphere_case(0.25, "");
    write(&here.join("case.toml"), &text);
    write(&here.join("wing.stl.txt"), "the user's other file");
    let (code, out) = run(hexdom()
        .current_dir(&here)
        .args(["mesh", "case.toml", "-o", "."]));
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("not an OpenFOAM case"), "{out}");
    assert_eq!(names(&here), vec!["case.toml", "wing.stl.txt"]);

    let (code, out) =
        run(hexdom()
            .current_dir(&here)
            .args(["-q", "mesh", "case.toml", "-o", ".", "--force"]));
    assert_eq!(code, 0, "{out}");
    assert_eq!(fs::read_to_string(here.join("case.toml")).unwrap(), text);
    assert_eq!(
        fs::read_to_string(here.join("wing.stl.txt")).unwrap(),
        "the user's other file"
    );
    assert!(here.join("constant/polyMesh/points").is_file());
    assert!(here.join("project.foam").is_file());
    assert!(staging_dirs(d.path()).is_empty(), "{:?}", names(d.path()));
}

#[test]
fn an_existing_file_as_output_is_refused_before_meshing() {
    let d = tempfile::tempdir().unwrap();
    let case_file = d.path().join("case.toml");
    write(&case_file, &sphere_case(0.25, ""));
    let out = d.path().join("result");
    write(&out, "a file, not a folder");
    let (code, text) = run(hexdom().arg("mesh").arg(&case_file).arg("-o").arg(&out));
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("exists and is not a folder"), "{text}");
    assert!(!text.contains("layers"), "{text}");
    assert_eq!(fs::read_to_string(&out).unwrap(), "a file, not a folder");
    assert_eq!(names(d.path()), vec!["case.toml", "result"]);
}

/// Starts a run that stalls at `point` (the debugging hook), waits until it
/// says so, and kills it with SIGKILL.
fn kill_at(point: &str, case_file: &Path, out: &Path) {
    let mut child = hexdom()
        .env("HEXDOM_DEBUG_STALL", point)
        .arg("-q")
        .arg("mesh")
        .arg(case_file)
        .arg("-o")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut seen = Vec::new();
    for line in BufReader::new(stderr).lines() {
        let line = line.unwrap();
        let stalled = line.contains(&format!("stalled at `{point}`"));
        seen.push(line);
        if stalled {
            break;
        }
    }
    assert!(
        seen.last().is_some_and(|l| l.contains("stalled")),
        "the run ended before stalling: {seen:?}"
    );
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(status.code().is_none(), "killed by a signal");
}

#[test]
fn a_run_killed_while_writing_leaves_the_earlier_case_and_is_cleaned_next_time() {
    let d = tempfile::tempdir().unwrap();
    let first = d.path().join("first.toml");
    write(&first, &sphere_case(0.25, ""));
    let second = d.path().join("second.toml");
    write(
        &second,
        &sphere_case(0.2, "[output]\nformats = [\"openfoam\", \"vtu\"]\n"),
    );
    let out = d.path().join("case");
    let (code, text) = run(hexdom()
        .arg("-q")
        .arg("mesh")
        .arg(&first)
        .arg("-o")
        .arg(&out));
    assert_eq!(code, 0, "{text}");
    let before: Vec<(String, Vec<u8>)> = [
        "constant/polyMesh/points",
        "constant/polyMesh/faces",
        "constant/polyMesh/owner",
        "constant/polyMesh/boundary",
        "report.json",
        "report.png",
    ]
    .iter()
    .map(|f| (f.to_string(), fs::read(out.join(f)).unwrap()))
    .collect();

    kill_at("writing", &second, &out);
    // The earlier case is exactly as it was; the new output never got in.
    for (f, bytes) in &before {
        assert_eq!(&fs::read(out.join(f)).unwrap(), bytes, "{f} changed");
    }
    assert!(!out.join("mesh.vtu").exists());
    let stray = staging_dirs(d.path());
    assert_eq!(stray.len(), 1, "{:?}", names(d.path()));
    assert!(d
        .path()
        .join(&stray[0])
        .join("constant/polyMesh/points")
        .is_file());

    // The next run cleans the stray folder and writes the new case.
    let (code, text) = run(hexdom().arg("mesh").arg(&second).arg("-o").arg(&out));
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("interrupted run"), "{text}");
    assert!(staging_dirs(d.path()).is_empty(), "{:?}", names(d.path()));
    assert!(out.join("mesh.vtu").is_file());
    assert_ne!(
        fs::read(out.join("constant/polyMesh/points")).unwrap(),
        before[0].1
    );
}

#[test]
fn a_run_killed_while_swapping_in_is_finished_by_the_next_run() {
    let d = tempfile::tempdir().unwrap();
    let first = d.path().join("first.toml");
    write(&first, &sphere_case(0.25, ""));
    let second = d.path().join("second.toml");
    write(&second, &sphere_case(0.2, ""));
    let out = d.path().join("case");
    let (code, text) = run(hexdom()
        .arg("-q")
        .arg("mesh")
        .arg(&first)
        .arg("-o")
        .arg(&out));
    assert_eq!(code, 0, "{text}");
    write(&out.join("0/U"), "user U");

    // Killed after the first entry was swapped in: the target is a mix.
    kill_at("swap", &second, &out);
    assert_eq!(staging_dirs(d.path()).len(), 1);

    // Any next run for this target first finishes the swap (the staged
    // output was complete); a run refused later still did that.
    let bad = d.path().join("bad.toml");
    write(&bad, &sphere_case(0.2, "[octree]\nmax_cells = 10\n"));
    let (code, text) = run(hexdom().arg("mesh").arg(&bad).arg("-o").arg(&out));
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("finishing the output of an interrupted run"),
        "{text}"
    );
    assert!(staging_dirs(d.path()).is_empty(), "{:?}", names(d.path()));
    assert_eq!(fs::read_to_string(out.join("0/U")).unwrap(), "user U");
    // The finished case is the second run's whole mesh: it reads back and
    // passes hexdom's checks.
    let (code, text) = run(hexdom().arg("check").arg(&out));
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("Mesh OK"), "{text}");
    // It is the second run's mesh, as a run of it into a fresh folder writes.
    let fresh = d.path().join("fresh");
    let (code, text) = run(hexdom()
        .arg("-q")
        .arg("mesh")
        .arg(&second)
        .arg("-o")
        .arg(&fresh));
    assert_eq!(code, 0, "{text}");
    for f in ["points", "faces", "owner", "neighbour", "boundary"] {
        let f = format!("constant/polyMesh/{f}");
        assert_eq!(
            fs::read(out.join(&f)).unwrap(),
            fs::read(fresh.join(&f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn potential_foam_runs_on_the_written_case_unchanged() {
    let d = tempfile::tempdir().unwrap();
    let case_file = d.path().join("case.toml");
    write(&case_file, &sphere_case(0.2, ""));
    let out = d.path().join("sphere");
    let (code, text) = run(hexdom()
        .arg("-q")
        .arg("mesh")
        .arg(&case_file)
        .arg("-o")
        .arg(&out));
    assert_eq!(code, 0, "{text}");
    write(
        &out.join("0/U"),
        "FoamFile { version 2.0; format ascii; class volVectorField; object U; }\n\
         dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (1 0 0);\n\
         boundaryField\n{\n    inlet { type fixedValue; value uniform (1 0 0); }\n\
         outlet { type zeroGradient; }\n    sides { type symmetry; }\n\
         sphere { type noSlip; }\n}\n",
    );
    write(
        &out.join("0/p"),
        "FoamFile { version 2.0; format ascii; class volScalarField; object p; }\n\
         dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\n\
         boundaryField\n{\n    inlet { type zeroGradient; }\n\
         outlet { type fixedValue; value uniform 0; }\n    sides { type symmetry; }\n\
         sphere { type zeroGradient; }\n}\n",
    );
    let o = Command::new("potentialFoam")
        .args(["-writep", "-writePhi"])
        .current_dir(&out)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .expect("potentialFoam is installed (Debian package openfoam)");
    let log = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "potentialFoam failed:\n{log}");
    assert!(log.contains("\nEnd"), "{log}");
    // The last solve of the potential reaches the solver's tolerance.
    let last_phi = log
        .lines()
        .rfind(|l| l.contains("Solving for Phi"))
        .expect("Phi was solved");
    let final_res: f64 = last_phi
        .split("Final residual = ")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.trim().parse().ok())
        .expect("a final residual");
    assert!(final_res < 1e-6, "{last_phi}");
    let continuity: f64 = log
        .lines()
        .find_map(|l| l.strip_prefix("Continuity error = "))
        .and_then(|s| s.trim().parse().ok())
        .expect("continuity error printed");
    assert!(continuity < 1e-4, "continuity error {continuity}");
    // It wrote the potential and the pressure it derived.
    assert!(out.join("0/Phi").is_file());
    assert!(fs::read_to_string(out.join("0/p"))
        .unwrap()
        .contains("nonuniform"));
}

#[test]
fn simple_foam_runs_on_the_written_case_unchanged() {
    let d = tempfile::tempdir().unwrap();
    let case_file = d.path().join("case.toml");
    write(&case_file, &sphere_case(0.25, ""));
    let out = d.path().join("sphere");
    let (code, text) = run(hexdom()
        .arg("-q")
        .arg("mesh")
        .arg(&case_file)
        .arg("-o")
        .arg(&out));
    assert_eq!(code, 0, "{text}");
    // The physics is the user's: laminar, nu = 0.01 (Re 100 on the sphere).
    write(
        &out.join("constant/transportProperties"),
        "FoamFile { version 2.0; format ascii; class dictionary; object transportProperties; }\n\
         transportModel Newtonian;\nnu 0.01;\n",
    );
    write(
        &out.join("constant/turbulenceProperties"),
        "FoamFile { version 2.0; format ascii; class dictionary; object turbulenceProperties; }\n\
         simulationType laminar;\n",
    );
    write(
        &out.join("0/U"),
        "FoamFile { version 2.0; format ascii; class volVectorField; object U; }\n\
         dimensions [0 1 -1 0 0 0 0];\ninternalField uniform (1 0 0);\n\
         boundaryField\n{\n    inlet { type fixedValue; value uniform (1 0 0); }\n\
         outlet { type zeroGradient; }\n    sides { type symmetry; }\n\
         sphere { type noSlip; }\n}\n",
    );
    write(
        &out.join("0/p"),
        "FoamFile { version 2.0; format ascii; class volScalarField; object p; }\n\
         dimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\n\
         boundaryField\n{\n    inlet { type zeroGradient; }\n\
         outlet { type fixedValue; value uniform 0; }\n    sides { type symmetry; }\n\
         sphere { type zeroGradient; }\n}\n",
    );
    let o = Command::new("simpleFoam")
        .current_dir(&out)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .expect("simpleFoam is installed (Debian package openfoam)");
    let log = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "simpleFoam failed:\n{log}");
    assert!(
        log.contains("Solving for Ux") && log.contains("Solving for p"),
        "{log}"
    );
    assert!(log.contains("\nEnd"), "{log}");
    // The one iteration the written controlDict asks for wrote time 1.
    assert!(out.join("1/U").is_file() && out.join("1/p").is_file());
}

#[test]
fn names_openfoam_cannot_read_are_refused_with_the_key() {
    let bad_names = ["my inlet", "in;let", "in\\\"let", "{inlet}", "düse", "1st"];
    for name in bad_names {
        for (key, text) in [
            (
                "domain.sides.xmin.name",
                sphere_case(0.25, "").replace("name = \"inlet\"", &format!("name = \"{name}\"")),
            ),
            (
                "geometry[0].patch",
                sphere_case(0.25, "")
                    .replace("patch = \"sphere\"", &format!("patch = \"{name}\""))
                    .replace("[patches.sphere]", &format!("[patches.\"{name}\"]")),
            ),
            (
                "domain.default.name",
                box_case().replace("name = \"walls\"", &format!("name = \"{name}\"")),
            ),
        ] {
            let d = tempfile::tempdir().unwrap();
            let case_file = d.path().join("case.toml");
            write(&case_file, &text);
            let out = d.path().join("out");
            let (code, msg) = run(hexdom().arg("mesh").arg(&case_file).arg("-o").arg(&out));
            assert_eq!(code, 1, "{name}: {msg}");
            assert!(msg.contains(key), "{name}: {msg}");
            assert!(msg.contains("letters, digits and _"), "{name}: {msg}");
            assert!(!out.exists(), "{name}: output written");
        }
    }
}

#[test]
fn cell_counts_the_machine_cannot_hold_stop_the_run_at_once() {
    let cases = [
        // max_size below the wall size: every cell is tiny.
        (
            sphere_case(0.25, "").replace("max_size = 0.5", "max_size = 0.0005"),
            "octree of region `fluid` would have about 2.16e11 cells, over the limit of 10000000 (from octree.max_cells (or --max-cells)); 100% of them come from sizing.max_size = 0.0005",
            vec!["--max-cells", "10000000"],
        ),
        // A refinement box asking for about 6e13 cells.
        (
            sphere_case(
                0.25,
                "[[refinement]]\nshape = \"box\"\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]\nsize = 0.00005\n",
            ),
            "of them come from refinement[0] (size 0.00005 over its box",
            vec![],
        ),
        // A built-in shape at a triangle size of 1e-5: about 1e10 triangles.
        (
            sphere_case(0.25, "").replace("size = 0.25", "size = 0.00001"),
            "geometry[0]: the Sphere (area 3.1416) at triangle size 0.00001 would have about",
            vec![],
        ),
        // Remeshing a patch at a size of 1e-5: about 7e10 triangles.
        (
            sphere_case(0.00001, "")
                .replacen("patch = \"sphere\"\n", "patch = \"sphere\"\nsize = 0.25\n", 1)
                .replace("type = \"wall\"\n", "type = \"wall\"\nremesh = true\n"),
            "remeshing would make about 7.02e10 triangles",
            vec![],
        ),
        // A sane case over a limit given on the command line.
        (
            sphere_case(0.25, ""),
            "over the limit of 100 (from octree.max_cells (or --max-cells))",
            vec!["--max-cells", "100"],
        ),
    ];
    for (text, driver, args) in cases {
        let d = tempfile::tempdir().unwrap();
        let case_file = d.path().join("case.toml");
        write(&case_file, &text);
        let out = d.path().join("out");
        let t = std::time::Instant::now();
        let (code, msg) = run(hexdom()
            .arg("mesh")
            .arg(&case_file)
            .arg("-o")
            .arg(&out)
            .args(&args));
        assert_eq!(code, 1, "{driver}: {msg}");
        assert!(msg.contains("over the limit"), "{msg}");
        assert!(msg.contains(driver), "{msg}");
        assert!(t.elapsed().as_secs_f64() < 20.0, "not at once: {msg}");
        assert!(!out.exists());
        assert_eq!(names(d.path()), vec!["case.toml"]);
    }
}

/// Meshes the bare box into `dir/case` and returns the case folder.
fn box_mesh(dir: &Path) -> PathBuf {
    let case_file = dir.join("box.toml");
    write(&case_file, &box_case());
    let out = dir.join("case");
    let (code, text) = run(hexdom()
        .arg("-q")
        .arg("mesh")
        .arg(&case_file)
        .arg("-o")
        .arg(&out));
    assert_eq!(code, 0, "{text}");
    out
}

#[test]
fn check_refuses_a_boundary_claiming_more_faces_than_there_are() {
    let d = tempfile::tempdir().unwrap();
    let case = box_mesh(d.path());
    let (code, text) = run(hexdom().arg("check").arg(&case));
    assert_eq!(code, 0, "{text}");
    let path = case.join("constant/polyMesh/boundary");
    let b = fs::read_to_string(&path).unwrap();
    let n: usize = b
        .split("nFaces")
        .nth(1)
        .and_then(|s| s.trim().split(';').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap();
    let bad = b.replacen(
        &format!("nFaces          {n};"),
        &format!("nFaces          {};", n + 1000),
        1,
    );
    assert_ne!(bad, b);
    fs::write(&path, &bad).unwrap();
    let (code, text) = run(hexdom().arg("check").arg(&case));
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("patch walls"), "{text}");
    assert!(text.contains("runs past"), "{text}");
    assert!(!text.contains("Mesh OK"), "{text}");
    assert_eq!(
        fs::read_to_string(&path).unwrap(),
        bad,
        "check changed the file"
    );
}

#[test]
fn check_refuses_huge_counts_and_labels_without_allocating_them() {
    let d = tempfile::tempdir().unwrap();
    let case = box_mesh(d.path());
    let mesh = case.join("constant/polyMesh");
    let faces = fs::read_to_string(mesh.join("faces")).unwrap();
    let owner = fs::read_to_string(mesh.join("owner")).unwrap();
    let count_line = |text: &str| -> String {
        // The list's count is the first line that is a bare number after the header.
        let body = text.split("* //").nth(1).unwrap();
        body.lines()
            .find(|l| l.trim().parse::<u64>().is_ok())
            .unwrap()
            .to_string()
    };
    let n_faces = count_line(&faces);
    let first_owner = owner
        .split("* //")
        .nth(1)
        .unwrap()
        .lines()
        .skip_while(|l| l.trim() != "(")
        .nth(1)
        .unwrap()
        .to_string();
    let edits: Vec<(&str, String, String, &str)> = vec![
        (
            "faces",
            faces.clone(),
            faces.replacen(&format!("\n{n_faces}\n"), "\n4000000000\n", 1),
            "cannot fit",
        ),
        (
            "owner",
            owner.clone(),
            owner.replacen(&format!("(\n{first_owner}\n"), "(\n4000000000\n", 1),
            "out of range",
        ),
        (
            "owner",
            owner.clone(),
            {
                let n = count_line(&owner);
                let head = owner.split(&format!("\n{n}\n(")).next().unwrap();
                format!("{head}\n4000000000{{0}}\n")
            },
            "at most",
        ),
    ];
    for (file, good, bad, msg) in edits {
        assert_ne!(good, bad, "{file}: edit did not apply");
        fs::write(mesh.join(file), &bad).unwrap();
        let t = std::time::Instant::now();
        for sub in [vec!["check"], vec!["slice", "--plane", "z=0.5"]] {
            let mut cmd = hexdom();
            cmd.args(&sub).arg(&case);
            if sub[0] == "slice" {
                cmd.arg("-o").arg(d.path().join("cut.png"));
            }
            let (code, text) = run(&mut cmd);
            assert_eq!(code, 1, "{file}: {text}");
            assert!(text.contains(msg), "{file}: {text}");
            assert!(text.contains(file), "{file}: {text}");
        }
        assert!(t.elapsed().as_secs_f64() < 10.0);
        assert!(!d.path().join("cut.png").exists());
        fs::write(mesh.join(file), &good).unwrap();
    }
    let (code, text) = run(hexdom().arg("check").arg(&case));
    assert_eq!(code, 0, "restored: {text}");
}

/// A binary STL of the unit tetrahedron's four triangles, with `declared`
/// in the header's count.
fn tetra_stl(declared: u32) -> Vec<u8> {
    let p = [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let tris = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut d = vec![0u8; 80];
    d.extend_from_slice(&declared.to_le_bytes());
    for t in tris {
        d.extend_from_slice(&[0u8; 12]);
        for v in t {
            for x in p[v] {
                d.extend_from_slice(&x.to_le_bytes());
            }
        }
        d.extend_from_slice(&[0u8; 2]);
    }
    d
}

#[test]
fn a_binary_stl_with_more_data_than_its_count_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let good = d.path().join("good.stl");
    fs::write(&good, tetra_stl(4)).unwrap();
    let (code, text) = run(hexdom().arg("info").arg(&good));
    assert_eq!(code, 0, "{text}");

    let bad = d.path().join("bad.stl");
    fs::write(&bad, tetra_stl(3)).unwrap();
    let (code, text) = run(hexdom().arg("info").arg(&bad));
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("bad.stl"), "{text}");
    assert!(text.contains("declares 3 triangles"), "{text}");
    assert!(text.contains("1 more whole triangles"), "{text}");

    let case_file = d.path().join("case.toml");
    write(
        &case_file,
        "[[geometry]]\nfile = \"bad.stl\"\n\n[[regions]]\nname = \"inside\"\npoint = [0.1, 0.1, 0.1]\n",
    );
    let out = d.path().join("out");
    let (code, text) = run(hexdom().arg("mesh").arg(&case_file).arg("-o").arg(&out));
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("more data than its header"), "{text}");
    assert!(!out.exists());

    // A few bytes of padding (less than a triangle) are still read.
    let mut padded = tetra_stl(4);
    padded.extend_from_slice(&[0u8; 10]);
    let pad = d.path().join("padded.stl");
    fs::write(&pad, padded).unwrap();
    let (code, text) = run(hexdom().arg("info").arg(&pad));
    assert_eq!(code, 0, "{text}");
}

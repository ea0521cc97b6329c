//! The `hexdom` command line: argument parsing, logging set-up, and the
//! dispatch of each subcommand to the library.

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Prints a line of the command's output on stdout. A reader that went
/// away (`hexdom mesh case.toml | head`) ends the command quietly: the
/// files are written by then, and a broken pipe is not a meshing error.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::cli::write_out(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// [`say!`] without the newline.
macro_rules! say_raw {
    ($($arg:tt)*) => {
        $crate::cli::write_out(format_args!($($arg)*))
    };
}

/// Writes to stdout; on a broken pipe, exits with status 0 at once.
pub fn write_out(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

/// hexdom — hex-dominant meshes for CFD: boundary-layer prisms, octree
/// hexahedra, and frontal tetrahedra in between, written for OpenFOAM.
#[derive(Parser, Debug)]
#[command(name = "hexdom", version, about, long_about = None)]
pub struct Cli {
    /// More log output (-v: debug, -vv: trace).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Only errors and the final report.
    #[arg(short, long, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Mesh a case file and write the OpenFOAM case.
    Mesh {
        /// The case file (TOML); see docs/config.md.
        case: PathBuf,
        /// Output directory (overrides the case's `output.directory`). An
        /// existing OpenFOAM case keeps everything but hexdom's own files.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Write into an existing folder that is neither empty nor an
        /// OpenFOAM case (its other files are still left as they are).
        #[arg(long)]
        force: bool,
        /// The most cells a region's octree may come to (overrides
        /// `octree.max_cells`; default from the machine's memory).
        #[arg(long, value_name = "N")]
        max_cells: Option<u64>,
    },
    /// Check an OpenFOAM case's mesh and print a checkMesh-style report;
    /// exits with 1 when a hard check fails.
    Check {
        /// The case directory (holding constant/polyMesh).
        case: PathBuf,
    },
    /// Describe a surface file: patches, shells, holes, volumes.
    Info {
        /// A surface file (STL ascii/binary, OBJ; optionally .gz).
        file: PathBuf,
    },
    /// Draw the mesh of a case cut by a plane, cells coloured by shape, as PNG.
    Slice {
        /// The case directory (holding constant/polyMesh).
        case: PathBuf,
        /// The cutting plane: `x=VALUE`, `y=VALUE` or `z=VALUE`.
        #[arg(long, default_value = "z=0")]
        plane: String,
        /// The picture to write.
        #[arg(short, long, default_value = "slice.png")]
        output: PathBuf,
        /// Picture width in pixels.
        #[arg(long, default_value_t = 1600)]
        width: u32,
        /// Frame the walls the plane cuts instead of the whole domain.
        #[arg(long)]
        walls: bool,
    },
    /// Write a shipped example case file to the current folder.
    Example {
        /// Name of the example; omit to list them.
        name: Option<String>,
        /// Folder to write into.
        #[arg(short, long, default_value = ".")]
        dir: PathBuf,
    },
}

/// The example case files shipped inside the binary.
pub const EXAMPLES: &[(&str, &str, &str)] = &[
    (
        "sphere",
        "external flow past a sphere in a channel box, 8 layers",
        include_str!("../examples/sphere.toml"),
    ),
    (
        "sphere_in_ellipsoid",
        "two regions: a sphere inside an ellipsoid (the HexDom paper's Fig. 1)",
        include_str!("../examples/sphere_in_ellipsoid.toml"),
    ),
    (
        "cube_in_box",
        "conjugate heat transfer: a solid cube in a fluid box, layers fanned round its edges",
        include_str!("../examples/cube_in_box.toml"),
    ),
    (
        "suboff",
        "the DARPA SUBOFF bare hull in a box, 10 layers",
        include_str!("../examples/suboff.toml"),
    ),
    (
        "suboff_half",
        "half the SUBOFF hull, cut at its centre plane by a symmetry plane",
        include_str!("../examples/suboff_half.toml"),
    ),
    (
        "building",
        "a CAD-style skyscraper in a wind box, remeshed, 5 layers",
        include_str!("../examples/building.toml"),
    ),
];

/// Sets up logging to stderr: colour only on a terminal.
fn init_logging(verbose: u8, quiet: bool) {
    let level = if quiet {
        "error"
    } else {
        match verbose {
            0 => "info",
            1 => "debug",
            _ => "trace",
        }
    };
    let filter = tracing_subscriber::EnvFilter::try_from_env("HEXDOM_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(format!("hexdom={level}")));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .without_time()
        .try_init();
}

/// Parses the command line and runs it; returns the process exit code.
pub fn run() -> anyhow::Result<i32> {
    let cli = Cli::parse();
    init_logging(cli.verbose, cli.quiet);
    match cli.command {
        Command::Mesh {
            case,
            output,
            force,
            max_cells,
        } => {
            let mut loaded = crate::config::LoadedCase::load(&case)?;
            if let Some(m) = max_cells {
                if m == 0 {
                    anyhow::bail!("--max-cells must be at least 1");
                }
                loaded.case.octree.max_cells = Some(m);
            }
            let opts = crate::pipeline::RunOptions {
                output_dir: output,
                quiet: cli.quiet,
                force,
            };
            let summary = crate::pipeline::run(&loaded, &opts)?;
            say!("{}", summary.report);
            Ok(0)
        }
        Command::Check { case } => {
            let mesh = crate::io::openfoam_read::read_polymesh(&case)
                .with_context(|| format!("reading the mesh of case {}", case.display()))?;
            let report = crate::mesh::quality::QualityReport::new(&mesh);
            say!("{report}");
            say_raw!(
                "{}",
                crate::mesh::hotspots::hotspots(&mesh, &report.metrics, 8)
            );
            Ok(if report.failed_hard_checks().is_empty() {
                0
            } else {
                1
            })
        }
        Command::Info { file } => {
            let text = crate::surface::info::info_report(&file)?;
            say!("{text}");
            Ok(0)
        }
        Command::Slice {
            case,
            plane,
            output,
            width,
            walls,
        } => {
            let mesh = crate::io::openfoam_read::read_polymesh(&case)
                .with_context(|| format!("reading the mesh of case {}", case.display()))?;
            let plane: crate::report::Plane = plane.parse()?;
            let window = if walls {
                crate::report::slice::wall_window(&mesh, plane, 0.6)
            } else {
                None
            };
            let stats = crate::report::render_slice(&mesh, plane, window, width, &output)?;
            say!(
                "wrote {}: {} cells cut ({} hex, {} prism, {} tet, {} pyramid, {} polyhedra drawn)",
                output.display(),
                stats.cells_cut,
                stats.hex,
                stats.prism,
                stats.tet,
                stats.pyramid,
                stats.polyhedron
            );
            Ok(0)
        }
        Command::Example { name, dir } => example(name.as_deref(), &dir),
    }
}

fn example(name: Option<&str>, dir: &Path) -> anyhow::Result<i32> {
    let Some(name) = name else {
        say!("Examples (write one with `hexdom example NAME`):");
        for (n, what, _) in EXAMPLES {
            say!("  {n:<22} {what}");
        }
        return Ok(0);
    };
    let Some((_, _, text)) = EXAMPLES.iter().find(|(n, _, _)| *n == name) else {
        let names: Vec<&str> = EXAMPLES.iter().map(|e| e.0).collect();
        anyhow::bail!("no example named `{name}`; there are: {}", names.join(", "));
    };
    let path = dir.join(format!("{name}.toml"));
    if path.exists() {
        anyhow::bail!(
            "{} exists already; remove it or pick another --dir",
            path.display()
        );
    }
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    say!(
        "wrote {}; mesh it with: hexdom mesh {}",
        path.display(),
        path.display()
    );
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn every_example_parses_and_validates() {
        for (name, _, text) in EXAMPLES {
            let path = PathBuf::from(format!("examples/{name}.toml"));
            crate::config::LoadedCase::from_str(text, &path)
                .unwrap_or_else(|e| panic!("example {name}: {e}"));
        }
    }
}

//! The `hexdom` command line.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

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
    /// Mesh a case file.
    Mesh {
        /// The case file (TOML).
        case: PathBuf,
        /// Output directory (overrides the case's `output.directory`).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Check an OpenFOAM case's mesh and print a quality report.
    Check {
        /// The case directory (holding constant/polyMesh).
        case: PathBuf,
    },
    /// Describe a surface file: patches, shells, holes, volumes.
    Info {
        /// A surface file (STL, OBJ, optionally .gz).
        file: PathBuf,
    },
    /// Write a shipped example case file to the current folder.
    Example {
        /// Name of the example; omit to list them.
        name: Option<String>,
    },
}

/// Parses the command line and runs it; returns the process exit code.
pub fn run() -> anyhow::Result<i32> {
    let cli = Cli::parse();
    match cli.command {
        _ => anyhow::bail!("not implemented yet"),
    }
}

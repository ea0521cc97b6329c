//! hexdom: a hex-dominant mesh generator for CFD.
//!
//! Boundary-layer prisms grown from the wall, the interior filled with the
//! leaves of a non-conformal octree kept as hexahedra, and the slim cavity
//! between them filled with frontal tetrahedra; written as an OpenFOAM
//! polyMesh. See `Architecture.md` for how the modules fit together.

pub mod cavity;
pub mod cli;
pub mod config;
pub mod geom;
pub mod io;
pub mod layers;
pub mod mesh;
pub mod octree;
pub mod pipeline;
pub mod report;
pub mod sizing;
pub mod summary;
pub mod surface;
pub mod tetra;

/// An error and its causes on one line, `a: b: c`, each reason said once:
/// a cause whose text its parent's message already ends with (an error
/// that prints its source, wrapped again by the chain) is not repeated.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut out = String::new();
    let mut last = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !last.is_empty() && last.ends_with(&text) {
            last = text;
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
        last = text;
    }
    out
}

#[cfg(test)]
mod tests {
    #[derive(Debug, thiserror::Error)]
    #[error("outer: {source}")]
    struct Outer {
        source: std::io::Error,
    }

    #[test]
    fn error_text_says_each_reason_once() {
        let io = std::io::Error::other("disk on fire");
        let e = anyhow::Error::new(Outer { source: io }).context("reading case.toml");
        assert_eq!(
            super::error_text(&e),
            "reading case.toml: outer: disk on fire"
        );
        let plain = anyhow::anyhow!("inner").context("middle").context("top");
        assert_eq!(super::error_text(&plain), "top: middle: inner");
    }
}

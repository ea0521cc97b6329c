//! The output folder: what hexdom owns in it, the checks made before
//! meshing, and the swap of a finished output into place.
//!
//! hexdom owns only these entries of a case folder: `constant/polyMesh`,
//! `constant/<region>/polyMesh`, `constant/regionProperties`, the `system/`
//! dictionaries it writes (only where absent), `mesh.vtu`, `report.json`,
//! `report.png` and `<case>.foam` (only where absent). Everything else in
//! the folder (a user's `0/`, `system/`, `constant/transportProperties`,
//! the case file itself) is left as it was.
//!
//! Everything a run writes goes first to a staging folder beside the
//! target, `.<case>.hexdom-tmp-<pid>`, holding a marker file that names it
//! as hexdom's and says which phase it is in. Only once the staging folder
//! is complete are its entries renamed into the target one by one (the old
//! entry moved aside into the staging folder first, so a rename never
//! lands on an existing path). A run killed while writing leaves the
//! target untouched; the next run for the same target removes the stray
//! staging folder, or, when the kill came during the renames, finishes
//! them (the staged output was complete).

use super::IoError;
use std::fs;
use std::path::{Path, PathBuf};

/// Name of the marker file inside a staging folder.
const MARKER: &str = ".hexdom-staging";
/// First line of the marker file.
const MARKER_TAG: &str = "hexdom staging folder";
/// Inside a staging folder being swapped in: the target's old entries.
const OLD: &str = ".hexdom-old";
/// Top-level names of a folder that only hexdom wrote into.
const OWN_TOP: &[&str] = &[
    "constant",
    "system",
    "mesh.vtu",
    "report.json",
    "report.png",
];

/// A checked output folder: absolute path, not yet written.
#[derive(Clone, Debug)]
pub struct OutputTarget {
    dir: PathBuf,
    parent: PathBuf,
    name: String,
}

impl OutputTarget {
    /// Checks `dir` as an output folder before any meshing: an existing
    /// non-folder is refused; an existing folder that is neither empty, nor
    /// an OpenFOAM case (`system/controlDict` or `constant/`), nor only
    /// hexdom's own files, is refused unless `force`. Removes (or finishes)
    /// staging folders that earlier, killed runs left for this target.
    pub fn prepare(dir: &Path, force: bool) -> Result<OutputTarget, IoError> {
        let t = OutputTarget::resolve(dir)?;
        t.clean_strays()?;
        match fs::symlink_metadata(&t.dir) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(IoError::io(&t.dir, e)),
            Ok(_) if !t.dir.is_dir() => {
                return Err(IoError::Invalid(format!(
                    "output {} exists and is not a folder; pick another output folder (-o DIR or output.directory)",
                    t.dir.display()
                )))
            }
            Ok(_) => {
                if !force {
                    t.check_existing()?;
                }
            }
        }
        Ok(t)
    }

    /// The absolute target path, with `.` and `..` resolved, so that `-o .`
    /// has a name (the parent must exist or be creatable).
    fn resolve(dir: &Path) -> Result<OutputTarget, IoError> {
        let cwd = std::env::current_dir().map_err(|e| IoError::io(Path::new("."), e))?;
        let abs = cwd.join(dir);
        let mut clean = PathBuf::new();
        for c in abs.components() {
            match c {
                std::path::Component::CurDir => {}
                std::path::Component::ParentDir => {
                    clean.pop();
                }
                other => clean.push(other),
            }
        }
        let name = clean
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| {
                IoError::Invalid(format!(
                    "output folder {} has no name (the root folder cannot be a case)",
                    dir.display()
                ))
            })?;
        let parent = clean
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("/"));
        Ok(OutputTarget {
            dir: clean,
            parent,
            name,
        })
    }

    /// The target folder (absolute).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The case name: the target folder's name (`<name>.foam`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Refuses a folder with files of someone else's that is not a case.
    fn check_existing(&self) -> Result<(), IoError> {
        if self.dir.join("system/controlDict").is_file() || self.dir.join("constant").is_dir() {
            return Ok(());
        }
        let foam = format!("{}.foam", self.name);
        let mut foreign: Vec<String> = Vec::new();
        for e in fs::read_dir(&self.dir).map_err(|e| IoError::io(&self.dir, e))? {
            let e = e.map_err(|e| IoError::io(&self.dir, e))?;
            let n = e.file_name().to_string_lossy().into_owned();
            if !OWN_TOP.contains(&n.as_str()) && n != foam {
                foreign.push(n);
            }
        }
        if foreign.is_empty() {
            return Ok(());
        }
        foreign.sort();
        let shown = if foreign.len() > 3 {
            format!("{} and {} more", foreign[..3].join(", "), foreign.len() - 3)
        } else {
            foreign.join(", ")
        };
        Err(IoError::Invalid(format!(
            "output folder {} is not empty and is not an OpenFOAM case (no system/controlDict, no constant/): it holds {shown}. \
             Pick a new or empty folder, or pass --force to write into it anyway \
             (only constant/polyMesh, missing system/ files, mesh.vtu, report.json, report.png and {foam} are written; nothing else is touched)",
            self.dir.display()
        )))
    }

    fn staging_prefix(&self) -> String {
        format!(".{}.hexdom-tmp-", self.name)
    }

    /// Staging folders of this target left by runs that are no longer
    /// running: removed when they were still being written, finished when
    /// they were being swapped in.
    fn clean_strays(&self) -> Result<(), IoError> {
        let Ok(entries) = fs::read_dir(&self.parent) else {
            return Ok(());
        };
        let prefix = self.staging_prefix();
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            let Some(pid) = n.strip_prefix(&prefix).and_then(|p| p.parse::<u32>().ok()) else {
                continue;
            };
            let path = e.path();
            let Some(phase) = read_marker(&path, &self.name) else {
                continue; // not marked as hexdom's: never touched
            };
            if pid == std::process::id() || process_is_running(pid) {
                continue;
            }
            if phase == Phase::Swap {
                tracing::warn!(
                    "finishing the output of an interrupted run ({}), which was complete",
                    path.display()
                );
                swap_in(&path, &self.dir)?;
            } else {
                tracing::info!(
                    "removing the temporary folder of an interrupted run: {}",
                    path.display()
                );
            }
            fs::remove_dir_all(&path).map_err(|e| IoError::io(&path, e))?;
        }
        Ok(())
    }

    /// Starts writing: a fresh, marked staging folder beside the target.
    pub fn stage(&self) -> Result<Staging, IoError> {
        fs::create_dir_all(&self.parent).map_err(|e| IoError::io(&self.parent, e))?;
        let root = self
            .parent
            .join(format!("{}{}", self.staging_prefix(), std::process::id()));
        if fs::symlink_metadata(&root).is_ok() {
            // Our own pid's name: a folder of an earlier process with the
            // same pid. Removed only when its marker says it is hexdom's.
            if read_marker(&root, &self.name).is_none() {
                return Err(IoError::Invalid(format!(
                    "{} is in the way of hexdom's temporary folder and is not one of hexdom's; move it away",
                    root.display()
                )));
            }
            fs::remove_dir_all(&root).map_err(|e| IoError::io(&root, e))?;
        }
        fs::create_dir(&root).map_err(|e| IoError::io(&root, e))?;
        write_marker(&root, &self.name, Phase::Writing)?;
        Ok(Staging {
            target: self.clone(),
            root,
            done: false,
            swapping: false,
        })
    }
}

/// A staging folder being filled; removed when dropped uncommitted, unless
/// its swap into the target had begun: then it holds the target's old
/// entries and the rest of the new ones, and is left, marked, for the next
/// run to finish.
#[derive(Debug)]
pub struct Staging {
    target: OutputTarget,
    root: PathBuf,
    done: bool,
    swapping: bool,
}

impl Staging {
    /// Where the writers put the output.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The folder the output will replace entries of.
    pub fn target(&self) -> &OutputTarget {
        &self.target
    }

    /// Moves the staged output into the target: the whole folder when the
    /// target does not exist, else each staged file and `polyMesh` folder
    /// in turn, the target's old entry first moved aside.
    pub fn commit(mut self) -> Result<(), IoError> {
        let dir = self.target.dir.clone();
        if fs::symlink_metadata(&dir).is_err() {
            fs::remove_file(self.root.join(MARKER)).map_err(|e| IoError::io(&self.root, e))?;
            fs::rename(&self.root, &dir).map_err(|e| IoError::io(&dir, e))?;
            self.done = true;
            return Ok(());
        }
        // Refuse before the first rename where an entry cannot go (a file
        // where the staged output needs a folder).
        for rel in staged_entries(&self.root)? {
            let mut p = dir.clone();
            for c in rel.parent().into_iter().flat_map(Path::components) {
                p.push(c);
                if fs::symlink_metadata(&p).is_ok_and(|m| !m.is_dir()) {
                    return Err(IoError::Invalid(format!(
                        "{} is not a folder, so {} cannot be written; move it away",
                        p.display(),
                        dir.join(&rel).display()
                    )));
                }
            }
        }
        write_marker(&self.root, &self.target.name, Phase::Swap)?;
        self.swapping = true;
        swap_in(&self.root, &dir)?;
        fs::remove_dir_all(&self.root).map_err(|e| IoError::io(&self.root, e))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if self.done {
            return;
        }
        if self.swapping {
            // Removing it now would lose the target's old entries moved
            // into it; the next run finishes the swap (`clean_strays`).
            tracing::warn!(
                "the output was only partly moved into {}; the rest is kept in {}, and the next run into the same folder finishes it",
                self.target.dir.display(),
                self.root.display()
            );
        } else {
            let _ = fs::remove_dir_all(&self.root);
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Writing,
    Swap,
}

fn write_marker(root: &Path, name: &str, phase: Phase) -> Result<(), IoError> {
    let text = format!(
        "{MARKER_TAG}\ntarget {name}\nphase {}\n",
        match phase {
            Phase::Writing => "writing",
            Phase::Swap => "swap",
        }
    );
    // Written beside and renamed over, so the marker is never half there.
    let tmp = root.join(format!("{MARKER}.new"));
    fs::write(&tmp, text).map_err(|e| IoError::io(&tmp, e))?;
    fs::File::open(&tmp)
        .and_then(|f| f.sync_all())
        .map_err(|e| IoError::io(&tmp, e))?;
    let path = root.join(MARKER);
    fs::rename(&tmp, &path).map_err(|e| IoError::io(&path, e))
}

/// The phase of a staging folder of target `name`, or `None` when `dir`
/// is not marked as one.
fn read_marker(dir: &Path, name: &str) -> Option<Phase> {
    let text = fs::read_to_string(dir.join(MARKER)).ok()?;
    let mut lines = text.lines();
    if lines.next()? != MARKER_TAG || lines.next()? != format!("target {name}") {
        return None;
    }
    match lines.next()? {
        "phase writing" => Some(Phase::Writing),
        "phase swap" => Some(Phase::Swap),
        _ => None,
    }
}

/// Whether `pid` is a running hexdom (so its staging folder is in use).
fn process_is_running(pid: u32) -> bool {
    fs::read_to_string(format!("/proc/{pid}/comm")).is_ok_and(|c| c.trim().starts_with("hexdom"))
}

/// The entries a staging folder replaces in the target, relative to it:
/// every file, except that a `polyMesh` folder is one entry (hexdom owns
/// it whole); the marker and the old entries are not staged output.
fn staged_entries(root: &Path) -> Result<Vec<PathBuf>, IoError> {
    fn walk(root: &Path, rel: &Path, out: &mut Vec<PathBuf>) -> Result<(), IoError> {
        let dir = root.join(rel);
        let mut names: Vec<_> = fs::read_dir(&dir)
            .map_err(|e| IoError::io(&dir, e))?
            .map(|e| e.map(|e| e.file_name()))
            .collect::<Result<_, _>>()
            .map_err(|e| IoError::io(&dir, e))?;
        names.sort();
        for n in names {
            if rel.as_os_str().is_empty()
                && (n == MARKER || n == OLD || n.to_string_lossy().starts_with(MARKER))
            {
                continue;
            }
            let r = rel.join(&n);
            let p = root.join(&r);
            if p.is_dir() && n != "polyMesh" {
                walk(root, &r, out)?;
            } else {
                out.push(r);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(root, Path::new(""), &mut out)?;
    Ok(out)
}

/// Renames every staged entry of `root` into `dir`, moving the entry it
/// replaces into `root/.hexdom-old` first. Entries already moved are gone
/// from `root`, so running it again after an interruption finishes it.
fn swap_in(root: &Path, dir: &Path) -> Result<(), IoError> {
    let old_root = root.join(OLD);
    for rel in staged_entries(root)? {
        let new = root.join(&rel);
        let dst = dir.join(&rel);
        if fs::symlink_metadata(&dst).is_ok() {
            let old = old_root.join(&rel);
            if let Some(p) = old.parent() {
                fs::create_dir_all(p).map_err(|e| IoError::io(p, e))?;
            }
            fs::rename(&dst, &old).map_err(|e| IoError::io(&dst, e))?;
        }
        if let Some(p) = dst.parent() {
            fs::create_dir_all(p).map_err(|e| IoError::io(p, e))?;
        }
        fs::rename(&new, &dst).map_err(|e| IoError::io(&dst, e))?;
        debug_stall("swap");
    }
    Ok(())
}

/// A debugging hook for testing interrupted runs: with the environment
/// variable `HEXDOM_DEBUG_STALL` set to `point`, the run prints that it
/// stalled there and waits to be killed.
pub fn debug_stall(point: &str) {
    if std::env::var("HEXDOM_DEBUG_STALL").is_ok_and(|v| v == point) {
        eprintln!("hexdom: stalled at `{point}` (HEXDOM_DEBUG_STALL)");
        loop {
            std::thread::sleep(std::time::Duration::from_secs(1));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_staging_folder_dropped_during_its_swap_is_kept_for_the_next_run() {
        let dir = tempfile::tempdir().unwrap();
        let target = OutputTarget::resolve(&dir.path().join("case")).unwrap();
        let fresh = target.stage().unwrap();
        let root = fresh.root().to_path_buf();
        drop(fresh);
        assert!(!root.exists(), "an unswapped staging folder is removed");
        let mut swapping = target.stage().unwrap();
        let root = swapping.root().to_path_buf();
        write_marker(&root, &target.name, Phase::Swap).unwrap();
        swapping.swapping = true;
        drop(swapping);
        assert!(root.exists(), "a staging folder mid-swap must be kept");
        assert_eq!(read_marker(&root, &target.name), Some(Phase::Swap));
    }

    #[test]
    fn resolve_names_the_current_folder() {
        let t = OutputTarget::resolve(Path::new(".")).unwrap();
        let cwd = std::env::current_dir().unwrap();
        assert_eq!(t.dir, cwd);
        assert_eq!(t.name, cwd.file_name().unwrap().to_string_lossy());
        let t = OutputTarget::resolve(Path::new("a/../b/./c")).unwrap();
        assert_eq!(t.dir, cwd.join("b/c"));
    }

    #[test]
    fn an_unmarked_folder_in_the_staging_place_is_never_removed() {
        let d = tempfile::tempdir().unwrap();
        let case = d.path().join("case");
        let t = OutputTarget::prepare(&case, false).unwrap();
        let squatter = d
            .path()
            .join(format!(".case.hexdom-tmp-{}", std::process::id()));
        fs::create_dir_all(&squatter).unwrap();
        fs::write(squatter.join("notes.txt"), "mine").unwrap();
        let err = t.stage().unwrap_err().to_string();
        assert!(err.contains("not one of hexdom's"), "{err}");
        assert_eq!(
            fs::read_to_string(squatter.join("notes.txt")).unwrap(),
            "mine"
        );
        // A marked one of ours is replaced by a fresh staging folder.
        fs::remove_file(squatter.join("notes.txt")).unwrap();
        write_marker(&squatter, "case", Phase::Writing).unwrap();
        let s = t.stage().unwrap();
        assert_eq!(s.root(), squatter.as_path());
        assert!(!squatter.join("notes.txt").exists());
    }

    #[test]
    fn swap_keeps_foreign_files_and_replaces_owned_ones() {
        let d = tempfile::tempdir().unwrap();
        let case = d.path().join("case");
        fs::create_dir_all(case.join("constant/polyMesh")).unwrap();
        fs::write(case.join("constant/polyMesh/stale"), "old").unwrap();
        fs::write(case.join("constant/transportProperties"), "mine").unwrap();
        fs::create_dir_all(case.join("0")).unwrap();
        fs::write(case.join("0/U"), "u").unwrap();
        let t = OutputTarget::prepare(&case, false).unwrap();
        let s = t.stage().unwrap();
        fs::create_dir_all(s.root().join("constant/polyMesh")).unwrap();
        fs::write(s.root().join("constant/polyMesh/points"), "new").unwrap();
        fs::write(s.root().join("report.json"), "{}").unwrap();
        let root = s.root().to_path_buf();
        s.commit().unwrap();
        assert!(!root.exists());
        assert!(!case.join("constant/polyMesh/stale").exists());
        assert_eq!(
            fs::read_to_string(case.join("constant/polyMesh/points")).unwrap(),
            "new"
        );
        assert_eq!(
            fs::read_to_string(case.join("constant/transportProperties")).unwrap(),
            "mine"
        );
        assert_eq!(fs::read_to_string(case.join("0/U")).unwrap(), "u");
        assert!(case.join("report.json").is_file());
    }

    #[test]
    fn dropped_staging_leaves_nothing() {
        let d = tempfile::tempdir().unwrap();
        let t = OutputTarget::prepare(&d.path().join("c"), false).unwrap();
        let s = t.stage().unwrap();
        let root = s.root().to_path_buf();
        assert!(root.join(MARKER).is_file());
        drop(s);
        assert!(!root.exists());
        assert!(!d.path().join("c").exists());
    }

    #[test]
    fn unmarked_lookalike_folders_are_never_removed() {
        let d = tempfile::tempdir().unwrap();
        let look = d.path().join(".c.hexdom-tmp-1");
        fs::create_dir(&look).unwrap();
        fs::write(look.join("keep"), "x").unwrap();
        OutputTarget::prepare(&d.path().join("c"), false).unwrap();
        assert!(look.join("keep").is_file());
    }
}

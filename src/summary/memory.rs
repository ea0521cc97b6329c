//! Peak memory per stage: the kernel's high-water mark of the resident set
//! (`VmHWM`) is read when a stage ends and then reset (`clear_refs` 5), so
//! each stage's figure is the most the process held while that stage ran,
//! not the running maximum since start. Linux only; elsewhere `None`.
//!
//! Regions are meshed in parallel; there a stage's figure is the process's
//! peak since the last stage ended in any region (both regions' memory, and
//! a window that may start after the stage did). The run's peak is exact
//! either way: every reading also goes into one running maximum.

use std::fs;
use std::sync::atomic::{AtomicU64, Ordering};

/// The largest reading so far, over all resets.
static RUN_PEAK: AtomicU64 = AtomicU64::new(0);

/// Reads the resident high-water mark in bytes since the last reset.
fn high_water_mark() -> Option<u64> {
    let bytes = proc_bytes("/proc/self/status", "VmHWM:")?;
    RUN_PEAK.fetch_max(bytes, Ordering::Relaxed);
    Some(bytes)
}

/// The figure of the line starting with `key` (e.g. `VmHWM:`) in a /proc
/// file of `key value kB` lines, in bytes.
pub fn proc_bytes(path: &str, key: &str) -> Option<u64> {
    let s = fs::read_to_string(path).ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line
        .trim_start_matches(key)
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// The peak resident memory since the previous call (or since start), and
/// resets the mark for the next stage. When the mark cannot be reset (an
/// old kernel, a sandbox), later figures are peaks since start instead:
/// still upper bounds, never too low.
pub fn stage_peak() -> Option<u64> {
    let peak = high_water_mark()?;
    let _ = fs::write("/proc/self/clear_refs", "5");
    Some(peak)
}

/// The peak resident memory of the process so far (over every reset), or
/// the largest of `stage_peaks` if that is higher.
pub fn run_peak(stage_peaks: impl IntoIterator<Item = Option<u64>>) -> Option<u64> {
    high_water_mark()?;
    let all = RUN_PEAK.load(Ordering::Relaxed);
    stage_peaks.into_iter().flatten().chain([all]).max()
}

//! Peak memory per stage: the kernel's high-water mark of the resident set
//! (`VmHWM`) is read when a stage ends and then reset (`clear_refs` 5), so
//! each stage's figure is the most the process held while that stage ran,
//! not the running maximum since start. Linux only; elsewhere `None`.

use std::fs;

/// Reads the resident high-water mark in bytes since the last reset.
fn high_water_mark() -> Option<u64> {
    let s = fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line
        .trim_start_matches("VmHWM:")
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

/// The peak resident memory of the whole run so far: the largest of the
/// stages' figures and the mark since the last reset.
pub fn run_peak(stage_peaks: impl IntoIterator<Item = Option<u64>>) -> Option<u64> {
    let now = high_water_mark();
    stage_peaks.into_iter().chain([now]).flatten().max()
}

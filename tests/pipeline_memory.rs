//! Peak memory per stage: a stage that allocates shows its peak, the stage
//! after it does not. Its own test binary, with one test, so no other test
//! allocates while it measures.

use hexdom::summary::memory::{run_peak, stage_peak};

#[test]
fn a_stage_that_allocates_shows_its_peak_and_the_next_does_not() {
    let Some(_) = stage_peak() else {
        eprintln!("no /proc/self/status here: nothing to measure");
        return;
    };
    let big = vec![1u8; 64 << 20];
    // Every page touched, so all of it is resident.
    let pages: u64 = big.iter().step_by(4096).map(|&b| b as u64).sum();
    assert_eq!(pages, (64 << 20) / 4096);
    drop(big);
    let first = stage_peak().unwrap();
    let second = stage_peak().unwrap();
    assert!(first >= 64 << 20, "first stage peak {first} bytes");
    assert!(
        second + (32 << 20) < first,
        "the mark was not reset: {second} after {first}"
    );
    assert!(run_peak([Some(first), Some(second)]).unwrap() >= first);
}

//! A fixed pseudo-random sequence for the unit tests: Marsaglia's 64-bit
//! xorshift (shifts 13, 7, 17), so a test's points are the same on every
//! run and every machine.

/// The sequence from `seed` (non-zero), as numbers in [0, 1): each step's
/// top 53 bits over 2^53.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn values_lie_in_the_unit_interval_and_spread_over_it() {
        let mut r = super::uniform(0x2545_f491_4f6c_dd1d);
        let v: Vec<f64> = (0..10_000).map(|_| r()).collect();
        assert!(v.iter().all(|&x| (0.0..1.0).contains(&x)));
        // Each tenth of the interval holds about a tenth of the values.
        for k in 0..10 {
            let n = v.iter().filter(|&&x| (x * 10.0) as usize == k).count();
            assert!((800..1200).contains(&n), "tenth {k}: {n}");
        }
        // The same seed gives the same sequence.
        let mut again = super::uniform(0x2545_f491_4f6c_dd1d);
        assert!(v.iter().all(|&x| x == again()));
    }
}

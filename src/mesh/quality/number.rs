//! Figures formatted as C++ streams format them (`%g`), the way checkMesh
//! prints them: for the checkMesh-style text and the reports.

use glam::DVec3;

/// Formats like C++'s default stream output (`%g`, 6 significant digits),
/// which is how checkMesh prints its figures.
pub fn g(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    // Rounding may bump the exponent (9.999995 -> 10).
    let s = format!("{:.5e}", x);
    let (mant, exp) = s.split_once('e').unwrap();
    let exp: i32 = exp.parse().unwrap();
    if !(-4..6).contains(&exp) {
        let mant = strip_zeros(mant);
        format!(
            "{}e{}{:02}",
            mant,
            if exp < 0 { '-' } else { '+' },
            exp.abs()
        )
    } else {
        let decimals = (5 - exp).max(0) as usize;
        strip_zeros(&format!("{:.*}", decimals, x)).to_string()
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// A vector as checkMesh prints one: `(x y z)`, each as [`g`].
pub(super) fn vec_g(v: DVec3) -> String {
    format!("({} {} {})", g(v.x), g(v.y), g(v.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_formats_like_cpp() {
        assert_eq!(g(1.0), "1");
        assert_eq!(g(0.5), "0.5");
        assert_eq!(g(123456.0), "123456");
        assert_eq!(g(1234567.0), "1.23457e+06");
        assert_eq!(g(0.0001234567), "0.000123457");
        assert_eq!(g(0.00001234567), "1.23457e-05");
        assert_eq!(g(-2.5e-17), "-2.5e-17");
        assert_eq!(g(9.9999996), "10");
        assert_eq!(g(45.0000004), "45");
    }
}

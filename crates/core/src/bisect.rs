//! Bisection to machine precision, for the few roots that are not on a hot path (a
//! tabulated SE law's inverse, the isometric equilibrium at `t = 0`).

/// The root of `g`, increasing on `[lo, hi]` with `g(lo) <= 0 <= g(hi)`, by bisection
/// until the midpoint no longer separates the ends (at most 200 halvings).
pub(crate) fn root_of_increasing(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_root_of_an_increasing_function_to_the_last_bits() {
        let r = root_of_increasing(|x| x * x - 2.0, 0.0, 2.0);
        assert!((r - 2f64.sqrt()).abs() <= 2.0 * f64::EPSILON, "{r}");
        assert_eq!(root_of_increasing(|x| x - 0.25, 0.0, 1.0), 0.25);
    }
}

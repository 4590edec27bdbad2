//! A linear spring with slack, `F = k · (l - l_s)` for `l > l_s` and no force below,
//! shared by the serial and the parallel elastic laws (as `table_spring.rs` is for
//! tabulated springs).

/// Force at length `l` of a spring with slack length `slack` and stiffness `k`.
#[inline]
pub fn force(slack: f64, k: f64, l: f64) -> f64 {
    k * (l - slack).max(0.0)
}

/// `dF/dl` at `l`: `k` above slack, 0 at and below it.
#[inline]
pub fn stiffness(slack: f64, k: f64, l: f64) -> f64 {
    if l > slack {
        k
    } else {
        0.0
    }
}

/// Stored energy `k (l - l_s)² / 2` above slack, 0 below.
#[inline]
pub fn energy(slack: f64, k: f64, l: f64) -> f64 {
    let u = (l - slack).max(0.0);
    0.5 * k * u * u
}

//! A spring read from a [`Table`] of force against length, shared by the serial and the
//! parallel elastic laws: slack (no force, no stiffness, no energy) below the first
//! point, the interpolated table inside its range (forces below zero clipped), and a
//! straight continuation with the last piece's slope beyond the last point.

use super::table::Table;

/// Force at length `l`.
#[inline]
pub fn force(t: &Table, l: f64) -> f64 {
    if l <= t.x_min() {
        0.0
    } else if l <= t.x_max() {
        t.value(l).max(0.0)
    } else {
        t.ys()[t.ys().len() - 1] + t.end_slope() * (l - t.x_max())
    }
}

/// `dF/dl` at length `l`.
#[inline]
pub fn stiffness(t: &Table, l: f64) -> f64 {
    if l <= t.x_min() {
        0.0
    } else if l <= t.x_max() {
        t.slope(l)
    } else {
        t.end_slope()
    }
}

/// Stored energy `∫ F dl` from the slack length (the first point) to `l`.
pub fn energy(t: &Table, l: f64) -> f64 {
    if l <= t.x_min() {
        0.0
    } else if l <= t.x_max() {
        t.integral(l)
    } else {
        let f_end = t.ys()[t.ys().len() - 1];
        let u = l - t.x_max();
        t.integral(t.x_max()) + f_end * u + 0.5 * t.end_slope() * u * u
    }
}

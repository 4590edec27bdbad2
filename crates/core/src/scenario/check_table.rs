//! Table fields shared by the laws a scenario can tabulate (force-length, SE, PEE):
//! `interpolation` and `points`, checked with the same rules everywhere.

use super::read::{pairs, show, Issues, Obj};
use crate::laws::Interpolation;
use serde_json::Value;

/// `interpolation`: `"cubic"` (the default) or `"linear"`.
pub(super) fn interpolation(o: &mut Obj, is: &mut Issues) -> Option<Interpolation> {
    match o.get("interpolation") {
        None => Some(Interpolation::Cubic),
        Some(Value::String(s)) if s == "cubic" => Some(Interpolation::Cubic),
        Some(Value::String(s)) if s == "linear" => Some(Interpolation::Linear),
        Some(other) => {
            is.push(&o.path_of("interpolation"), show(other), "must be \"cubic\" or \"linear\"");
            None
        }
    }
}

/// Points of a table: at least two, strictly increasing abscissae.
pub(super) fn table_points(o: &mut Obj, is: &mut Issues) -> Option<Vec<(f64, f64)>> {
    let path = o.path_of("points");
    let pts = pairs(o.require("points", is)?, &path, is)?;
    if pts.len() < 2 {
        is.push(&path, format!("{} point(s)", pts.len()), "a table needs at least 2 points");
        return None;
    }
    for (i, w) in pts.windows(2).enumerate() {
        if w[1].0 <= w[0].0 {
            is.push(
                &format!("{path}.{}.0", i + 1),
                w[1].0,
                format!("lengths must increase strictly (previous {})", w[0].0),
            );
            return None;
        }
    }
    Some(pts)
}

//! Table fields shared by the laws a scenario can tabulate (force-length, SE, PEE):
//! `interpolation` and `points`, checked with the same rules everywhere.

use super::read::{pairs, show, Issues, Obj};
use crate::laws::{Interpolation, Table};
use crate::num::Num;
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
                format!("lengths must increase strictly (previous {})", Num(w[0].0)),
            );
            return None;
        }
    }
    Some(pts)
}

/// A spring's force-length table (SE or PEE law `"table"`): `interpolation` and `points`,
/// the first point at zero force and a positive slack length, and forces rising strictly
/// (`why` says why the law needs that). `None` once an issue is recorded.
pub(super) fn spring_table(o: &mut Obj, is: &mut Issues, why: &str) -> Option<Table> {
    let interp = interpolation(o, is);
    let pts = table_points(o, is);
    let mut ok = pts.is_some() && interp.is_some();
    let path = o.path_of("points");
    if let Some(pts) = &pts {
        if pts[0].1 != 0.0 {
            is.push(&format!("{path}.0.1"), pts[0].1, "must be 0 (the first point is the slack length)");
            ok = false;
        }
        if pts[0].0 <= 0.0 {
            is.push(&format!("{path}.0.0"), pts[0].0, "must be > 0 (a slack length)");
            ok = false;
        }
        for (i, w) in pts.windows(2).enumerate() {
            if w[1].1 <= w[0].1 {
                is.push(
                    &format!("{path}.{}.1", i + 1),
                    w[1].1,
                    format!("forces must increase strictly (previous {}): {why}", Num(w[0].1)),
                );
                ok = false;
                break;
            }
        }
    }
    if !ok {
        return None;
    }
    let pts = pts?;
    Some(Table::new(pts.iter().map(|p| p.0).collect(), pts.iter().map(|p| p.1).collect(), interp?))
}

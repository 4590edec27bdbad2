//! `muscle.eccentric`: the bounded eccentric branch (issue 22, `laws/eccentric.rs`).
//! Every field has a default (Haeufle et al. 2014: `force_ratio` 1.5, `slope_ratio` 2;
//! `damping_floor` 1e-3, relative to `d_pde_max`), so `"eccentric": {}` selects their
//! branch. Absent means none: lengthening follows Eq. (4) and has the limit `B`.

use super::read::{Issues, Obj, Rule};
use crate::laws::EccentricDamping;
use serde_json::Value;

/// Haeufle et al. (2014): `F_e`.
pub const DEFAULT_FORCE_RATIO: f64 = 1.5;
/// Haeufle et al. (2014): `S_e`.
pub const DEFAULT_SLOPE_RATIO: f64 = 2.0;
/// `d_floor / D_PDE,max`.
pub const DEFAULT_DAMPING_FLOOR: f64 = 1e-3;

/// Checks `muscle.eccentric`; `d_pde_max` (if valid) scales the floor.
pub(super) fn eccentric(v: &Value, d_pde_max: Option<f64>, is: &mut Issues) -> Option<EccentricDamping> {
    let mut o = Obj::new(v, "muscle.eccentric", is)?;
    let force_ratio = o.opt_num("force_ratio", Rule::GreaterThanOne, is);
    let slope_ratio = o.opt_num("slope_ratio", Rule::Positive, is);
    let floor = o.opt_num("damping_floor", Rule::UnitOpen, is);
    o.finish(is);
    Some(EccentricDamping {
        force_ratio: force_ratio.ok()?.unwrap_or(DEFAULT_FORCE_RATIO),
        slope_ratio: slope_ratio.ok()?.unwrap_or(DEFAULT_SLOPE_RATIO),
        floor: floor.ok()?.unwrap_or(DEFAULT_DAMPING_FLOOR) * d_pde_max?,
    })
}

//! The right-hand side over a [`Real`]: Eq. (C.1) with the PDE coefficient of Eq. (4)
//! evaluated at the AE-PDE force `G = F_SE - F_PEE(l_AE)`, the force clamp's
//! `dl_AE/dt = (F_M - F_PEE - F_AE) / d_PDE(F_M - F_PEE)`, the load's
//! `d²l_M/dt² = g - F_M / m`, the activation dynamics and the four energy quadratures
//! (`W_M`, `W_AE`, `Q_PDE`, and `Q_h0` of Eq. 22).
//!
//! It is `Problem::evaluate` and `write_derivative` (`problem/eval.rs`) for the
//! equilibrium closure without serial damping or eccentric branch, over `R`: the same
//! operations in the same order, so `f64` reproduces the integrated numbers bit for bit
//! (pinned by the tests) and `Dual<K>` adds `f_x s + f_p` for `K` directions.

use super::lifted::{Lifted, Mech};
use super::real::Real;
use crate::problem::{Layout, Phase};

/// The snapshot quantities over `R` (the names of the output columns).
#[derive(Debug, Clone, Copy)]
#[allow(missing_docs)]
pub(crate) struct Snap<R> {
    pub q: R,
    pub u: R,
    pub act_state: R,
    pub l_m: R,
    pub l_se: R,
    pub l_ae: R,
    pub v_m: R,
    pub v_se: R,
    pub v_ae: R,
    pub a_m: R,
    pub f_m: R,
    pub f_se: R,
    pub f_ae: R,
    pub f_m0: R,
    pub f_pde: R,
    pub d_pde: R,
    pub f_pee: R,
}

/// Every snapshot quantity at `(t, y)` in phase `ph` (mechanics `mech`, from
/// [`Lifted::mechanics`]).
#[inline(always)]
pub(crate) fn snapshot<R: Real>(lp: &Lifted<'_, R>, ph: &Phase, mech: &Mech<R>, t: f64, y: &[R]) -> Snap<R> {
    let z = R::cst(0.0);
    let lay = &ph.layout;
    let dt = t - ph.t0;
    let (l_m, mut v_m, l_se, l_ae);
    match *mech {
        Mech::Kinematic { l0, v } => {
            l_m = l0 + v * dt;
            v_m = v;
            l_se = y[lay.l_se.unwrap()];
            l_ae = l_m - l_se;
        }
        Mech::ForceClamp { l_se: l_clamp, .. } => {
            l_ae = y[lay.l_ae.unwrap()];
            l_se = lay.l_se.map_or(l_clamp, |i| y[i]);
            l_m = l_ae + l_se;
            v_m = z;
        }
        Mech::Inertial { .. } => {
            l_m = y[lay.l_m.unwrap()];
            v_m = y[lay.v_m.unwrap()];
            l_se = y[lay.l_se.unwrap()];
            l_ae = l_m - l_se;
        }
    }
    let u = ph.input.0 + ph.input.1 * dt;
    let (q, act_state) = match lay.act {
        None => (R::cst(u), R::cst(u)),
        Some(i) => (lp.activation(y[i], l_ae), y[i]),
    };
    let f_m0 = q * lp.f_ae_max * lp.f_l(l_ae);
    let f_ae = f_m0;
    let f_se = lp.f_se(l_se);
    let f_pee = lp.f_pee(l_ae);
    let (f_m, d_pde, v_se, v_ae);
    match *mech {
        Mech::ForceClamp { force, .. } => {
            f_m = force;
            let g = force - f_pee;
            d_pde = lp.d_pde(g.max(z));
            v_ae = (g - f_ae) / d_pde;
            v_se = z;
            v_m = v_ae + v_se;
        }
        _ => {
            let g = f_se - f_pee;
            d_pde = lp.d_pde(g.max(z));
            v_se = v_m + (f_ae - g) / d_pde;
            v_ae = v_m - v_se;
            f_m = f_se;
        }
    }
    let f_pde = d_pde * v_ae;
    let a_m = match *mech {
        Mech::Inertial { mass, gravity } => gravity - f_m / mass,
        _ => z,
    };
    Snap {
        q,
        u: R::cst(u),
        act_state,
        l_m,
        l_se,
        l_ae,
        v_m,
        v_se,
        v_ae,
        a_m,
        f_m,
        f_se,
        f_ae,
        f_m0,
        f_pde,
        d_pde,
        f_pee,
    }
}

/// `dy/dt` of [`snapshot`], written into `dy` (`Problem::rhs` over `R`).
#[inline(always)]
pub(crate) fn derivative<R: Real>(lp: &Lifted<'_, R>, lay: &Layout, s: &Snap<R>, dy: &mut [R]) {
    if let Some(i) = lay.l_se {
        dy[i] = s.v_se;
    }
    if let Some(i) = lay.l_ae {
        dy[i] = s.v_ae;
    }
    if let Some(i) = lay.l_m {
        dy[i] = s.v_m;
    }
    if let Some(i) = lay.v_m {
        dy[i] = s.a_m;
    }
    if let Some(i) = lay.act {
        dy[i] = lp.rate(s.act_state, s.u.re());
    }
    dy[lay.w_m] = s.f_m * s.v_m;
    dy[lay.w_ae] = s.f_ae * s.v_ae;
    dy[lay.q_pde] = s.d_pde * s.v_ae * s.v_ae;
    dy[lay.q_h0] = lp.h0 * s.f_m0;
}

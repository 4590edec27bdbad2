//! The right-hand side over a [`Real`]: Eq. (C.1) with the PDE coefficient of Eq. (4)
//! evaluated at the AE-PDE force `G = F_SE - F_PEE(l_AE)` (or the bounded eccentric
//! branch, or the serial damper's quadratic in `dl_SE/dt`), the gearing closure
//! (Eqs. 6, 8, 9 and 11), the force clamp's `dl_AE/dt = (F_M - F_PEE - F_AE) /
//! d_PDE(F_M - F_PEE)`, the load's `d²l_M/dt² = g - F_M / m`, the activation dynamics and
//! the energy quadratures (`W_M`, `W_AE`, `Q_PDE`, `Q_h0` of Eq. 22, `Q_SDE`, `W_SE`).
//!
//! It is `Problem::evaluate` and `write_derivative` (`problem/eval.rs`) over `R`: the
//! same operations in the same order, so `f64` reproduces the integrated numbers bit for
//! bit (pinned by the tests) and `Dual<K>` adds `f_x s + f_p` for `K` directions.

use super::lifted::{Cl, Lifted, Mech, PhaseR};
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
    pub f_sde: R,
    pub d_se: R,
}

/// Every snapshot quantity at `(t, y)` in phase `ph` (over `R`: `phr`, from
/// [`Lifted::phase`]); `t` over `R` too (a moving stop time in a jump).
#[inline(always)]
pub(crate) fn snapshot<R: Real>(lp: &Lifted<'_, R>, ph: &Phase, phr: &PhaseR<R>, t: R, y: &[R]) -> Snap<R> {
    let z = R::cst(0.0);
    let lay = &ph.layout;
    let mech = &phr.mech;
    let dt = t - phr.t0;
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
    let u = phr.input.0 + phr.input.1 * dt;
    let (q, act_state) = match lay.act {
        None => (u, u),
        Some(i) => (lp.activation(y[i], l_ae), y[i]),
    };
    let f_m0 = q * lp.f_ae_max * lp.f_l(l_ae);
    let f_pee = lp.f_pee(l_ae);
    let c = match lp.closure {
        Cl::Equilibrium { sde, ecc } => equilibrium(lp, mech, sde, ecc, l_se, v_m, f_m0, f_pee),
        Cl::Gearing { kappa } => gearing(lp, mech, kappa, v_m, f_m0, f_pee),
    };
    v_m = c.v_m;
    let a_m = match *mech {
        Mech::Inertial { mass, gravity } => gravity - c.f_m / mass,
        _ => z,
    };
    Snap {
        q,
        u,
        act_state,
        l_m,
        l_se,
        l_ae,
        v_m,
        v_se: c.v_se,
        v_ae: c.v_ae,
        a_m,
        f_m: c.f_m,
        f_se: c.f_se,
        f_ae: c.f_ae,
        f_m0,
        f_pde: c.f_pde,
        d_pde: c.d_pde,
        f_pee,
        f_sde: c.f_sde,
        d_se: c.d_se,
    }
}

/// What a closure computes from the lengths, `dl_M/dt` (kinematic and inertial) and the
/// isometric force.
struct Forces<R> {
    v_m: R,
    v_se: R,
    v_ae: R,
    f_m: R,
    f_se: R,
    f_ae: R,
    f_pde: R,
    d_pde: R,
    f_sde: R,
    d_se: R,
}

/// Eq. (C.1) (`Problem::equilibrium`): with the AE-PDE force `G = F_SE - F_PEE` in Eq. (4),
/// optionally the bounded eccentric branch, or the serial damper's quadratic in
/// `dl_SE/dt`; the force clamp's `dl_AE/dt = (F - F_PEE - F_AE) / d_PDE`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn equilibrium<R: Real>(
    lp: &Lifted<'_, R>,
    mech: &Mech<R>,
    sde: Option<(R, R)>,
    ecc: Option<(R, R, R)>,
    l_se: R,
    v_m: R,
    f_m0: R,
    f_pee: R,
) -> Forces<R> {
    let z = R::cst(0.0);
    let f_ae = f_m0;
    let f_se = lp.f_se(l_se);
    let (f_m, d_pde, v_se, v_ae, f_sde, d_se);
    let mut v_m = v_m;
    match (*mech, sde) {
        (Mech::ForceClamp { force, .. }, sde) => {
            f_m = force;
            let g = force - f_pee;
            (v_ae, d_pde) = match ecc {
                None => {
                    let d = lp.d_pde(g.max(z));
                    ((g - f_ae) / d, d)
                }
                Some(e) => lp.ae_velocity(e, g, f_ae),
            };
            (v_se, f_sde, d_se) = match sde {
                Some(sd) => {
                    let d = lp.d_se(sd, f_ae);
                    ((force - f_se) / d, force - f_se, d)
                }
                None => (z, z, z),
            };
            v_m = v_ae + v_se;
        }
        (_, None) => {
            let g = f_se - f_pee;
            match ecc {
                None => {
                    d_pde = lp.d_pde(g.max(z));
                    v_se = v_m + (f_ae - g) / d_pde;
                }
                Some(e) => {
                    let (v, d) = lp.ae_velocity(e, g, f_ae);
                    d_pde = d;
                    v_se = v_m - v;
                }
            }
            v_ae = v_m - v_se;
            f_m = f_se;
            (f_sde, d_se) = (z, z);
        }
        (_, Some(sd)) => {
            // The quadratic of `Problem::equilibrium`, term for term.
            let a = lp.pde_slope();
            d_se = lp.d_se(sd, f_ae);
            let d0 = lp.d_pde(f_se);
            let p2 = a * d_se;
            let p1 = d_se + d0 - a * d_se * v_m;
            let p0 = f_se - f_ae - d0 * v_m;
            let disc = (p1 * p1 - R::cst(4.0) * p2 * p0).max(z);
            v_se = if p1.re() > 0.0 {
                R::cst(-2.0) * p0 / (p1 + disc.sqrt())
            } else {
                (disc.sqrt() - p1) / (R::cst(2.0) * p2)
            };
            f_sde = d_se * v_se;
            f_m = f_se + f_sde;
            d_pde = lp.d_pde(f_m);
            v_ae = v_m - v_se;
        }
    }
    Forces { v_m, v_se, v_ae, f_m, f_se, f_ae, f_pde: d_pde * v_ae, d_pde, f_sde, d_se }
}

/// The gearing closure (`Problem::gearing`): `F_M` from Eq. (9) at the given velocity or
/// `dl_M/dt` from Eq. (11) at the clamp force (for the AE-PDE force `F_M - F_PEE`),
/// `dl_SE/dt = kappa · dl_M/dt` (Eq. 8) and `F_AE` from Eq. (6).
#[inline(always)]
fn gearing<R: Real>(lp: &Lifted<'_, R>, mech: &Mech<R>, kappa: R, v_m: R, f_m0: R, f_pee: R) -> Forces<R> {
    let z = R::cst(0.0);
    let (f_m, g, v_m) = match *mech {
        Mech::ForceClamp { force, .. } => {
            let g = force - f_pee;
            (force, g, lp.hill_velocity(kappa, g, f_m0))
        }
        _ => {
            let g = lp.hill_force(kappa, v_m, f_m0);
            (if lp.pee.is_some() { g + f_pee } else { g }, g, v_m)
        }
    };
    let v_se = kappa * v_m;
    let v_ae = v_m - v_se;
    let f_ae = lp.hill_f_ae(kappa, v_m, f_m0);
    Forces { v_m, v_se, v_ae, f_m, f_se: f_m, f_ae, f_pde: g - f_ae, d_pde: lp.d_pde(g), f_sde: z, d_se: z }
}

/// [`snapshot`] out of line, for the cold places (samples, jumps): the inlined body stays
/// in the integrator's right-hand side only, once per number of directions.
#[inline(never)]
pub(crate) fn snapshot_at<R: Real>(lp: &Lifted<'_, R>, ph: &Phase, phr: &PhaseR<R>, t: R, y: &[R]) -> Snap<R> {
    snapshot(lp, ph, phr, t, y)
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
        dy[i] = lp.rate(s.act_state, s.u);
    }
    dy[lay.w_m] = s.f_m * s.v_m;
    dy[lay.w_ae] = s.f_ae * s.v_ae;
    dy[lay.q_pde] = s.d_pde * s.v_ae * s.v_ae;
    dy[lay.q_h0] = lp.h0 * s.f_m0;
    if let Some(i) = lay.q_sde {
        dy[i] = s.d_se * s.v_se * s.v_se;
    }
    if let Some(i) = lay.w_se {
        dy[i] = s.f_m * s.v_se;
    }
}

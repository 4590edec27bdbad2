//! The right-hand side: from a phase, a time and a state to every element's length,
//! velocity and force (a [`Snapshot`]), and from there to the state derivative.
//!
//! Both the integrators and the output sinks go through [`Problem::snapshot`], so what is
//! logged is exactly what was integrated. No allocation, no branching on event times.
//!
//! Equilibrium closure, kinematic or inertial outer end (Eq. C.1):
//! `dl_SE/dt = dl_M/dt + (F_AE - F_SE) / d_PDE(F_SE)`. With a parallel elastic element
//! (issue 22) the AE and PDE carry `G = F_SE - F_PEE(l_AE)` instead of `F_SE`:
//! `dl_SE/dt = dl_M/dt + (F_AE - G) / d_PDE(max(G, 0))` (derivation in `docs/model.md`);
//! without one `G = F_SE` exactly, so the paper's model is computed bit for bit.
//! With serial damping, `F_M = F_SE + d_SE · dl_SE/dt = F_AE + d_PDE(F_M) · (dl_M/dt -
//! dl_SE/dt)` is a quadratic in `dl_SE/dt` (see `docs/model.md`), solved for the root
//! that tends to Eq. (C.1) as `d_SE -> 0`.
//! Force clamp: `dl_AE/dt = (F_M - F_PEE - F_AE) / d_PDE(F_M - F_PEE)`; with serial damping `l_SE` is a
//! state too, `dl_SE/dt = (F_M - F_SE) / d_SE`.
//! Gearing closure: `F_M` from Eq. (9) (given velocity) or `dl_M/dt` from Eq. (11)
//! (given force), `dl_SE/dt = kappa · dl_M/dt`, `F_AE` from Eq. (6); with a PEE, Eqs. (9)
//! and (11) hold for the AE-PDE force `F_M - F_PEE(l_AE)`.

use super::layout::Layout;
use super::{Mechanics, Phase, Problem};
use crate::laws::SerialElastic;
use crate::model::activation::Drive;
use crate::model::Closure;

/// Every instantaneous quantity of the muscle at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Snapshot {
    /// Time in s.
    pub t: f64,
    /// Activation `q`.
    pub q: f64,
    /// Input signal: excitation `u` with activation dynamics, else `q`.
    pub u: f64,
    /// Activation dynamics state (`q` or `gamma`), or `q` when prescribed.
    pub act_state: f64,
    /// Muscle length `l_M` in m.
    pub l_m: f64,
    /// SE length in m.
    pub l_se: f64,
    /// AE (= PDE) length in m.
    pub l_ae: f64,
    /// `dl_M/dt` in m/s.
    pub v_m: f64,
    /// `dl_SE/dt` in m/s.
    pub v_se: f64,
    /// `dl_AE/dt` in m/s.
    pub v_ae: f64,
    /// Muscle force in N.
    pub f_m: f64,
    /// SE force in N (the elastic part; equals `f_m` without serial damping).
    pub f_se: f64,
    /// AE force in N.
    pub f_ae: f64,
    /// PDE force `d_PDE · dl_AE/dt` in N.
    pub f_pde: f64,
    /// PDE coefficient in N·s/m.
    pub d_pde: f64,
    /// Parallel elastic element force `F_PEE(l_AE)` in N (0 without one).
    pub f_pee: f64,
    /// Serial damper force in N (0 without one).
    pub f_sde: f64,
    /// Serial damper coefficient in N·s/m (0 without one).
    pub d_se: f64,
    /// Isometric force `q · F_AE,max · f_L(l_AE)` in N.
    pub f_m0: f64,
    /// Acceleration `d²l_M/dt²` in m/s² (inertial phases, else 0).
    pub a_m: f64,
}

impl Problem {
    /// Evaluates every quantity at `(t, y)` in phase `ph`.
    #[inline]
    pub fn snapshot(&self, ph: &Phase, t: f64, y: &[f64]) -> Snapshot {
        self.evaluate(ph, t, y)
    }

    /// The body of [`Problem::snapshot`], always inlined: in [`Problem::rhs`] (about 600
    /// calls in a 0.3 s ramp) the snapshot then stays in registers and the quantities the
    /// derivative does not read are never computed, where an out-of-line call built and
    /// copied the whole struct. The same operations in the same order: the same numbers.
    #[inline(always)]
    fn evaluate(&self, ph: &Phase, t: f64, y: &[f64]) -> Snapshot {
        let lay = &ph.layout;
        let m = &self.muscle;
        let mut s = Snapshot { t, ..Snapshot::default() };
        let dt = t - ph.t0;
        // Outer end and the states that fix the lengths.
        match ph.mech {
            Mechanics::Kinematic { l0, v } => {
                s.l_m = l0 + v * dt;
                s.v_m = v;
                s.l_se = y[lay.l_se.unwrap()];
                s.l_ae = s.l_m - s.l_se;
            }
            Mechanics::ForceClamp { l_se, .. } => {
                s.l_ae = y[lay.l_ae.unwrap()];
                s.l_se = lay.l_se.map_or(l_se, |i| y[i]);
                s.l_m = s.l_ae + s.l_se;
            }
            Mechanics::Inertial { .. } => {
                s.l_m = y[lay.l_m.unwrap()];
                s.v_m = y[lay.v_m.unwrap()];
                s.l_se = y[lay.l_se.unwrap()];
                s.l_ae = s.l_m - s.l_se;
            }
        }
        // Activation.
        s.u = ph.input.0 + ph.input.1 * dt;
        match &self.drive {
            Drive::Prescribed(_) => {
                s.q = s.u;
                s.act_state = s.u;
            }
            Drive::Excited { dynamics, .. } => {
                s.act_state = y[lay.act.unwrap()];
                s.q = dynamics.activation(s.act_state, s.l_ae);
            }
        }
        s.f_m0 = m.f_m0(s.q, s.l_ae);
        match m.closure {
            Closure::Equilibrium => self.equilibrium(ph, &mut s),
            Closure::Gearing { kappa } => self.gearing(ph, kappa, &mut s),
        }
        if let Mechanics::Inertial { mass, gravity } = ph.mech {
            s.a_m = gravity - s.f_m / mass;
        }
        s
    }

    #[inline(always)]
    fn equilibrium(&self, ph: &Phase, s: &mut Snapshot) {
        let m = &self.muscle;
        s.f_ae = s.f_m0;
        s.f_se = m.serial.force(s.l_se);
        s.f_pee = m.f_pee(s.l_ae);
        match (ph.mech, m.serial_damping) {
            (Mechanics::ForceClamp { force, .. }, sde) => {
                s.f_m = force;
                // The force AE and PDE carry; `force` itself without a PEE (x - 0 = x).
                let g = force - s.f_pee;
                match &m.eccentric {
                    None => {
                        s.d_pde = m.pde.coefficient(g.max(0.0));
                        s.v_ae = (g - s.f_ae) / s.d_pde;
                    }
                    Some(e) => (s.v_ae, s.d_pde) = e.ae_velocity(&m.pde, g, s.f_ae),
                }
                if let Some(sde) = sde {
                    s.d_se = sde.coefficient(s.f_ae);
                    s.v_se = (force - s.f_se) / s.d_se;
                    s.f_sde = force - s.f_se;
                }
                s.v_m = s.v_ae + s.v_se;
            }
            (_, None) => {
                // Eq. (C.1), with the AE-PDE force G = F_SE - F_PEE as Eq. (4)'s argument
                // (floored at 0: a PEE that outpulls the SE compresses AE and PDE, and the
                // damper keeps its passive coefficient D_PDE,max · R_PDE there).
                let g = s.f_se - s.f_pee;
                match &m.eccentric {
                    None => {
                        s.d_pde = m.pde.coefficient(g.max(0.0));
                        s.v_se = s.v_m + (s.f_ae - g) / s.d_pde;
                    }
                    Some(e) => {
                        // The bounded eccentric branch where the AE lengthens (G > F_AE).
                        let (v_ae, d) = e.ae_velocity(&m.pde, g, s.f_ae);
                        s.d_pde = d;
                        s.v_se = s.v_m - v_ae;
                    }
                }
                s.v_ae = s.v_m - s.v_se;
                s.f_m = s.f_se;
            }
            (_, Some(sde)) => {
                // a·d_SE·x² + (d_SE + d0 - a·d_SE·v_M)·x + (F_SE - F_AE - d0·v_M) = 0, x = dl_SE/dt,
                // with d0 = d_PDE(F_SE) and a = d d_PDE / dF.
                let a = m.pde.slope();
                s.d_se = sde.coefficient(s.f_ae);
                let d0 = m.pde.coefficient(s.f_se);
                let p2 = a * s.d_se;
                let p1 = s.d_se + d0 - a * s.d_se * s.v_m;
                let p0 = s.f_se - s.f_ae - d0 * s.v_m;
                // The physical root is the larger one. Along the PDE the balance gives
                // d_PDE(F_M) = d_PDE(F_AE) / (1 - a·(v_M - x)), positive only for
                // v_M - x < 1/a (= B at kappa = 0, Eq. 14); the two roots lie on either side
                // of x = v_M - 1/a (one on each branch of that hyperbola), so they are
                // distinct, the discriminant is positive, and the physical root is the
                // larger. For p1 > 0 it is also the one of smaller magnitude, which tends
                // to -p0/p1 (Eq. C.1) as d_SE -> 0; there the cancellation-free form is
                // used. p1 < 0 happens only when lengthening faster than
                // B · (1 + d0/d_SE), where the small-magnitude root would be the
                // unphysical one (negative d_PDE, compressive F_M).
                let disc = (p1 * p1 - 4.0 * p2 * p0).max(0.0);
                s.v_se = if p1 > 0.0 { -2.0 * p0 / (p1 + disc.sqrt()) } else { (disc.sqrt() - p1) / (2.0 * p2) };
                s.f_sde = s.d_se * s.v_se;
                s.f_m = s.f_se + s.f_sde;
                s.d_pde = m.pde.coefficient(s.f_m);
                s.v_ae = s.v_m - s.v_se;
            }
        }
        s.f_pde = s.d_pde * s.v_ae;
    }

    #[inline(always)]
    fn gearing(&self, ph: &Phase, kappa: f64, s: &mut Snapshot) {
        let hill = self.hill;
        s.f_pee = self.muscle.f_pee(s.l_ae);
        // `g`: the force of AE and PDE, F_M - F_PEE (F_M itself without a PEE).
        let g = match ph.mech {
            Mechanics::ForceClamp { force, .. } => {
                s.f_m = force;
                let g = force - s.f_pee;
                s.v_m = hill.velocity(g, s.f_m0); // Eq. (11)
                g
            }
            _ => {
                // Eq. (9); validation keeps kinematic runs below B, an inertial run that
                // passes it has no finite force (NaN: the step is rejected).
                let g = hill.force(s.v_m, s.f_m0).unwrap_or(f64::NAN);
                s.f_m = match self.muscle.parallel {
                    None => g,
                    Some(_) => g + s.f_pee,
                };
                g
            }
        };
        s.v_se = kappa * s.v_m;
        s.v_ae = s.v_m - s.v_se;
        s.f_ae = hill.f_ae(s.v_m, s.f_m0); // Eq. (6)
        s.f_se = s.f_m;
        s.d_pde = self.muscle.pde.coefficient(g);
        s.f_pde = g - s.f_ae;
    }

    /// The state derivative `dy/dt` at `(t, y)`, written into `dy`.
    #[inline]
    pub fn rhs(&self, ph: &Phase, t: f64, y: &[f64], dy: &mut [f64]) {
        let s = self.evaluate(ph, t, y);
        write_derivative(&ph.layout, &s, self, dy);
    }
}

#[inline(always)]
fn write_derivative(lay: &Layout, s: &Snapshot, p: &Problem, dy: &mut [f64]) {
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
    if let (Some(i), Drive::Excited { dynamics, .. }) = (lay.act, &p.drive) {
        dy[i] = dynamics.rate(s.act_state, s.u);
    }
    dy[lay.w_m] = s.f_m * s.v_m;
    dy[lay.w_ae] = s.f_ae * s.v_ae;
    dy[lay.q_pde] = s.d_pde * s.v_ae * s.v_ae;
    dy[lay.q_h0] = p.maintenance_heat_rate(s);
    if let Some(i) = lay.q_sde {
        dy[i] = s.d_se * s.v_se * s.v_se;
    }
    if let Some(i) = lay.w_se {
        dy[i] = s.f_m * s.v_se;
    }
}

/// Stored SE energy of a snapshot in J: the law's energy under the equilibrium closure,
/// the integral of `F_M · dl_SE/dt` under gearing (where the law does not set the force).
pub(crate) fn se_energy(p: &Problem, lay: &Layout, s: &Snapshot, y: &[f64]) -> f64 {
    match lay.w_se {
        Some(i) => y[i],
        None => p.muscle.serial.energy(s.l_se),
    }
}

//! The muscle: three elements (paper Fig. 1), their parameters and the two closures of
//! the internal degree of freedom.
//!
//! * Equilibrium closure (Appendix C, Eq. C.1): `l_SE` is integrated,
//!   `dl_SE/dt = dl_M/dt + (F_AE(q, l_AE) - F_SE(l_SE)) / d_PDE(F_SE(l_SE))`, and the
//!   gearing ratio is emergent.
//! * Gearing closure (Eqs. 6-9): `dl_SE/dt = kappa · dl_M/dt`, `F_M` is algebraic and
//!   follows the bidirectional hyperbola, Eq. (9) for a given velocity, Eq. (11) for a
//!   given force; `F_AE` follows Eq. (6).

pub mod activation;

use crate::analytic::HillParams;
use crate::laws::{
    EccentricDamping, ForceLength, ForceLengthLaw, ParallelDamper, ParallelElastic, ParallelLaw, SerialDamper,
    SerialLaw,
};

/// How the internal degree of freedom `l_SE` is closed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Closure {
    /// Eq. (C.1): force equilibrium with an elastic SE; `kappa_eff` is emergent.
    Equilibrium,
    /// Eqs. (6-9): a fixed gearing ratio `kappa = (dl_SE/dt) / (dl_M/dt)` in [0, 1).
    Gearing {
        /// Gearing ratio, dimensionless.
        kappa: f64,
    },
}

impl Closure {
    /// The gearing ratio the closed-form Hill relation uses: `kappa` under gearing, 0 under
    /// the equilibrium closure (whose steady states have `dl_SE/dt = 0`).
    pub fn hill_kappa(&self) -> f64 {
        match *self {
            Closure::Equilibrium => 0.0,
            Closure::Gearing { kappa } => kappa,
        }
    }
}

/// A checked muscle: every parameter is finite and inside its range.
#[derive(Debug, Clone)]
pub struct Muscle {
    /// `F_AE,max` in N.
    pub f_ae_max: f64,
    /// Parallel damping element, Eq. (4).
    pub pde: ParallelDamper,
    /// Normalised force-length law of the AE.
    pub force_length: ForceLengthLaw,
    /// Serial elastic element.
    pub serial: SerialLaw,
    /// Closure of the internal degree of freedom.
    pub closure: Closure,
    /// Optional serial damping element (equilibrium closure only).
    pub serial_damping: Option<SerialDamper>,
    /// Maintenance heat coefficient `c_h0` of Eq. (22); `None` means the default of
    /// [`Muscle::c_h0`].
    pub c_h0: Option<f64>,
    /// Optional parallel elastic element beside AE and PDE (issue 22); `None` is the
    /// paper's three-element model.
    pub parallel: Option<ParallelLaw>,
    /// Optional bounded eccentric branch of the PDE for `dl_AE/dt > 0` (issue 22);
    /// `None` is Eq. (4) on both sides.
    pub eccentric: Option<EccentricDamping>,
}

impl Muscle {
    /// Isometric force of the AE, `F_M,0 = q · F_AE,max · f_L(l_AE)` in N.
    #[inline]
    pub fn f_m0(&self, q: f64, l_ae: f64) -> f64 {
        q * self.f_ae_max * self.force_length.value(l_ae)
    }

    /// Force of the parallel elastic element at AE length `l_ae` in N (0 without one).
    #[inline]
    pub fn f_pee(&self, l_ae: f64) -> f64 {
        self.parallel.as_ref().map_or(0.0, |p| p.force(l_ae))
    }

    /// Energy stored in the parallel elastic element at AE length `l_ae` in J (0 without
    /// one).
    pub fn e_pee(&self, l_ae: f64) -> f64 {
        self.parallel.as_ref().map_or(0.0, |p| p.energy(l_ae))
    }

    /// The closed-form Hill parameters this muscle implies (closure's kappa).
    pub fn hill(&self) -> HillParams {
        HillParams {
            f_ae_max: self.f_ae_max,
            d_pde_max: self.pde.d_max,
            r_pde: self.pde.r,
            kappa: self.closure.hill_kappa(),
        }
    }

    /// Maintenance-heat coefficient in use: the configured one or the default
    /// [`default_c_h0`] of the closure.
    pub fn c_h0(&self) -> f64 {
        self.c_h0.unwrap_or_else(|| default_c_h0(self.closure, self.pde.r))
    }
}

/// The paper's default maintenance-heat coefficient (Eqs. 23-25): `c_h0 = A_rel²` with
/// `A_rel` taken from the one parameter that sets the curvature of the closure.
///
/// * Gearing, `kappa > 0`: `(kappa / (1 - kappa))²`, Eq. (25)'s `A_rel²` at `R_PDE = 0`
///   (0.0625 for the median piglet's `kappa = 0.2`, whatever its `R_PDE`). `R_PDE` still
///   enters `h_0` through `l_M,max` (Eq. 15), so `h_0 = c_h0 · F_M,0 · l_M,max` is the
///   paper's 0.2704 W for `gearing-median-piglet.json`.
/// * Equilibrium (C.1), and gearing at `kappa = 0`, whose steady states are the same:
///   `(R_PDE / (1 - R_PDE))²`, because there `A_rel = R_PDE / (1 - R_PDE)` (Eq. 13 at
///   `kappa = 0`) and `R_PDE` is the curvature (0.0625 for `R_PDE = 0.2`).
pub fn default_c_h0(closure: Closure, r_pde: f64) -> f64 {
    let a_rel = match closure {
        Closure::Gearing { kappa } if kappa > 0.0 => kappa / (1.0 - kappa),
        _ => r_pde / (1.0 - r_pde),
    };
    a_rel * a_rel
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. (25) at R_PDE = 0 under gearing, whatever the muscle's R_PDE; A_rel² at
    /// kappa = 0 under C.1 (issue 14: one muscle, one maintenance heat).
    #[test]
    fn default_c_h0_follows_the_curvature_parameter() {
        let g = Closure::Gearing { kappa: 0.2 };
        assert_eq!(default_c_h0(g, 0.01), 0.0625);
        assert_eq!(default_c_h0(g, 0.3), 0.0625);
        assert!((default_c_h0(Closure::Equilibrium, 0.2) - 0.0625).abs() < 1e-15);
        assert!((default_c_h0(Closure::Equilibrium, 0.01) - (0.01f64 / 0.99).powi(2)).abs() < 1e-18);
        assert_eq!(default_c_h0(Closure::Gearing { kappa: 0.0 }, 0.2), default_c_h0(Closure::Equilibrium, 0.2));
        // The median piglet under gearing: h_0 = c_h0 F_M,0 l_M,max(R_PDE = 0.01) = 0.2704 W.
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.01, kappa: 0.2 };
        let h0 = p.maintenance_heat(default_c_h0(g, 0.01), 30.0);
        assert!((h0 - 0.2704).abs() < 5e-5, "{h0}");
        // Under C.1 at R_PDE = 0.2: 0.0625 · 30 N · 0.15 m/s.
        let p = HillParams { r_pde: 0.2, kappa: 0.0, ..p };
        assert!((p.maintenance_heat(default_c_h0(Closure::Equilibrium, 0.2), 30.0) - 0.28125).abs() < 1e-12);
    }
}

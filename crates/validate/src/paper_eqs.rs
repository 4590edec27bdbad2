//! The paper's steady-state relations written out again, on purpose apart from
//! `sedof_core::analytic` (which the gearing closure itself runs on), so that a slip in
//! either shows up as a disagreement.
//!
//! * Eq. (4): `d_PDE(F) = D_PDE,max · (R_PDE + (1 - R_PDE) · F / F_AE,max)`.
//! * Eq. (13): `A = R_PDE / ((1 - R_PDE)(1 - kappa)) · F_AE,max + kappa / (1 - kappa) · F_M,0`.
//! * Eq. (14): `B = F_AE,max / (D_PDE,max (1 - R_PDE)(1 - kappa))`.
//! * Eq. (10) solved for the velocity, `dl_M/dt = -B (F_M,0 - F_M) / (F_M + A)`, which is
//!   Eq. (11) with Eqs. (13)-(14) substituted; `analytic.rs` evaluates Eq. (11) in its
//!   damping form `(F_M - F_M,0) / ((1 - kappa) d_PDE(F_M) + kappa d_PDE(F_M,0))` instead.
//!
//! The equilibrium closure (Eq. C.1) has `dl_SE/dt = 0` at a steady state, so its steady
//! states obey the same relations at `kappa = 0`.

/// The nominal muscle of a check, as the paper states it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperMuscle {
    /// `F_AE,max` in N.
    pub f_ae_max: f64,
    /// `D_PDE,max` in N·s/m.
    pub d_pde_max: f64,
    /// `R_PDE`, dimensionless.
    pub r_pde: f64,
    /// The kappa of Eqs. (13)-(14): the gearing ratio, or 0 for the equilibrium closure.
    pub kappa: f64,
}

impl PaperMuscle {
    /// Eq. (4) in N·s/m.
    pub fn damping(&self, f: f64) -> f64 {
        self.d_pde_max * (self.r_pde + (1.0 - self.r_pde) * f / self.f_ae_max)
    }

    /// Eq. (13) in N.
    pub fn hill_a(&self, f_m0: f64) -> f64 {
        let one_minus_k = 1.0 - self.kappa;
        self.r_pde * self.f_ae_max / ((1.0 - self.r_pde) * one_minus_k) + self.kappa * f_m0 / one_minus_k
    }

    /// Eq. (14) in m/s.
    pub fn hill_b(&self) -> f64 {
        self.f_ae_max / (self.d_pde_max * (1.0 - self.r_pde) * (1.0 - self.kappa))
    }

    /// Steady `dl_M/dt` in m/s at load `f` (Eq. 10 solved for the velocity).
    pub fn steady_velocity(&self, f: f64, f_m0: f64) -> f64 {
        -self.hill_b() * (f_m0 - f) / (f + self.hill_a(f_m0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The damping form of Eq. (11) and the hyperbola form agree (they are the same
    /// algebra; a slip in one of the two write-ups would break this).
    #[test]
    fn hyperbola_form_equals_damping_form_of_eq_11() {
        for (r, kappa) in [(0.01, 0.0), (0.2, 0.0), (0.01, 0.2), (0.0, 0.09), (0.3, 0.29)] {
            let m = PaperMuscle { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: r, kappa };
            for f in [0.5, 3.0, 15.0, 29.0] {
                let damping_form = (f - 30.0) / ((1.0 - kappa) * m.damping(f) + kappa * m.damping(30.0));
                let v = m.steady_velocity(f, 30.0);
                assert!(
                    ((v - damping_form) / damping_form).abs() < 1e-13,
                    "R {r} kappa {kappa} F {f}: {v} vs {damping_form}"
                );
            }
        }
    }

    /// Section 3.1 median muscle at R_PDE = 0: l_M,max = B / A · F_M,0 = 0.15 m/s.
    #[test]
    fn section_3_1_speed() {
        let m = PaperMuscle { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.0, kappa: 0.2 };
        assert!((m.hill_b() / m.hill_a(30.0) * 30.0 - 0.15).abs() < 1e-15);
        assert!((m.steady_velocity(0.0, 30.0) + 0.15).abs() < 1e-15);
    }
}

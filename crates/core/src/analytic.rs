//! The paper's closed forms: the gearing-closure hyperbola and its energetics.
//!
//! With `d_PDE(F) = D_PDE,max · ((1 - R_PDE) · F / F_AE,max + R_PDE)` (Eq. 4) and a fixed
//! gearing ratio `kappa` (Eq. 8), the force equilibrium becomes Eq. (9), linear in `F_M`
//! for a given velocity and solved for the velocity by Eq. (11). It is Hill's hyperbola
//! `(F_M + A) · dl_M/dt = -B · (F_M,0 - F_M)` (Eq. 10) with
//!
//! * `A = R/((1-R)(1-kappa)) · F_AE,max + kappa/(1-kappa) · F_M,0` (Eq. 13),
//! * `B = F_AE,max / (D_PDE,max · (1-R) · (1-kappa))` (Eq. 14),
//! * `l_M,max = B / A · F_M,0` (Eq. 15).
//!
//! Energetics (Section 3.2): shortening heat `h = d_PDE(F_M) · ((1-kappa) · dl_M/dt)²`,
//! maintenance heat `h_0 = c_h0 · F_M,0 · l_M,max` (Eq. 22; a muscle's default `c_h0` is
//! [`crate::model::default_c_h0`], Eqs. 23-25), enthalpy rate `H = -F_M · dl_M/dt + h + h_0` (Eq. 20) and
//! efficiency `eps = -F_M · dl_M/dt / H` (Eq. 21).
//!
//! The equilibrium closure's steady states obey the same relations at `kappa = 0`.

/// The four parameters that shape the hyperbola (the fifth, `F_M,0`, is an argument).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HillParams {
    /// `F_AE,max` in N.
    pub f_ae_max: f64,
    /// `D_PDE,max` in N·s/m.
    pub d_pde_max: f64,
    /// `R_PDE`, dimensionless, in [0, 1).
    pub r_pde: f64,
    /// Gearing ratio `kappa`, dimensionless, in [0, 1).
    pub kappa: f64,
}

impl HillParams {
    /// `d_PDE(F)` in N·s/m (Eq. 4).
    pub fn d_pde(&self, f: f64) -> f64 {
        self.d_pde_max * ((1.0 - self.r_pde) * f / self.f_ae_max + self.r_pde)
    }

    /// Hill's `A` in N (Eq. 13).
    pub fn a(&self, f_m0: f64) -> f64 {
        let (r, k) = (self.r_pde, self.kappa);
        r / ((1.0 - r) * (1.0 - k)) * self.f_ae_max + k / (1.0 - k) * f_m0
    }

    /// Hill's `B` in m/s (Eq. 14).
    pub fn b(&self) -> f64 {
        self.f_ae_max / (self.d_pde_max * (1.0 - self.r_pde) * (1.0 - self.kappa))
    }

    /// `A_rel = A / F_M,0` (dimensionless).
    pub fn a_rel(&self, f_m0: f64) -> f64 {
        self.a(f_m0) / f_m0
    }

    /// Maximum shortening speed `l_M,max = B / A · F_M,0` in m/s, positive (Eq. 15).
    pub fn v_max(&self, f_m0: f64) -> f64 {
        self.b() / self.a(f_m0) * f_m0
    }

    /// Contraction velocity `dl_M/dt` in m/s for a muscle force `f_m` (Eq. 11).
    pub fn velocity(&self, f_m: f64, f_m0: f64) -> f64 {
        let k = self.kappa;
        (f_m - f_m0) / ((1.0 - k) * self.d_pde(f_m) + k * self.d_pde(f_m0))
    }

    /// Muscle force in N for a contraction velocity `v` (Eq. 9 solved for `F_M`), or
    /// `None` at and beyond the lengthening asymptote `v >= B`, where no finite force
    /// satisfies Eq. (9).
    pub fn force(&self, v: f64, f_m0: f64) -> Option<f64> {
        let k = self.kappa;
        let slope = self.d_pde_max * (1.0 - self.r_pde) / self.f_ae_max;
        let offset = self.d_pde_max * self.r_pde;
        let denominator = 1.0 - v * (1.0 - k) * slope;
        if denominator <= 0.0 {
            return None;
        }
        Some((f_m0 + v * (1.0 - k) * offset + v * k * self.d_pde(f_m0)) / denominator)
    }

    /// Active-element force `F_AE = F_M,0 + d_PDE(F_M,0) · kappa · dl_M/dt` in N (Eq. 6).
    pub fn f_ae(&self, v: f64, f_m0: f64) -> f64 {
        f_m0 + self.d_pde(f_m0) * self.kappa * v
    }

    /// `A_rel²` at this `F_M,0` and `R_PDE`, Eq. (25) read literally. A muscle's default
    /// maintenance heat takes `A_rel` from its curvature parameter alone instead
    /// ([`crate::model::default_c_h0`]); the two agree at `R_PDE = 0`.
    pub fn c_h0(&self, f_m0: f64) -> f64 {
        let a = self.a_rel(f_m0);
        a * a
    }

    /// Shortening heat rate `h = d_PDE(F_M) · ((1 - kappa) · v)²` in W.
    pub fn shortening_heat(&self, f_m: f64, v: f64) -> f64 {
        let v_ae = (1.0 - self.kappa) * v;
        self.d_pde(f_m) * v_ae * v_ae
    }

    /// Maintenance heat rate `h_0 = c_h0 · F_M,0 · l_M,max` in W (Eq. 22).
    pub fn maintenance_heat(&self, c_h0: f64, f_m0: f64) -> f64 {
        c_h0 * f_m0 * self.v_max(f_m0)
    }

    /// Steady state at force `f_m`: velocity, heat rates, enthalpy rate, efficiency.
    pub fn steady_at_force(&self, f_m: f64, f_m0: f64, c_h0: f64) -> SteadyPoint {
        let v = self.velocity(f_m, f_m0);
        self.steady(f_m, v, f_m0, c_h0)
    }

    /// The same at a given velocity (`None` beyond the lengthening asymptote).
    pub fn steady_at_velocity(&self, v: f64, f_m0: f64, c_h0: f64) -> Option<SteadyPoint> {
        self.force(v, f_m0).map(|f| self.steady(f, v, f_m0, c_h0))
    }

    fn steady(&self, f_m: f64, v: f64, f_m0: f64, c_h0: f64) -> SteadyPoint {
        let h = self.shortening_heat(f_m, v);
        let h0 = self.maintenance_heat(c_h0, f_m0);
        let power = -f_m * v;
        let enthalpy = power + h + h0;
        let efficiency = (v < 0.0 && enthalpy > 0.0).then(|| power / enthalpy);
        SteadyPoint {
            f_m,
            v_m: v,
            f_ae: self.f_ae(v, f_m0),
            v_se: self.kappa * v,
            shortening_heat: h,
            maintenance_heat: h0,
            enthalpy_rate: enthalpy,
            efficiency,
        }
    }
}

/// One point of the steady-state curves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyPoint {
    /// Muscle force in N.
    pub f_m: f64,
    /// `dl_M/dt` in m/s (negative when shortening).
    pub v_m: f64,
    /// Active-element force in N (Eq. 6).
    pub f_ae: f64,
    /// `dl_SE/dt = kappa · dl_M/dt` in m/s.
    pub v_se: f64,
    /// Shortening heat rate `h` in W.
    pub shortening_heat: f64,
    /// Maintenance heat rate `h_0` in W.
    pub maintenance_heat: f64,
    /// Enthalpy rate `H` in W (Eq. 20).
    pub enthalpy_rate: f64,
    /// Mechanical efficiency (Eq. 21) where the muscle shortens, else `None`.
    pub efficiency: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Appendix B / Fig. 5 worked example.
    #[test]
    fn appendix_b_numbers() {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 2200.0, r_pde: 0.0, kappa: 0.09 };
        assert!(rel(p.v_max(30.0), 0.152) < 0.005, "{}", p.v_max(30.0));
        assert!(rel(p.a_rel(30.0), 0.1) < 0.02);
        let v = p.velocity(6.0, 30.0);
        assert!(rel(v, -0.040) < 0.005, "{v}");
        assert!(rel(p.kappa * v, -0.0036) < 0.01);
        assert!(rel(p.f_ae(v, 30.0), 22.0) < 0.005);
    }

    /// Section 3.1 median piglet muscle.
    #[test]
    fn section_3_1_numbers() {
        let mut p = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.0, kappa: 0.2 };
        assert!(rel(p.v_max(30.0), 0.15) < 1e-12);
        assert!(rel(p.a_rel(30.0), 0.25) < 1e-12);
        assert!(rel(p.c_h0(30.0), 0.0625) < 1e-12);
        p.r_pde = 0.01;
        assert!(rel(p.v_max(30.0), 0.144) < 0.005, "{}", p.v_max(30.0));
    }

    #[test]
    fn force_and_velocity_are_inverse_and_on_the_hyperbola() {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.01, kappa: 0.2 };
        let (a, b) = (p.a(30.0), p.b());
        for f in [0.0, 3.0, 12.0, 29.0, 35.0] {
            let v = p.velocity(f, 30.0);
            assert!(((f + a) * v + b * (30.0 - f)).abs() < 1e-12, "Eq. 10 at {f}");
            let back = p.force(v, 30.0).unwrap();
            assert!((back - f).abs() < 1e-9);
        }
        assert!(p.force(b, 30.0).is_none());
    }

    /// Eqs. (23)-(25): with R = 0 and h_0 = A·B, c_h0 = (kappa/(1-kappa))² = A_rel².
    #[test]
    fn maintenance_heat_equalities() {
        for kappa in [0.09, 0.2, 0.29, 0.35] {
            let p = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.0, kappa };
            let c = (kappa / (1.0 - kappa)).powi(2);
            assert!(rel(p.c_h0(30.0), c) < 1e-12);
            let ab = p.a(30.0) * p.b();
            assert!(rel(p.maintenance_heat(c, 30.0), ab) < 1e-12);
        }
    }
}

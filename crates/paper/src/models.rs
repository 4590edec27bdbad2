//! The four shortening-heat models that Fig. 2 of the paper compares, each with the
//! force-velocity hyperbola it implies.
//!
//! All four share Hill's form `(F_M + A) · dl_M/dt = -B · (F_M,0 - F_M)` (Eq. 10), with
//! shortening negative. They differ in the heat `h` released in excess of the
//! maintenance heat `h_0`, so in the enthalpy rate `H = -F_M · dl_M/dt + h + h_0`
//! (Eq. 20) and the efficiency `eps = -F_M · dl_M/dt / H` (Eq. 21):
//!
//! 1. **This model** (gearing closure, Section 3.2): the PDE dissipation
//!    `h = (1 - kappa)² · d_PDE(F_M) · (dl_M/dt)²`; `A`, `B` from Eqs. (13)-(14).
//! 2. **Hill (1938)**: "extra" heat `h = -A · dl_M/dt` with the same `A`, `B`. The excess
//!    enthalpy is then `-(F_M + A) · dl_M/dt = B · (F_M,0 - F_M)`, linear in force.
//! 3. **Winters (1990)**: no SE, the AE always pulls `F_M,0`, and a nonlinear damper
//!    `d_M(v) = (F_M,0 + A) / (B - v)` in parallel gives the same hyperbola,
//!    `F_M = F_M,0 + d_M · dl_M/dt`; `h = d_M · (dl_M/dt)²`, so the excess enthalpy is
//!    `-F_M,0 · dl_M/dt` (paper, legend of Fig. 2).
//! 4. **Hill (1964)**: a load-dependent shortening-heat coefficient
//!    `A(F_M) = alpha_F0 · F_M,0 + alpha_F · F_M`, `h = -A(F_M) · dl_M/dt`, on a
//!    hyperbola with `A' = (alpha_F0 + gamma) / (1 + alpha_F) · F_M,0` and
//!    `B' = B / (1 + alpha_F)`.
//!
//! ## How the Hill (1964) curve is reconstructed
//! The text dump of the paper garbles the legend of Fig. 2 ("alpha_F_M,0 = 0.18,
//! gamma = 0.18, gamma = 0.135, i.e. A' = (alpha_F_M,0 + gamma)/(1 + alpha_F_M)"). We read
//! it as `alpha_F0 = 0.16`, `alpha_F = 0.18`, `gamma = 0.135`, for two reasons:
//! (a) Hill (1964, Proc. R. Soc. B 159: 297-318; as summarised by McMahon 1984,
//! *Muscles, Reflexes, and Locomotion*, ch. 1) reported the shortening-heat coefficient
//! of frog sartorius as `alpha = 0.16 · P_0 + 0.18 · P`; (b) only with `0.16` does the
//! legend's own formula give `A' = (0.16 + 0.135) / 1.18 = 0.2500`, the `A = 1/4` that
//! the legend says these values approximate (with 0.18 it would be 0.267).
//! The hyperbola `(F_M + A(F_M) + gamma · F_M,0) · (-dl_M/dt) = B · (F_M,0 - F_M)` is the
//! reading of "with B after Eq. (14)" and "A(F_M) = alpha_F0 · F_M,0 + alpha_F · F_M" that
//! reproduces both stated consequences: curvature `A' = 1/4` and an effective `B`
//! (hence `l_M,max`) reduced by `1 + alpha_F` (legend: "the effective B and therefore
//! l_M,max are reduced"). It also reproduces the fall of the excess enthalpy rate at
//! high speeds that Hill (1964) reported (paper, Introduction). This is a
//! reconstruction, not a transcription: `docs/paper.md` says so next to the figure.

use sedof_core::analytic::HillParams;

/// Hill (1964): the load-independent part of the shortening-heat coefficient, per `F_M,0`.
pub const HILL_1964_ALPHA_F0: f64 = 0.16;
/// Hill (1964): the load-dependent part of the shortening-heat coefficient, per `F_M`.
pub const HILL_1964_ALPHA_F: f64 = 0.18;
/// Hill (1964) as used in the paper's Fig. 2: the extra curvature term, per `F_M,0`.
pub const HILL_1964_GAMMA: f64 = 0.135;

/// A shortening-heat model with its force-velocity hyperbola.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeatModel {
    /// The paper's model under the gearing closure (Eqs. 9-14, Section 3.2).
    ThisModel(HillParams),
    /// Hill (1938): `h = -A · dl_M/dt`.
    Hill1938 {
        /// Hill's `A` in N.
        a: f64,
        /// Hill's `B` in m/s.
        b: f64,
    },
    /// Winters (1990): nonlinear damper `d_M = (F_M,0 + A) / (B - dl_M/dt)`.
    Winters1990 {
        /// Hill's `A` in N.
        a: f64,
        /// Hill's `B` in m/s.
        b: f64,
    },
    /// Hill (1964): `h = -(alpha_F0 · F_M,0 + alpha_F · F_M) · dl_M/dt`.
    Hill1964 {
        /// `alpha_F0`, dimensionless.
        alpha_f0: f64,
        /// `alpha_F`, dimensionless.
        alpha_f: f64,
        /// `gamma`, dimensionless.
        gamma: f64,
        /// `B` of Eq. (14) in m/s (the effective one is `B / (1 + alpha_F)`).
        b: f64,
    },
}

/// One steady point of a heat model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatPoint {
    /// Muscle force in N.
    pub f_m: f64,
    /// `dl_M/dt` in m/s (negative when shortening).
    pub v_m: f64,
    /// Shortening heat rate `h` in W.
    pub h: f64,
    /// Enthalpy rate in excess of maintenance heat, `-F_M · dl_M/dt + h`, in W.
    pub enthalpy_excess: f64,
    /// Enthalpy rate `H` (Eq. 20) in W.
    pub enthalpy: f64,
    /// Efficiency (Eq. 21) where the muscle shortens and does work, else `None`.
    pub efficiency: Option<f64>,
}

impl HeatModel {
    /// The Hill (1938) comparison model with the `A`, `B` of `p` at `f_m0`.
    pub fn hill_1938(p: &HillParams, f_m0: f64) -> Self {
        HeatModel::Hill1938 { a: p.a(f_m0), b: p.b() }
    }

    /// The Winters (1990) comparison model with the `A`, `B` of `p` at `f_m0`.
    pub fn winters_1990(p: &HillParams, f_m0: f64) -> Self {
        HeatModel::Winters1990 { a: p.a(f_m0), b: p.b() }
    }

    /// The Hill (1964) comparison model with the `B` of `p` (Eq. 14) and the
    /// reconstructed coefficients.
    pub fn hill_1964(p: &HillParams) -> Self {
        HeatModel::Hill1964 {
            alpha_f0: HILL_1964_ALPHA_F0,
            alpha_f: HILL_1964_ALPHA_F,
            gamma: HILL_1964_GAMMA,
            b: p.b(),
        }
    }

    /// The hyperbola's `(A in N, B in m/s)` at isometric force `f_m0`.
    pub fn hyperbola(&self, f_m0: f64) -> (f64, f64) {
        match *self {
            HeatModel::ThisModel(p) => (p.a(f_m0), p.b()),
            HeatModel::Hill1938 { a, b } | HeatModel::Winters1990 { a, b } => (a, b),
            HeatModel::Hill1964 { alpha_f0, alpha_f, gamma, b } => {
                ((alpha_f0 + gamma) / (1.0 + alpha_f) * f_m0, b / (1.0 + alpha_f))
            }
        }
    }

    /// Maximum shortening speed `B / A · F_M,0` in m/s (positive).
    pub fn v_max(&self, f_m0: f64) -> f64 {
        let (a, b) = self.hyperbola(f_m0);
        b / a * f_m0
    }

    /// `dl_M/dt` in m/s at force `f_m` (Eq. 10 solved for the velocity; Eq. 11 for
    /// this model).
    pub fn velocity(&self, f_m: f64, f_m0: f64) -> f64 {
        match self {
            HeatModel::ThisModel(p) => p.velocity(f_m, f_m0),
            _ => {
                let (a, b) = self.hyperbola(f_m0);
                b * (f_m - f_m0) / (f_m + a)
            }
        }
    }

    /// Force in N at velocity `v` (Eq. 10 solved for the force), `None` at and beyond
    /// the lengthening asymptote `v >= B`.
    pub fn force(&self, v: f64, f_m0: f64) -> Option<f64> {
        match self {
            HeatModel::ThisModel(p) => p.force(v, f_m0),
            _ => {
                let (a, b) = self.hyperbola(f_m0);
                (v < b).then(|| (b * f_m0 + a * v) / (b - v))
            }
        }
    }

    /// Shortening heat rate `h` in W at force `f_m` and velocity `v`.
    pub fn shortening_heat(&self, f_m: f64, v: f64, f_m0: f64) -> f64 {
        match *self {
            HeatModel::ThisModel(p) => p.shortening_heat(f_m, v),
            HeatModel::Hill1938 { a, .. } => -a * v,
            HeatModel::Winters1990 { a, b } => (f_m0 + a) / (b - v) * v * v,
            HeatModel::Hill1964 { alpha_f0, alpha_f, .. } => -(alpha_f0 * f_m0 + alpha_f * f_m) * v,
        }
    }

    /// The steady point at force `f_m` with maintenance heat rate `h0` (W).
    pub fn at_force(&self, f_m: f64, f_m0: f64, h0: f64) -> HeatPoint {
        self.point(f_m, self.velocity(f_m, f_m0), f_m0, h0)
    }

    /// The steady point at velocity `v`, `None` where the model has no force or the
    /// force would be negative (beyond its own `l_M,max`).
    pub fn at_velocity(&self, v: f64, f_m0: f64, h0: f64) -> Option<HeatPoint> {
        self.force(v, f_m0).filter(|f| *f >= 0.0).map(|f| self.point(f, v, f_m0, h0))
    }

    fn point(&self, f_m: f64, v: f64, f_m0: f64, h0: f64) -> HeatPoint {
        let h = self.shortening_heat(f_m, v, f_m0);
        let power = -f_m * v;
        let enthalpy_excess = power + h;
        let enthalpy = enthalpy_excess + h0;
        // Eq. (21) is defined for concentric work only (the paper's Section 3.2); at
        // `v = 0` it takes its limit 0 (no work, `H = h_0 > 0`), so the curves reach the
        // isometric point instead of stopping one grid step short of it.
        let efficiency = (v <= 0.0 && power >= 0.0 && enthalpy > 0.0).then(|| power / enthalpy);
        HeatPoint { f_m, v_m: v, h, enthalpy_excess, enthalpy, efficiency }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn median(r_pde: f64) -> HillParams {
        HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde, kappa: 0.2 }
    }

    #[test]
    fn every_model_lies_on_its_own_hyperbola_and_force_inverts_velocity() {
        let p = median(0.01);
        for m in [
            HeatModel::ThisModel(p),
            HeatModel::hill_1938(&p, 30.0),
            HeatModel::winters_1990(&p, 30.0),
            HeatModel::hill_1964(&p),
        ] {
            let (a, b) = m.hyperbola(30.0);
            for f in [0.0, 3.0, 15.0, 29.0] {
                let v = m.velocity(f, 30.0);
                assert!(((f + a) * v + b * (30.0 - f)).abs() < 1e-12, "{m:?} at {f}");
                assert!((m.force(v, 30.0).unwrap() - f).abs() < 1e-9);
            }
            assert!((m.velocity(0.0, 30.0) + m.v_max(30.0)).abs() < 1e-15);
        }
    }

    /// Winters (1990): F_M = F_M,0 + d_M · v reproduces the hyperbola, and the excess
    /// enthalpy is -F_M,0 · v (legend of Fig. 2).
    #[test]
    fn winters_damper_gives_the_same_hyperbola_and_excess_enthalpy_f0_v() {
        let p = median(0.01);
        let w = HeatModel::winters_1990(&p, 30.0);
        let HeatModel::Winters1990 { a, b } = w else { unreachable!() };
        for v in [-0.14, -0.1, -0.05, -0.01] {
            let d_m = (30.0 + a) / (b - v);
            let f = w.force(v, 30.0).unwrap();
            assert!((30.0 + d_m * v - f).abs() < 1e-12);
            let pt = w.at_velocity(v, 30.0, 0.0).unwrap();
            assert!((pt.enthalpy_excess + 30.0 * v).abs() < 1e-12);
        }
    }

    /// Hill (1938): the excess enthalpy B · (F_M,0 - F_M) is linear in force.
    #[test]
    fn hill_1938_excess_enthalpy_is_linear_in_force() {
        let p = median(0.01);
        let m = HeatModel::hill_1938(&p, 30.0);
        for f in [1.0, 10.0, 25.0] {
            let pt = m.at_force(f, 30.0, 0.0);
            assert!((pt.enthalpy_excess - p.b() * (30.0 - f)).abs() < 1e-12);
        }
    }

    /// The reconstructed Hill (1964) coefficients give A' = 1/4 and B' = B / 1.18.
    #[test]
    fn hill_1964_reconstruction_gives_a_quarter_curvature_and_reduced_b() {
        let p = median(0.01);
        let m = HeatModel::hill_1964(&p);
        let (a, b) = m.hyperbola(30.0);
        assert!((a / 30.0 - 0.25).abs() < 1e-12, "{}", a / 30.0);
        assert!((b - p.b() / 1.18).abs() < 1e-15);
        assert!(m.v_max(30.0) < HeatModel::ThisModel(p).v_max(30.0));
    }
}

//! The damping and closure laws over `R` ([`Lifted`]'s methods): Eq. (4)'s slope, the
//! serial damper's coefficient, the bounded eccentric branch, and the gearing closure's
//! Eqs. (6), (9) and (11) as `crate::analytic::HillParams` computes them, with the same
//! operations in the same order.

use super::lifted::Lifted;
use super::real::Real;

impl<R: Real> Lifted<'_, R> {
    /// `d d_PDE / dF` (the constant slope of Eq. 4), as `ParallelDamper::slope`.
    #[inline(always)]
    pub fn pde_slope(&self) -> R {
        self.d_max * self.r.rsub(1.0) / self.f_ae_max
    }

    /// The serial damper's coefficient `d_SE(F_AE)` (`SerialDamper::coefficient`).
    #[inline(always)]
    pub fn d_se(&self, (d_max, r): (R, R), f_ae: R) -> R {
        d_max * (r.rsub(1.0) * f_ae / self.f_ae_max + r)
    }

    /// `(dl_AE/dt, damping)` of the AE-PDE branch carrying `g` at isometric force `f0`:
    /// Eq. (4) while `g <= f0`, the bounded eccentric law above
    /// (`EccentricDamping::ae_velocity`).
    #[inline(always)]
    pub fn ae_velocity(&self, (force_ratio, slope_ratio, floor): (R, R, R), g: R, f0: R) -> (R, R) {
        let z = R::cst(0.0);
        if g.re() > f0.re() {
            let span = (force_ratio - 1.0) * f0;
            let d =
                if (g - f0).re() < span.re() { slope_ratio * self.d_pde(f0) * ((g - f0) / span).rsub(1.0) } else { z };
            // The floor of `EccentricDamping::floor_at`, 1 / ((1 - a) / d_PDE(G) + a / d_1).
            let a = (f0 / self.f_ae_max).min(R::cst(1.0));
            let d = d.max(R::cst(1.0) / (a.rsub(1.0) / self.d_pde(g) + a / floor));
            ((g - f0) / d, d)
        } else {
            let d = self.d_pde(g.max(z));
            ((g - f0) / d, d)
        }
    }

    /// Eq. (11): `dl_M/dt` at the AE-PDE force `g` (`HillParams::velocity`).
    #[inline(always)]
    pub fn hill_velocity(&self, kappa: R, g: R, f_m0: R) -> R {
        (g - f_m0) / (kappa.rsub(1.0) * self.d_pde(g) + kappa * self.d_pde(f_m0))
    }

    /// Eq. (9) solved for the force at `dl_M/dt = v` (`HillParams::force`); NaN at and
    /// beyond the lengthening asymptote.
    #[inline(always)]
    pub fn hill_force(&self, kappa: R, v: R, f_m0: R) -> R {
        let slope = self.d_max * self.r.rsub(1.0) / self.f_ae_max;
        let offset = self.d_max * self.r;
        let denominator = (v * kappa.rsub(1.0) * slope).rsub(1.0);
        if denominator.re() <= 0.0 {
            return R::cst(f64::NAN);
        }
        (f_m0 + v * kappa.rsub(1.0) * offset + v * kappa * self.d_pde(f_m0)) / denominator
    }

    /// Eq. (6): `F_AE = F_M,0 + d_PDE(F_M,0) · kappa · dl_M/dt` (`HillParams::f_ae`).
    #[inline(always)]
    pub fn hill_f_ae(&self, kappa: R, v: R, f_m0: R) -> R {
        f_m0 + self.d_pde(f_m0) * kappa * v
    }
}

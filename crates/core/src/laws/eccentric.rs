//! The bounded eccentric branch (issue 22): a damping law for the PDE while the AE
//! lengthens (`dl_AE/dt > 0`), after the eccentric contractile element of Haeufle et al.
//! (2014), whose parameters `F_e` (eccentric force ratio, 1.5) and `S_e` (slope ratio at
//! `v = 0`, 2) they take from van Soest & Bobbert (1993).
//!
//! With `G` the force of the AE-PDE branch and `F_0 = F_AE` the isometric force, the
//! lengthening branch uses
//!
//! ```text
//! d_ecc(G) = max(S_e · d_PDE(F_0) · (1 - (G - F_0) / ((F_e - 1) · F_0)), d_floor)
//! ```
//!
//! so that the steady force of a lengthening AE at speed `v > 0` follows the hyperbola
//! `G(v) = F_0 · (1 + c · F_e · v) / (1 + c · v)`, `c = S_e · d_PDE(F_0) / ((F_e - 1) · F_0)`,
//! which starts at `F_0` with `S_e` times the concentric slope `d_PDE(F_0)` (Eq. 4) and
//! tends to `F_e · F_0`: the force stays finite at every speed. Above
//! `G* = F_e · F_0 - d_floor / c` the floor `d_floor` takes over and `G = F_0 + d_floor · v`
//! (a slight rise beyond the plateau that keeps the right-hand side finite when a
//! transient pulls harder than `F_e · F_0`). `docs/model.md` derives both.

use super::ParallelDamper;

/// Eccentric damping parameters (checked: `force_ratio > 1`, `slope_ratio > 0`,
/// `floor > 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EccentricDamping {
    /// `F_e`: the plateau of the lengthening force over the isometric force (> 1).
    pub force_ratio: f64,
    /// `S_e`: slope of the force-velocity curve just above `v = 0` over the slope just
    /// below it (> 0).
    pub slope_ratio: f64,
    /// `d_floor` in N·s/m: the least damping of a lengthening AE.
    pub floor: f64,
}

impl EccentricDamping {
    /// `c = S_e · d_PDE(F_0) / ((F_e - 1) · F_0)` in 1/(m/s) (infinite at `F_0 = 0`).
    fn c(&self, pde: &ParallelDamper, f0: f64) -> f64 {
        self.slope_ratio * pde.coefficient(f0) / ((self.force_ratio - 1.0) * f0)
    }

    /// `d_ecc(G)` in N·s/m for the branch force `g > f0` and the isometric force `f0 >= 0`.
    #[inline]
    pub fn coefficient(&self, pde: &ParallelDamper, g: f64, f0: f64) -> f64 {
        let span = (self.force_ratio - 1.0) * f0;
        let d = if g - f0 < span { self.slope_ratio * pde.coefficient(f0) * (1.0 - (g - f0) / span) } else { 0.0 };
        d.max(self.floor)
    }

    /// `dl_AE/dt` in m/s of the AE-PDE branch carrying `g` at isometric force `f0`: Eq. (4)'s
    /// damper while `g <= f0` (shortening or isometric), the eccentric law above.
    #[inline]
    pub fn ae_velocity(&self, pde: &ParallelDamper, g: f64, f0: f64) -> (f64, f64) {
        if g > f0 {
            let d = self.coefficient(pde, g, f0);
            ((g - f0) / d, d)
        } else {
            let d = pde.coefficient(g.max(0.0));
            ((g - f0) / d, d)
        }
    }

    /// The closed-form steady force `G(v)` of a lengthening AE (`v > 0`) at isometric force
    /// `f0 > 0`: the hyperbola up to the speed where the floor takes over, then
    /// `f0 + d_floor · v`.
    pub fn steady_force(&self, pde: &ParallelDamper, v: f64, f0: f64) -> f64 {
        let c = self.c(pde, f0);
        let g_star = self.force_ratio * f0 - self.floor / c;
        let v_star = ((g_star - f0) / self.floor).max(0.0);
        if v <= v_star {
            f0 * (1.0 + c * self.force_ratio * v) / (1.0 + c * v)
        } else {
            f0 + self.floor * v
        }
    }

    /// The speed in m/s above which the floor sets the steady force (0 when the floor
    /// exceeds `S_e · d_PDE(F_0)`).
    pub fn floor_speed(&self, pde: &ParallelDamper, f0: f64) -> f64 {
        let c = self.c(pde, f0);
        ((self.force_ratio * f0 - self.floor / c - f0) / self.floor).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PDE: ParallelDamper = ParallelDamper { d_max: 1000.0, r: 0.2, f_max: 30.0 };
    const ECC: EccentricDamping = EccentricDamping { force_ratio: 1.5, slope_ratio: 2.0, floor: 1.0 };

    /// Haeufle et al. (2014), eccentric CE at full activation on the plateau (q·F_isom = 1),
    /// written in their own variables: `F = F_max ((1 + A_e) / (1 - v / (l_opt B_e)) - A_e)`,
    /// `A_e = -F_e`, `B_e = B_rel (1 - F_e) / (S_e (1 + A_rel))`. Their concentric `A_rel`
    /// and `l_opt B_rel` are the C.1 curve's (`A_rel = R/(1-R)`, `B = F_max/(D (1-R))`).
    fn haeufle(v: f64) -> f64 {
        let (f_max, f_e, s_e) = (30.0, 1.5, 2.0);
        let a_rel = PDE.r / (1.0 - PDE.r);
        let b = f_max / (PDE.d_max * (1.0 - PDE.r));
        let a_e = -f_e;
        let b_e = b * (1.0 - f_e) / (s_e * (1.0 + a_rel));
        f_max * ((1.0 + a_e) / (1.0 - v / b_e) - a_e)
    }

    #[test]
    fn the_steady_curve_is_haeufles_eccentric_hyperbola() {
        assert!((a_rel_of_pde() - 0.25).abs() < 1e-15, "Haeufle's A_rel,0 = 0.25 is R_PDE = 0.2");
        for v in [1e-4, 1e-3, 0.0075, 0.03, 0.075, 0.15, 0.6, 3.0] {
            let ours = ECC.steady_force(&PDE, v, 30.0);
            assert!((ours - haeufle(v)).abs() < 1e-9 * 30.0, "v = {v}: {ours} vs {}", haeufle(v));
        }
        // Haeufle's numbers: the plateau 1.5 F_0, reached to 3 % at half of l_M,max (0.075 m/s).
        assert!((ECC.steady_force(&PDE, 0.075, 30.0) / 30.0 - 1.4545).abs() < 1e-4);
        assert!((ECC.steady_force(&PDE, 3.0, 30.0) / 30.0 - 1.5).abs() < 2e-3);
    }

    fn a_rel_of_pde() -> f64 {
        PDE.r / (1.0 - PDE.r)
    }

    #[test]
    fn steady_force_solves_the_damper_law_and_is_continuous() {
        for f0 in [30.0, 12.0] {
            for v in [1e-6, 0.01, 0.1, 1.0, 20.0, 100.0] {
                let g = ECC.steady_force(&PDE, v, f0);
                let (back, _) = ECC.ae_velocity(&PDE, g, f0);
                assert!((back - v).abs() < 1e-9 * v.max(1.0), "f0 {f0} v {v}: {back}");
            }
            // Continuous through v = 0 and at the floor speed; slope ratio S_e at v = 0.
            let h = 1e-7;
            let up = (ECC.steady_force(&PDE, h, f0) - f0) / h;
            let (v_down, _) = ECC.ae_velocity(&PDE, f0 - 1e-6, f0);
            let down = 1e-6 / -v_down;
            assert!((up / down - 2.0).abs() < 1e-4, "{}", up / down);
            let vs = ECC.floor_speed(&PDE, f0);
            assert!(vs > 0.0);
            let (a, b) =
                (ECC.steady_force(&PDE, vs * (1.0 - 1e-12), f0), ECC.steady_force(&PDE, vs * (1.0 + 1e-12), f0));
            assert!((a - b).abs() < 1e-6, "{a} {b}");
        }
    }

    #[test]
    fn a_passive_ae_lengthens_against_the_floor() {
        let (v, d) = ECC.ae_velocity(&PDE, 2.0, 0.0);
        assert_eq!(d, 1.0);
        assert_eq!(v, 2.0);
        // Shortening side: Eq. (4) unchanged.
        let (v, d) = ECC.ae_velocity(&PDE, 20.0, 30.0);
        assert_eq!(d, PDE.coefficient(20.0));
        assert_eq!(v, -10.0 / PDE.coefficient(20.0));
    }
}

//! The bounded eccentric branch (issue 22): a damping law for the PDE while the AE
//! lengthens (`dl_AE/dt > 0`), after the eccentric contractile element of Haeufle et al.
//! (2014), whose parameters `F_e` (eccentric force ratio, 1.5) and `S_e` (slope ratio at
//! `v = 0`, 2) they take from van Soest & Bobbert (1993); Katz (1939) measured about 1.8
//! and 6 (`scenarios/eccentric-katz.json`).
//!
//! With `G` the force of the AE-PDE branch and `F_0 = F_AE` the isometric force, the
//! lengthening branch uses
//!
//! ```text
//! d_ecc(G) = max(S_e · d_PDE(F_0) · (1 - (G - F_0) / ((F_e - 1) · F_0)), d_floor(G))
//! 1 / d_floor(G) = (1 - a) / d_PDE(G) + a / d_1,   a = min(F_0 / F_AE,max, 1)
//! ```
//!
//! so that the steady force of a lengthening AE at speed `v > 0` follows the hyperbola
//! `G(v) = F_0 · (1 + c · F_e · v) / (1 + c · v)`, `c = S_e · d_PDE(F_0) / ((F_e - 1) · F_0)`,
//! which starts at `F_0` with `S_e` times the concentric slope `d_PDE(F_0)` (Eq. 4) and
//! tends to `F_e · F_0`: the force stays finite at every speed.
//!
//! The floor `d_floor` (issue 35) blends, in series, the damper of the model without the
//! branch, Eq. (4) at the branch force (`d_PDE(G) >= R_PDE · D_PDE,max`), and the least
//! damping `d_1` of the fully active AE. A passive AE (`F_0 = 0`) lengthens exactly as
//! without the branch; from a few per cent of activation on `d_1` dominates, and above
//! the force where the floor takes over the curve rises only slowly beyond the plateau (a
//! regularisation that keeps the right-hand side finite when a transient pulls harder
//! than `F_e · F_0`). `docs/model.md` derives both parts.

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

    /// Where the two shape parameters come from, read off their values: van Soest &
    /// Bobbert's (1993) `F_e = 1.5`, `S_e = 2` (Haeufle et al. 2014's defaults), Katz's
    /// (1939) `1.8` and `6`, or neither (the scenario's own).
    pub fn source(&self) -> &'static str {
        match (self.force_ratio, self.slope_ratio) {
            (1.5, 2.0) => "van Soest & Bobbert 1993, as in Haeufle et al. 2014",
            (1.8, 6.0) => "Katz 1939",
            _ => "the scenario's own values",
        }
    }

    /// The activation weight `a = min(F_0 / F_AE,max, 1)` of the floor.
    #[inline]
    fn weight(pde: &ParallelDamper, f0: f64) -> f64 {
        (f0 / pde.f_max).min(1.0)
    }

    /// The floor `d_floor(G)` in N·s/m: `1 / ((1 - a) / d_PDE(G) + a / d_1)`, from Eq. (4)'s
    /// `d_PDE(G)` of the passive AE (`F_0 = 0`) to `d_1` of the fully active one.
    #[inline]
    pub fn floor_at(&self, pde: &ParallelDamper, g: f64, f0: f64) -> f64 {
        let a = Self::weight(pde, f0);
        1.0 / ((1.0 - a) / pde.coefficient(g) + a / self.floor)
    }

    /// The hyperbola's damping `S_e · d_PDE(F_0) · (1 - (G - F_0) / span)`, 0 from the
    /// plateau `G = F_e · F_0` on.
    #[inline]
    fn hyperbola(&self, pde: &ParallelDamper, g: f64, f0: f64) -> f64 {
        let span = (self.force_ratio - 1.0) * f0;
        if g - f0 < span {
            self.slope_ratio * pde.coefficient(f0) * (1.0 - (g - f0) / span)
        } else {
            0.0
        }
    }

    /// `d_ecc(G)` in N·s/m for the branch force `g > f0` and the isometric force `f0 >= 0`.
    #[inline]
    pub fn coefficient(&self, pde: &ParallelDamper, g: f64, f0: f64) -> f64 {
        self.hyperbola(pde, g, f0).max(self.floor_at(pde, g, f0))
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
    /// `f0 >= 0`: the hyperbola while its damping exceeds the floor, then the root of
    /// `(G - F_0) / d_floor(G) = v`; infinite where no force reaches `v` (a passive AE at
    /// or beyond `B = 1 / (d d_PDE / dF)`, as without the branch).
    pub fn steady_force(&self, pde: &ParallelDamper, v: f64, f0: f64) -> f64 {
        if f0 > 0.0 {
            let c = self.c(pde, f0);
            let g = f0 * (1.0 + c * self.force_ratio * v) / (1.0 + c * v);
            if self.hyperbola(pde, g, f0) >= self.floor_at(pde, g, f0) {
                return g;
            }
        }
        // With x = G - F_0, P = d_PDE(F_0), s the slope of Eq. (4) and d_1 the floor at
        // full activation: a s x² + ((1 - a) d_1 + a P - v d_1 s) x - v d_1 P = 0.
        let a = Self::weight(pde, f0);
        let (p, s, d1) = (pde.coefficient(f0), pde.slope(), self.floor);
        let (qa, qb, qc) = (a * s, (1.0 - a) * d1 + a * p - v * d1 * s, v * d1 * p);
        let root = (qb * qb + 4.0 * qa * qc).sqrt();
        let x = if qb > 0.0 {
            2.0 * qc / (qb + root)
        } else if qa > 0.0 {
            (root - qb) / (2.0 * qa)
        } else {
            f64::INFINITY
        };
        f0 + x
    }

    /// The speed in m/s above which the floor sets the steady force (0 when the floor
    /// exceeds `S_e · d_PDE(F_0)`, as for a passive AE).
    pub fn floor_speed(&self, pde: &ParallelDamper, f0: f64) -> f64 {
        if f0 <= 0.0 {
            return 0.0;
        }
        // The hyperbola's damping falls and the floor rises with G: one crossing.
        let gap = |g: f64| self.floor_at(pde, g, f0) - self.hyperbola(pde, g, f0);
        if gap(f0) >= 0.0 {
            return 0.0;
        }
        let g = crate::bisect::root_of_increasing(gap, f0, self.force_ratio * f0);
        (g - f0) / self.floor_at(pde, g, f0)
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
        for f0 in [30.0, 12.0, 0.3] {
            for v in [1e-6, 0.01, 0.1, 1.0, 20.0, 100.0] {
                let g = ECC.steady_force(&PDE, v, f0);
                let (back, _) = ECC.ae_velocity(&PDE, g, f0);
                assert!((back - v).abs() < 1e-9 * v.max(1.0), "f0 {f0} v {v}: {back}");
            }
            // Continuous through v = 0 and at the floor speed; slope ratio S_e at v = 0.
            // A step small against 1 / c (c = 2800 s/m at f0 = 0.3 N), where the curve bends.
            let h = 1e-9;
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

    /// Issue 35: the floor is Eq. (4) at the branch force for a passive AE (the model
    /// without the branch) and `d_1` at full activation, and falls in between.
    #[test]
    fn the_floor_runs_from_the_passive_damper_to_d_1() {
        // Passive: Eq. (4) at G, to the last bits but one (1 / (1 / d)).
        for g in [0.5, 2.0, 25.0] {
            let (v, d) = ECC.ae_velocity(&PDE, g, 0.0);
            assert!((d / PDE.coefficient(g) - 1.0).abs() < 4e-16, "{d}");
            assert!((v / (g / PDE.coefficient(g)) - 1.0).abs() < 4e-16, "{v}");
        }
        // Full activation (and beyond, a table f_L > 1): d_1.
        assert_eq!(ECC.floor_at(&PDE, 50.0, 30.0), 1.0);
        assert_eq!(ECC.floor_at(&PDE, 60.0, 36.0), 1.0);
        // Between: harmonic, so 1 % of activation already brings it to about 1/3 of the
        // passive damper (d_PDE(G) ≈ 200 N·s/m, d_1 = 1 N·s/m).
        let d = ECC.floor_at(&PDE, 0.45, 0.3);
        let expected = 1.0 / (0.99 / PDE.coefficient(0.45) + 0.01 / 1.0);
        assert!((d - expected).abs() < 1e-12 && d > 60.0 && d < 70.0, "{d}");
        let mut last = f64::INFINITY;
        for f0 in [0.0, 0.03, 0.3, 3.0, 15.0, 30.0] {
            let d = ECC.floor_at(&PDE, f0 + 0.1, f0);
            assert!(d < last, "f0 {f0}: {d} after {last}");
            last = d;
        }
    }

    /// A passive AE's steady force is the model's without the branch,
    /// `v · d_PDE(0) / (1 - v / B)` with `B = 1 / (d d_PDE / dF)`, and infinite at and
    /// beyond `B`.
    #[test]
    fn a_passive_ae_lengthens_as_without_the_branch() {
        let b = 1.0 / PDE.slope();
        for v in [1e-4, 0.01, 0.5 * b, 0.99 * b] {
            let g = ECC.steady_force(&PDE, v, 0.0);
            let expected = v * PDE.offset() / (1.0 - v / b);
            assert!((g - expected).abs() < 1e-9 * expected, "v {v}: {g} vs {expected}");
        }
        assert_eq!(ECC.steady_force(&PDE, 1.5 * b, 0.0), f64::INFINITY);
        assert_eq!(ECC.floor_speed(&PDE, 0.0), 0.0);
        // Shortening side: Eq. (4) unchanged.
        let (v, d) = ECC.ae_velocity(&PDE, 20.0, 30.0);
        assert_eq!(d, PDE.coefficient(20.0));
        assert_eq!(v, -10.0 / PDE.coefficient(20.0));
    }

    /// At full activation the floor is `d_1` and beyond the floor speed `G = F_0 + d_1 v`
    /// (the law before issue 35, unchanged there).
    #[test]
    fn at_full_activation_the_floor_line_is_f0_plus_d1_v() {
        let vs = ECC.floor_speed(&PDE, 30.0);
        // v* = (F_e F_0 - d_1 / c - F_0) / d_1 with c = S_e D / ((F_e - 1) F_0).
        let c = 2.0 * 1000.0 / (0.5 * 30.0);
        assert!((vs - (45.0 - 1.0 / c - 30.0)).abs() < 1e-9, "{vs}");
        for v in [1.01 * vs, 30.0, 100.0] {
            assert!((ECC.steady_force(&PDE, v, 30.0) - (30.0 + v)).abs() < 1e-9);
        }
    }
}

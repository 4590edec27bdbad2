//! Group `paper`: the numbers the paper prints, from the closed forms of
//! `sedof_core::analytic` (Eqs. 6, 8, 11, 13-15, 25). The paper rounds, so a printed value
//! `x` with its last digit in place `u` is matched within `u / 2` (absolute); exact
//! statements (`A_rel = 1/4`, `c_h0 = A_rel²`, the reduced Fig. 3 form) within a few
//! units of the double-precision rounding (rel 1e-12).

use crate::{Check, Tolerance};
use sedof_core::analytic::HillParams;

const TESTS: &str = "analytic.rs (Eqs. 11, 13-15, 6, 8) against the paper's printed numbers; not the time-domain model";

fn printed(name: &str, printed: f64, half_digit: f64, obtained: f64) -> Check {
    Check {
        group: "paper",
        name: name.into(),
        tests: TESTS,
        expected: printed,
        obtained,
        tolerance: Tolerance::Absolute(half_digit),
    }
}

fn exact(name: String, expected: f64, obtained: f64) -> Check {
    Check { group: "paper", name, tests: TESTS, expected, obtained, tolerance: Tolerance::Relative(1e-12) }
}

/// The rows of the group.
pub fn checks() -> Vec<Check> {
    let mut c = Vec::new();
    let b = HillParams { f_ae_max: 30.0, d_pde_max: 2200.0, r_pde: 0.0, kappa: 0.09 };
    let v6 = b.velocity(6.0, 30.0);
    c.push(printed("App. B: l_M,max (m/s) = 0.152, kappa 0.09, D 2200", 0.152, 5e-4, b.v_max(30.0)));
    c.push(printed("App. B: A_rel = 0.1", 0.1, 5e-2, b.a_rel(30.0)));
    c.push(printed("App. B: dl_M/dt at F_M = 6 N (m/s) = -0.040", -0.040, 5e-4, v6));
    c.push(printed("App. B: dl_SE/dt at F_M = 6 N (m/s) = -0.0036", -0.0036, 5e-5, b.kappa * v6));
    c.push(printed("App. B: F_AE at F_M = 6 N (N) = 22", 22.0, 0.5, b.f_ae(v6, 30.0)));
    let m = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.0, kappa: 0.2 };
    c.push(exact("Sec. 3.1: l_M,max (m/s), R_PDE 0".into(), 0.15, m.v_max(30.0)));
    c.push(exact("Sec. 3.1: A_rel, R_PDE 0".into(), 0.25, m.a_rel(30.0)));
    c.push(exact("Sec. 3.1: c_h0 = A_rel^2 (Eq. 25)".into(), 0.0625, m.c_h0(30.0)));
    let m1 = HillParams { r_pde: 0.01, ..m };
    c.push(printed("Sec. 3.1: l_M,max (m/s) = 0.144, R_PDE 0.01", 0.144, 5e-4, m1.v_max(30.0)));
    // Fig. 3: kappa·D fixed at 198 N s/m (R = 0.01) makes Eq. 15 reduce to
    // l_M,max = F_AE,max / (D (R + kappa (1 - R))), which depends only slightly on kappa
    // (the caption's remark).
    for kappa in [0.09, 0.20, 0.29] {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 198.0 / kappa, r_pde: 0.01, kappa };
        let expected = 30.0 / (p.d_pde_max * (0.01 + kappa * 0.99));
        c.push(exact(format!("Fig. 3: l_M,max (m/s) at kappa {kappa}, kappa*D = 198"), expected, p.v_max(30.0)));
    }
    c
}

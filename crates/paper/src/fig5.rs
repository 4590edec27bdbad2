//! Fig. 5 and Appendix B: the hyperbola `dl_M/dt(F_M)` (Eq. 11), the straight line
//! `F_AE = F_M,0 + d_PDE(F_M,0) · dl_SE/dt` (Eq. 6) with `dl_SE/dt = kappa · dl_M/dt`
//! (Eq. 8), the asymptotes `F_M = -A` and `dl_M/dt = B` (Eqs. 13-14), and the worked
//! example at `F_M = 6 N`.
//!
//! Parameters (Appendix B): `kappa = 0.09`, `F_AE,max = F_M,0 = 30 N`,
//! `D_PDE,max = 2200 N·s/m`, `R_PDE = 0`. As in the paper, `dl_M/dt` is on the left
//! ordinate and `dl_SE/dt = kappa · dl_M/dt` on a right-hand ordinate of the same plot
//! (its ticks are `kappa` times the left ones); `-l_M,max` (Eq. 15) is marked where the
//! hyperbola meets `F_M = 0`, and the worked example follows the paper's labels
//! (1) `F_M = 6 N` (top), (2) `dl_M/dt = -0.040 m/s` on the hyperbola, (3)
//! `dl_SE/dt = -0.0036 m/s` on the `F_AE` line, (4) `F_AE = 22 N` (top).
//!
//! Appendix B also notes that with `R_PDE > 0` the `F_AE` line meets the velocity axis at
//! `dl_M/dt = -F_AE,max / (D_PDE,max · kappa) · F_M,0 / ((1-R) · F_M,0 + R · F_AE,max)`, no
//! longer at `-l_M,max`; the checks report both at `R_PDE = 0.01`.
//!
//! The Section 3.3 power split of this muscle ([`crate::section33`]) is reported here too.

use crate::section33::{self, PowerSplit, FIG5};
use crate::{linspace, Check, Figure, Table};
use sedof_core::analytic::HillParams;
use sedof_plot::{Chart, Series, Style};

/// Isometric force `F_M,0 = F_AE,max` in N.
pub const F0: f64 = 30.0;
/// The worked example's force in N.
pub const EXAMPLE_FORCE: f64 = 6.0;

/// Where the `F_AE` line (Eq. 6) crosses `F_AE = 0`, in m/s.
pub fn f_ae_zero_velocity(p: &HillParams, f_m0: f64) -> f64 {
    -f_m0 / (p.d_pde(f_m0) * p.kappa)
}

/// Fig. 5 (closed forms only).
pub fn figure() -> Figure {
    let mut fig = Figure::new("fig5");
    let p = FIG5;
    let (a, b, v_max) = (p.a(F0), p.b(), p.v_max(F0));
    let row = |s: &PowerSplit| {
        vec![
            Some(s.f_m),
            Some(s.v_m),
            Some(s.v_se),
            Some(s.f_ae),
            Some(s.f_m - s.f_ae),
            Some(s.p_m),
            Some(s.p_ae),
            Some(s.p_pde),
            Some(s.p_se),
        ]
    };
    let cols = ["f_m", "v_m", "v_se", "f_ae", "f_pde", "p_m", "p_ae", "p_pde", "p_se"];
    let mut curve = Table::new(cols.iter().map(|c| c.to_string()).collect());
    for f in linspace(0.0, 1.5 * F0, 150) {
        curve.push(row(&PowerSplit::at_force(&p, F0, f)));
    }
    let ex = PowerSplit::at_force(&p, F0, EXAMPLE_FORCE);
    let mut example = Table::new(cols.iter().map(|c| c.to_string()).collect());
    example.push(row(&ex));

    // Headroom above the curves for the legend (top right).
    let (y0, y1) = (-1.12 * v_max, 0.6 * v_max);
    let mut c = Chart::new("Fig. 5: hyperbola and F_AE line, kappa 0.09, R_PDE 0", "F_M, F_AE (N)", "dl_M/dt (m/s)");
    c.x_range = Some((-1.5 * a - 1.0, 1.5 * F0));
    c.y_range = Some((y0, y1));
    c.y2 = Some(sedof_plot::SecondAxis { label: format!("dl_SE/dt = {} dl_M/dt (m/s)", p.kappa), factor: p.kappa });
    c.push(Series::new("hyperbola, Eq. (11)", curve.xy("f_m", "v_m"), Style::Line).color("#1f77b4"));
    let line: Vec<(f64, f64)> = linspace(-v_max, 1.5 * b, 60).into_iter().map(|v| (p.f_ae(v, F0), v)).collect();
    c.push(Series::new("F_AE(dl_SE/dt), Eq. (6)", line, Style::Dashed).color("#d62728"));
    c.push(Series::new("asymptote F_M = -A", vec![(-a, y0), (-a, y1)], Style::Dotted).color("#555555"));
    c.push(
        Series::new("asymptote dl_M/dt = B", vec![(-1.5 * a - 1.0, b), (1.5 * F0, b)], Style::Dotted).color("#999999"),
    );
    // The path of the paper's arrows: down from (1) to the hyperbola (2), across to the
    // F_AE line (3), up to (4).
    let top = 0.45 * v_max;
    c.push(
        Series::new(
            "Appendix B path, F_M = 6 N",
            vec![(ex.f_m, top), (ex.f_m, ex.v_m), (ex.f_ae, ex.v_m), (ex.f_ae, top)],
            Style::DashDot,
        )
        .color("#2ca02c"),
    );
    c.push(
        Series::new("Appendix B points (2), (3)", vec![(ex.f_m, ex.v_m), (ex.f_ae, ex.v_m)], Style::Markers)
            .color("#2ca02c"),
    );
    c.note(ex.f_m + 0.3, top, format!("(1) F_M = {} N", ex.f_m));
    c.note(ex.f_m - 5.5, ex.v_m - 0.012, format!("(2) dl_M/dt = {:.3} m/s", ex.v_m));
    c.note(ex.f_ae + 0.5, ex.v_m - 0.012, format!("(3) dl_SE/dt = {:.4} m/s", ex.v_se));
    // Left of its line: the legend occupies the top right.
    c.note(ex.f_ae - 8.3, top - 0.012, format!("(4) F_AE = {:.0} N", ex.f_ae));
    c.push(Series::new("-l_M,max (Eq. 15)", vec![(0.0, -v_max)], Style::Markers).color("#000000"));
    c.push(Series::new("", vec![(-2.0, -v_max), (2.0, -v_max)], Style::Line).color("#000000"));
    c.note(1.0, -v_max - 0.008, format!("-l_M,max = {:.3} m/s", -v_max));

    let r = HillParams { r_pde: 0.01, ..p };
    fig.checks.extend([
        Check::new("fig5.v_max", "l_M,max (Eq. 18)", "m/s", Some(0.152), v_max),
        Check::new("fig5.a_rel", "A_rel (Eq. 16)", "1", Some(0.1), p.a_rel(F0)),
        Check::new("fig5.a", "A (Eq. 16)", "N", None, a),
        Check::new("fig5.b", "B (Eq. 17)", "m/s", None, b),
        Check::new("fig5.v_m_at_6N", "dl_M/dt at F_M = 6 N (Eq. 11)", "m/s", Some(-0.040), ex.v_m),
        Check::new("fig5.v_se_at_6N", "dl_SE/dt = kappa dl_M/dt at F_M = 6 N (Eq. 8)", "m/s", Some(-0.0036), ex.v_se),
        Check::new("fig5.f_ae_at_6N", "F_AE at F_M = 6 N (Eq. 6)", "N", Some(22.0), ex.f_ae),
        Check::new("fig5.f_pde_at_6N", "F_PDE = F_M - F_AE at F_M = 6 N (Eq. 7)", "N", None, ex.f_m - ex.f_ae),
        Check::new(
            "fig5.v_f_ae0_r001",
            "F_AE line at F_AE = 0, R_PDE = 0.01 (Appendix B)",
            "m/s",
            None,
            f_ae_zero_velocity(&r, F0),
        ),
        Check::new("fig5.v_max_r001", "-l_M,max at R_PDE = 0.01 (Eq. 15)", "m/s", None, -r.v_max(F0)),
    ]);
    fig.checks.extend(section33_checks());
    fig.tables.push(("fig5-hyperbola.csv".into(), curve));
    fig.tables.push(("fig5-example.csv".into(), example));
    fig.charts.push(("fig5.svg".into(), c));
    fig
}

/// The Section 3.3 numbers beside the paper's.
pub fn section33_checks() -> Vec<Check> {
    let s = section33::kappa_009_at_fifth_of_f0();
    let t = section33::kappa_02_at_third_of_v_max();
    vec![
        Check::new(
            "s33.k009.v_rel",
            "kappa 0.09, F_M = 0.2 F_M,0: -dl_M/dt / l_M,max",
            "1",
            Some(0.25),
            -s.v_m / FIG5.v_max(F0),
        ),
        Check::new(
            "s33.k009.f_ae_over_f_m",
            "kappa 0.09, F_M = 0.2 F_M,0: F_AE / F_M",
            "1",
            Some(3.75),
            s.force_ratio(),
        ),
        Check::new(
            "s33.k009.p_ae_over_p_m",
            "kappa 0.09, F_M = 0.2 F_M,0: P_AE / P_M = (1-kappa) F_AE / F_M",
            "1",
            None,
            s.ae_power_ratio(),
        ),
        Check::new("s33.k009.se_share_net", "kappa 0.09: P_SE / P_M", "1", Some(0.09), s.se_share_of_net()),
        Check::new(
            "s33.k009.se_share_ae",
            "kappa 0.09, F_M = 0.2 F_M,0: P_SE / P_AE (exact)",
            "1",
            Some(0.024),
            s.se_share_of_ae(),
        ),
        Check::new(
            "s33.k009.se_share_ae_est",
            "kappa 0.09, F_M = 0.2 F_M,0: kappa / (F_AE/F_M) (paper's estimate)",
            "1",
            Some(0.024),
            s.se_share_of_ae_paper_estimate(FIG5.kappa),
        ),
        Check::new("s33.k020.f_m_rel", "kappa 0.2, R_PDE 0, dl_M/dt = -l_M,max/3: F_M / F_M,0", "1", None, t.f_m / F0),
        Check::new(
            "s33.k020.se_share_ae",
            "kappa 0.2, R_PDE 0, dl_M/dt = -l_M,max/3: P_SE / P_AE (exact)",
            "1",
            Some(0.10),
            t.se_share_of_ae(),
        ),
        Check::new("s33.k020.se_share_net", "kappa 0.2: P_SE / P_M", "1", Some(0.20), t.se_share_of_net()),
    ]
}

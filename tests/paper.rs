//! Issue 5: energetics and the reproduction of the paper's Section 3 (Figs. 2-5).
//!
//! The figure data are compared with the closed forms written out again here (not
//! through the code under test), and with the paper's rounded Section 3.3 numbers
//! within 15 %. Each check prints the tool's value beside the paper's
//! (`cargo test --test sedof paper -- --nocapture`).

use crate::common::*;
use sedof_core::analytic::HillParams;
use sedof_core::integrate::{self, Control, VecSink};
use sedof_core::problem::Problem;
use sedof_core::scenario::Scenario;
use sedof_paper::section33::{self, PowerSplit};
use sedof_paper::{fig2, fig3, fig4, fig5, timedomain, Table};
use serde_json::json;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Prints and checks one number against the paper's rounded value.
fn beside_paper(what: &str, tool: f64, paper: f64, tolerance: f64) {
    let dev = (tool - paper) / paper;
    println!("{what}: tool {tool:.6}, paper {paper} ({:+.1} %)", 100.0 * dev);
    assert!(
        dev.abs() <= tolerance,
        "{what}: tool {tool} vs paper {paper}: {:.1} % off, allowed {:.0} %",
        100.0 * dev,
        100.0 * tolerance
    );
}

/// Eq. (11) written out for `R_PDE = 0`: `d_PDE(F) = D · F / F_AE,max`.
fn velocity_r0(f: f64, f0: f64, f_max: f64, d: f64, kappa: f64) -> f64 {
    (f - f0) / ((1.0 - kappa) * d * f / f_max + kappa * d * f0 / f_max)
}

// --- Section 3.3 -------------------------------------------------------------------

#[test]
fn kappa_0_09_force_ratio_f_ae_over_f_m_at_0_2_f_m0() {
    // Fig. 5 set: kappa = 0.09, D = 2200 N s/m, R = 0, F_M,0 = F_AE,max = 30 N.
    let s = section33::kappa_009_at_fifth_of_f0();
    let v = velocity_r0(6.0, 30.0, 30.0, 2200.0, 0.09);
    let f_ae = 30.0 + 2200.0 * 0.09 * v; // Eq. (6) with d_PDE(F_M,0) = D at F_M,0 = F_AE,max
    assert!(rel(s.v_m, v) < 1e-12 && rel(s.f_ae, f_ae) < 1e-12);
    assert!(rel(s.force_ratio(), f_ae / 6.0) < 1e-12);
    beside_paper("kappa 0.09, F_M = 0.2 F_M,0: F_AE / F_M", s.force_ratio(), 3.75, 0.15);
    beside_paper("  and -dl_M/dt / l_M,max", -s.v_m / (30.0 / (0.09 * 2200.0)), 0.25, 0.15);
}

#[test]
fn kappa_0_09_se_power_share_of_ae_power_at_0_2_f_m0() {
    let s = section33::kappa_009_at_fifth_of_f0();
    let v = velocity_r0(6.0, 30.0, 30.0, 2200.0, 0.09);
    let f_ae = 30.0 + 2200.0 * 0.09 * v;
    // P_SE / P_AE = F_M · kappa · v / (F_AE · (1 - kappa) · v).
    let exact = 6.0 * 0.09 / (f_ae * 0.91);
    assert!(rel(s.se_share_of_ae(), exact) < 1e-12);
    beside_paper("kappa 0.09, F_M = 0.2 F_M,0: P_SE / P_AE (exact)", s.se_share_of_ae(), 0.024, 0.15);
    beside_paper("  paper's estimate kappa / (F_AE / F_M)", s.se_share_of_ae_paper_estimate(0.09), 0.024, 0.15);
}

#[test]
fn kappa_0_2_se_power_share_of_ae_power_at_third_of_v_max() {
    // Section 3.1 set with R = 0: kappa = 0.2, D = 1000 N s/m, l_M,max = 0.15 m/s.
    let s = section33::kappa_02_at_third_of_v_max();
    let v = -0.15 / 3.0;
    // Hill (Eq. 10) with A = 7.5 N, B = 0.0375 m/s: F = (B F_0 + A v) / (B - v).
    let f = (0.0375 * 30.0 + 7.5 * v) / (0.0375 - v);
    let f_ae = 30.0 + 1000.0 * 0.2 * v;
    assert!(rel(s.v_m, v) < 1e-12 && rel(s.f_m, f) < 1e-12 && rel(s.f_ae, f_ae) < 1e-12);
    let exact = f * 0.2 / (f_ae * 0.8);
    assert!(rel(s.se_share_of_ae(), exact) < 1e-12);
    beside_paper("kappa 0.2, dl_M/dt = -l_M,max/3: P_SE / P_AE (exact)", s.se_share_of_ae(), 0.10, 0.15);
}

#[test]
fn gearing_se_share_of_net_power_is_exactly_kappa() {
    for kappa in [0.09, 0.2, 0.35] {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.01, kappa };
        for f in [3.0, 12.0, 27.0] {
            let s = PowerSplit::at_force(&p, 30.0, f);
            assert!((s.se_share_of_net() - kappa).abs() < 1e-15, "closed form at kappa {kappa}, F {f}");
        }
    }
    // In the time domain: the per-sample `se_share` of gearing runs.
    for kappa in [0.09, 0.2] {
        let muscle = json!({"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.01,
            "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0},
            "closure": {"type": "gearing", "kappa": kappa}});
        let points = timedomain::sweep(&muscle, &[6.0, 15.0, 24.0]).unwrap();
        for p in points {
            let share = p.se_share.unwrap();
            println!("gearing kappa {kappa}: P_SE / P_M = {share} at F_M = {:.3} N", p.f_m);
            assert!((share - kappa).abs() < 1e-14, "{share} vs {kappa}");
        }
    }
}

// --- Maintenance heat (Eqs. 22-25) and its running integral -------------------------

#[test]
fn maintenance_heat_equalities_eqs_23_to_25() {
    for kappa in [0.09, 0.2, 0.29, 0.35] {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 198.0 / kappa, r_pde: 0.0, kappa };
        let c = (kappa / (1.0 - kappa)).powi(2); // Eq. (23)
        let a_rel = kappa / (1.0 - kappa); // Eq. (24)
        assert!(rel(p.a_rel(30.0), a_rel) < 1e-12);
        assert!(rel(p.c_h0(30.0), a_rel * a_rel) < 1e-12, "Eq. (25)");
        assert!(rel(p.c_h0(30.0), c) < 1e-12);
        // h_0 = c_h0 · F_M,0 · l_M,max (Eq. 22) equals A · B with R = 0.
        let ab = a_rel * 30.0 * 30.0 / ((1.0 - kappa) * 198.0 / kappa);
        assert!(rel(p.maintenance_heat(c, 30.0), ab) < 1e-12);
    }
    // The paper's pairs: c_h0 = 0.0625 <-> kappa = 0.2; literature 0.01 and 0.3 <->
    // kappa = 0.09 and 0.35 (Section 3.2, rounded).
    let c = |k: f64| (k / (1.0 - k)).powi(2);
    assert!(rel(c(0.2), 0.0625) < 1e-12);
    beside_paper("c_h0 at kappa 0.09", c(0.09), 0.01, 0.05);
    beside_paper("c_h0 at kappa 0.35", c(0.35), 0.3, 0.05);
}

fn run_last(scenario: serde_json::Value) -> (Problem, sedof_core::problem::Sample) {
    let problem = Problem::new(&Scenario::from_value(&scenario).unwrap()).unwrap();
    let mut sink = VecSink::default();
    let report = integrate::run(&problem, &mut sink, &Control::default());
    report.outcome.unwrap();
    let last = report.last.unwrap();
    (problem, last)
}

#[test]
fn maintenance_heat_integral_is_carried_as_a_quadrature_state() {
    // Gearing closure, R = 0, default c_h0 = A_rel² (Eq. 25): h_0 = A · B while q = 1.
    // Activation steps 0 -> 1 at 0.05 s and 1 -> 0.4 at 0.15 s; plateau f_L = 1, so
    // h_0 = q · A · B and Q_h0(0.25 s) = A·B · (0.10 + 0.4 · 0.10).
    let (problem, last) = run_last(json!({
        "name": "q-h0", "duration": 0.25,
        "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.0,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0},
                   "closure": {"type": "gearing", "kappa": 0.2}},
        "activation": {"type": "steps", "points": [[0.0, 0.0], [0.05, 1.0], [0.15, 0.4]]},
        "protocol": {"type": "isometric", "length": 0.06},
        "output": {"rate": 1000.0}
    }));
    let ab = 7.5 * 0.0375;
    assert!(rel(problem.hill().a(30.0) * problem.hill().b(), ab) < 1e-12);
    assert!(rel(last.h0, 0.4 * ab) < 1e-12, "h0 = {}", last.h0);
    let expected = ab * (0.10 + 0.4 * 0.10);
    println!("Q_h0 = {} J, expected {expected} J", last.q_h0);
    assert!(rel(last.q_h0, expected) < 1e-9, "Q_h0 = {} vs {expected}", last.q_h0);
}

#[test]
fn csv_carries_the_maintenance_heat_integral() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let o = sedof(
        dir.path(),
        &["run", scenario("isometric-tetanus.json").to_str().unwrap(), "--csv", csv.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').map(bare).collect();
    let (ih0, iq) =
        (header.iter().position(|c| *c == "h0").unwrap(), header.iter().position(|c| *c == "q_h0").unwrap());
    let it = header.iter().position(|c| *c == "t").unwrap();
    // Trapezoidal sum of the h0 column against the integrated state (h0 is piecewise
    // constant here: q steps 0 -> 1 at 50 ms with a plateau law).
    let rows: Vec<Vec<f64>> =
        text.lines().skip(1).map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect()).collect();
    let last = rows.last().unwrap();
    let h0 = last[ih0];
    let expected = h0 * (last[it] - 0.05);
    assert!(h0 > 0.0);
    assert!(rel(last[iq], expected) < 1e-6, "q_h0 = {} vs h0 · (t - 0.05) = {expected}", last[iq]);
}

// --- Figure data against the closed forms -------------------------------------------

fn value_at(t: &Table, key_col: &str, key: f64, col: &str) -> f64 {
    let keys = t.column(key_col).unwrap();
    let vals = t.column(col).unwrap_or_else(|| panic!("no column {col}"));
    let i =
        keys.iter().position(|k| (k.unwrap() - key).abs() < 1e-9).unwrap_or_else(|| panic!("no row {key_col} = {key}"));
    vals[i].unwrap_or_else(|| panic!("{col} empty at {key_col} = {key}"))
}

#[test]
fn fig2_data_match_the_closed_forms_at_sample_points() {
    let fig = fig2::closed_form();
    let t = fig.table("fig2-force.csv").unwrap();
    let (f0, d, r, k) = (30.0, 1000.0, 0.01, 0.2);
    let dp = |f: f64| d * ((1.0 - r) * f / 30.0 + r);
    // Eqs. (13)-(15) written out.
    let a = r / ((1.0 - r) * (1.0 - k)) * 30.0 + k / (1.0 - k) * f0;
    let b = 30.0 / (d * (1.0 - r) * (1.0 - k));
    let v_max = b / a * f0;
    let h0 = 0.0625 * f0 * v_max;
    for f in [5.0, 15.0, 25.0] {
        let v = (f - f0) / ((1.0 - k) * dp(f) + k * dp(f0)); // Eq. (11)
        let h = (1.0 - k).powi(2) * dp(f) * v * v;
        let excess = -f * v + h;
        assert!(rel(value_at(t, "f_m", f, "v_m_gs_r001"), v) < 1e-12);
        assert!(rel(value_at(t, "f_m", f, "enthalpy_excess_gs_r001"), excess) < 1e-12);
        assert!(rel(value_at(t, "f_m", f, "efficiency_gs_r001"), -f * v / (excess + h0)) < 1e-12);
        // Hill (1938): -(F + A) v = B (F_0 - F).
        assert!(rel(value_at(t, "f_m", f, "enthalpy_excess_hill1938"), b * (f0 - f)) < 1e-12);
        // Winters (1990): the excess enthalpy is -F_0 v.
        let vh = b * (f - f0) / (f + a);
        assert!(rel(value_at(t, "f_m", f, "enthalpy_excess_winters1990"), -f0 * vh) < 1e-12);
        // Hill (1964), reconstructed: A' = 0.25 F_0, B' = B / 1.18, h = -(0.16 F_0 + 0.18 F) v.
        let v64 = b / 1.18 * (f - f0) / (f + 0.25 * f0);
        let e64 = -(1.18 * f + 0.16 * f0) * v64;
        assert!(rel(value_at(t, "f_m", f, "enthalpy_excess_hill1964"), e64) < 1e-12);
        assert!(rel(value_at(t, "f_m", f, "efficiency_hill1964"), -f * v64 / (e64 + h0)) < 1e-12);
        // R = 0 thin line: h_0 = A·B exactly (Eq. 23).
        let v0 = velocity_r0(f, f0, 30.0, d, k);
        let e0 = -f * v0 + 0.64 * d * f / 30.0 * v0 * v0;
        assert!(rel(value_at(t, "f_m", f, "efficiency_gs_r0"), -f * v0 / (e0 + 7.5 * 0.0375)) < 1e-12);
    }
    let tv = fig.table("fig2-velocity.csv").unwrap();
    let vs = tv.column("v_m").unwrap();
    let v = vs[60].unwrap();
    let f = value_at(tv, "v_m", v, "f_m_hill1938");
    assert!(rel(f, (b * f0 + a * v) / (b - v)) < 1e-12);
    // Hill (1964) stops at its own, smaller l_M,max: no force beyond it.
    let v64_max = b / 1.18 / 0.25;
    assert!(tv.rows.iter().zip(&vs).all(|(row, v)| v.unwrap() >= -v64_max
        || row[tv.columns.iter().position(|c| c == "f_m_hill1964").unwrap()].is_none()));
    for c in &fig.checks {
        println!("{c}");
    }
    beside_paper("fig. 2: l_M,max at R_PDE = 0.01", fig.check("fig2.v_max_r001").unwrap().tool, 0.144, 0.01);
}

#[test]
fn fig3_data_match_the_closed_forms_at_sample_points() {
    let fig = fig3::figure();
    let t = fig.table("fig3.csv").unwrap();
    for kappa in fig3::KAPPAS {
        let d = 198.0 / kappa;
        let r = 0.01;
        let dp = |f: f64| d * ((1.0 - r) * f / 30.0 + r);
        // Eq. (15) with F_M,0 = F_AE,max: l_M,max = F / (D (kappa (1-R) + R)).
        let v_max = 30.0 / (d * (kappa * (1.0 - r) + r));
        for c in fig3::C_H0S {
            let key = fig3::curve_key(kappa, c);
            for f in [6.0, 18.0] {
                let v = (f - 30.0) / ((1.0 - kappa) * dp(f) + kappa * dp(30.0));
                let h0 = c * 30.0 * v_max;
                let enthalpy = -f * v + (1.0 - kappa).powi(2) * dp(f) * v * v + h0;
                assert!(rel(value_at(t, "f_m", f, &format!("h0_{key}")), h0) < 1e-12);
                assert!(rel(value_at(t, "f_m", f, &format!("enthalpy_{key}")), enthalpy) < 1e-12, "{key} at {f}");
                assert!(rel(value_at(t, "f_m", f, &format!("efficiency_{key}")), -f * v / enthalpy) < 1e-12);
            }
        }
        // kappa · D = 198 N s/m keeps l_M,max = 30/198 m/s at R_PDE = 0 (Eq. 18).
        let p0 = HillParams { f_ae_max: 30.0, d_pde_max: d, r_pde: 0.0, kappa };
        assert!(rel(p0.v_max(30.0), 30.0 / 198.0) < 1e-12);
    }
}

#[test]
fn fig4_data_match_the_closed_forms_at_sample_points() {
    let fig = fig4::figure();
    let t = fig.table("fig4.csv").unwrap();
    assert!(rel(value_at(t, "v_rel", 0.0, "enthalpy_rel"), 1.0) < 1e-12, "isometric: H = h_0");
    let p = fig2::MEDIAN;
    let v_max = p.v_max(30.0);
    let h0 = 0.0625 * 30.0 * v_max;
    let xs = t.column("v_rel").unwrap();
    for i in [30, 60, 90] {
        let x = xs[i].unwrap();
        let v = -x * v_max;
        let f = p.force(v, 30.0).unwrap();
        let enthalpy = -f * v + 0.64 * p.d_pde(f) * v * v + h0;
        assert!(rel(value_at(t, "v_rel", x, "enthalpy_rel"), enthalpy / h0) < 1e-12);
        assert!(rel(value_at(t, "v_rel", x, "efficiency"), -f * v / enthalpy) < 1e-12);
    }
}

#[test]
fn fig5_worked_example_matches_appendix_b() {
    let fig = fig5::figure();
    for c in &fig.checks {
        println!("{c}");
    }
    let ex = fig.table("fig5-example.csv").unwrap();
    let v = velocity_r0(6.0, 30.0, 30.0, 2200.0, 0.09);
    assert!(rel(ex.column("v_m").unwrap()[0].unwrap(), v) < 1e-12);
    assert!(rel(ex.column("v_se").unwrap()[0].unwrap(), 0.09 * v) < 1e-12);
    for (key, paper, tol) in [
        ("fig5.v_max", 0.152, 0.01),
        ("fig5.a_rel", 0.1, 0.02),
        ("fig5.v_m_at_6N", -0.040, 0.01),
        ("fig5.v_se_at_6N", -0.0036, 0.01),
        ("fig5.f_ae_at_6N", 22.0, 0.01),
    ] {
        beside_paper(key, fig.check(key).unwrap().tool, paper, tol);
    }
    // The F_AE line crosses F_AE = 0 at the formula of Appendix B, also with R > 0.
    let p = HillParams { r_pde: 0.01, ..section33::FIG5 };
    let formula = -30.0 / (2200.0 * 0.09) * 30.0 / (0.99 * 30.0 + 0.01 * 30.0);
    assert!(rel(fig5::f_ae_zero_velocity(&p, 30.0), formula) < 1e-12);
    assert!(p.f_ae(formula, 30.0).abs() < 1e-12);
    assert!(p.v_max(30.0) < -formula, "l_M,max < l_M,F_AE=0 for R > 0 (Appendix B)");
    // Every point of the hyperbola table lies on Eq. (10) and powers add up.
    let t = fig.table("fig5-hyperbola.csv").unwrap();
    let (a, b) = (0.09 / 0.91 * 30.0, 30.0 / (0.91 * 2200.0));
    for row in &t.rows {
        let (f, v) = (row[0].unwrap(), row[1].unwrap());
        assert!(((f + a) * v + b * (30.0 - f)).abs() < 1e-12);
        let (p_m, p_ae, p_pde, p_se) = (row[5].unwrap(), row[6].unwrap(), row[7].unwrap(), row[8].unwrap());
        assert!((p_ae + p_pde + p_se - p_m).abs() < 1e-12);
    }
}

// --- Time-domain check --------------------------------------------------------------

#[test]
fn time_domain_gearing_sweep_reproduces_the_fig2_curves() {
    let (_, _, muscle) = fig2::sweep_muscles().into_iter().find(|m| m.0 == "gearing").unwrap();
    let points = timedomain::sweep(&muscle, &fig2::sweep_forces()).unwrap();
    let model = sedof_paper::models::HeatModel::ThisModel(fig2::MEDIAN);
    let h0 = 0.0625 * 30.0 * fig2::MEDIAN.v_max(30.0);
    for p in &points {
        let c = model.at_force(p.f_m, 30.0, h0);
        println!(
            "gearing: F_M {:.3} N, H - h_0 {:.6} W (Fig. 2: {:.6}), eps {:.6} (Fig. 2: {:.6})",
            p.f_m,
            p.enthalpy_excess,
            c.enthalpy_excess,
            p.efficiency.unwrap(),
            c.efficiency.unwrap()
        );
        assert!(rel(p.v_cmd, c.v_m) < 1e-12);
        assert!(rel(p.enthalpy_excess, c.enthalpy_excess) < 1e-10);
        assert!(rel(p.efficiency.unwrap(), c.efficiency.unwrap()) < 1e-10);
        assert!(rel(p.h0, h0) < 1e-12);
    }
    assert!(timedomain::max_deviation(&points) < 1e-10);
}

#[test]
fn time_domain_equilibrium_sweep_settles_on_its_kappa_0_closed_form() {
    for (key, _, muscle) in fig2::sweep_muscles().into_iter().filter(|m| m.0 != "gearing") {
        let points = timedomain::sweep(&muscle, &fig2::sweep_forces()).unwrap();
        let r = muscle["r_pde"].as_f64().unwrap();
        let d = |f: f64| 1000.0 * ((1.0 - r) * f / 30.0 + r);
        for p in &points {
            // kappa = 0 steady state: dl_M/dt = (F_M - F_AE) / d_PDE(F_M), h = d_PDE · v².
            let excess = -p.f_m * p.v_cmd + d(p.f_m) * p.v_cmd * p.v_cmd;
            println!(
                "{key}: F_M {:.4} N (closed {:.4}), H - h_0 {:.6} W, kappa_eff {:.2e}, settle {:.1e}",
                p.f_m,
                p.closed.f_m,
                p.enthalpy_excess,
                p.kappa_eff.unwrap(),
                p.settle
            );
            assert!(rel(p.f_m, p.closed.f_m) < 1e-4, "{key}: {} vs {}", p.f_m, p.closed.f_m);
            // The residual kappa_eff (< 1e-3, below) leaves dl_AE/dt slightly off dl_M/dt.
            assert!(
                rel(p.enthalpy_excess, excess) < 1e-4,
                "{key}: H - h_0 = {} vs -F v + d v² = {excess}",
                p.enthalpy_excess
            );

            assert!(p.kappa_eff.unwrap().abs() < 1e-3);
            assert!(p.settle < 1e-4);
        }
        assert!(timedomain::max_deviation(&points) < 1e-4, "{key}");
    }
}

// --- The command ----------------------------------------------------------------------

#[test]
fn sedof_paper_fig5_writes_csv_and_svg_with_labelled_axes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("figs");
    let o = sedof(dir.path(), &["paper", "fig5", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("s33.k009.f_ae_over_f_m"), "prints the checks");
    let svg = std::fs::read_to_string(out.join("fig5.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("(N)") && svg.contains("(m/s)"));
    let csv = std::fs::read_to_string(out.join("fig5-example.csv")).unwrap();
    assert!(csv.starts_with("f_m [N],v_m [m/s],v_se [m/s],f_ae [N],"), "{csv}");
    assert!(out.join("fig5-hyperbola.csv").exists());
}

#[test]
fn sedof_paper_rejects_a_bad_figure_and_a_file_as_folder() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["paper", "fig9"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("fig9"), "{}", stderr(&o));
    let file = dir.path().join("f.txt");
    std::fs::write(&file, "x").unwrap();
    let o = sedof(dir.path(), &["paper", "fig3", "-o", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("must be a folder"), "{}", stderr(&o));
}

/// Guards the committed figures against drifting from the code (regenerate with
/// `sedof paper all -o docs/paper`).
#[test]
fn committed_docs_paper_files_are_what_sedof_paper_all_writes() {
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["paper", "all", "-o", "out"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let docs = root().join("docs").join("paper");
    let mut names: Vec<_> =
        std::fs::read_dir(dir.path().join("out")).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    assert!(names.len() >= 20, "{names:?}");
    for name in names {
        let fresh = std::fs::read_to_string(dir.path().join("out").join(&name)).unwrap();
        let committed = std::fs::read_to_string(docs.join(&name)).unwrap_or_else(|_| {
            panic!("docs/paper/{} is missing: run sedof paper all -o docs/paper", name.to_string_lossy())
        });
        assert!(
            fresh == committed,
            "docs/paper/{} is stale: run sedof paper all -o docs/paper",
            name.to_string_lossy()
        );
    }
}

// --- Figure drawing (issue 15) ------------------------------------------------------

fn chart<'a>(fig: &'a sedof_paper::Figure, name: &str) -> &'a sedof_plot::Chart {
    &fig.charts.iter().find(|c| c.0 == name).unwrap_or_else(|| panic!("no chart {name}")).1
}

/// Fig. 5 has a real right-hand `dl_SE/dt` axis (kappa times the left one), the
/// `-l_M,max` marker and the Appendix B points (1)-(4) at the paper's numbers.
#[test]
fn fig5_draws_the_dl_se_axis_the_v_max_marker_and_points_1_to_4() {
    let fig = fig5::figure();
    let c = chart(&fig, "fig5.svg");
    let ax = c.y2.as_ref().expect("right-hand ordinate");
    assert_eq!(ax.factor, 0.09);
    assert!(ax.label.starts_with("dl_SE/dt"));
    let v_max = section33::FIG5.v_max(30.0);
    let marker = c.series.iter().find(|s| s.name.starts_with("-l_M,max")).unwrap();
    assert_eq!(marker.points, vec![(0.0, -v_max)]);
    for label in ["(1) F_M = 6 N", "(2) dl_M/dt = -0.040 m/s", "(3) dl_SE/dt = -0.0036 m/s", "(4) F_AE = 22 N"] {
        assert!(c.notes.iter().any(|n| n.text == label), "missing {label}: {:?}", c.notes);
    }
    let pts = &c.series.iter().find(|s| s.name.starts_with("Appendix B points")).unwrap().points;
    let ex = fig.table("fig5-example.csv").unwrap();
    let (v, f_ae) = (ex.column("v_m").unwrap()[0].unwrap(), ex.column("f_ae").unwrap()[0].unwrap());
    assert_eq!(pts, &vec![(6.0, v), (f_ae, v)]);
    let svg = c.to_svg();
    assert!(svg.contains("rotate(90") && svg.contains(">-0.005<"), "right-hand ticks in dl_SE/dt units");
}

/// Fig. 2: Winters (1990) dash-dotted (Hill 1938 dashed); the efficiency curves of Fig. 2D
/// reach `v = 0` (value 0 there); the R_PDE = 0.01 time-domain curve has its own panel.
#[test]
fn fig2_styles_efficiency_to_zero_speed_and_own_panel_for_r001() {
    let curves = fig2::curves();
    let style = |key: &str| curves.iter().find(|c| c.0 == key).unwrap().4;
    assert_eq!(style("winters1990"), sedof_plot::Style::DashDot);
    assert_eq!(style("hill1938"), sedof_plot::Style::Dashed);
    let fig = fig2::closed_form();
    for s in &chart(&fig, "fig2d.svg").series {
        let last = s.points.iter().rev().find(|p| p.1.is_finite()).unwrap();
        assert_eq!(*last, (0.0, 0.0), "{} must end at v = 0 with efficiency 0", s.name);
    }
    let mut fig = fig2::closed_form();
    fig2::add_time_domain(&mut fig).unwrap();
    let main = chart(&fig, "fig2-td-enthalpy.svg");
    let own = chart(&fig, "fig2-td-enthalpy-r001.svg");
    assert!(main.series.iter().all(|s| !s.name.contains("R_PDE 0.01")));
    assert!(own.series.iter().all(|s| s.name.contains("R_PDE 0.01")) && own.series.len() == 2);
    let top = |c: &sedof_plot::Chart| c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).fold(0.0, f64::max);
    assert!(top(own) > 10.0 * top(main), "{} vs {}", top(own), top(main));
}

/// Every row of `sedof paper` that deviates from the paper by more than 1 % says why on
/// its own line (issue 14), and rows within 1 % carry no note.
#[test]
fn every_row_beyond_one_percent_carries_its_reason() {
    let figures = [fig2::figure().unwrap(), fig3::figure(), fig4::figure(), fig5::figure()];
    let mut noted = 0;
    for fig in &figures {
        for c in &fig.checks {
            let line = c.to_string();
            match c.deviation() {
                Some(d) if d.abs() > sedof_paper::reasons::NOTE_ABOVE => {
                    assert!(c.reason().is_some(), "{}: {:+.1} % without a reason", c.key, 100.0 * d);
                    assert!(line.contains("; why: ") && line.contains("docs/paper.md"), "{line}");
                    noted += 1;
                }
                _ => assert!(!line.contains("why:"), "{line}"),
            }
        }
    }
    assert!(noted >= 10, "{noted} rows noted");
    let dir = tempfile::tempdir().unwrap();
    let o = sedof(dir.path(), &["paper", "fig5", "-o", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    let row = out.lines().find(|l| l.contains("s33.k009.se_share_ae ")).unwrap();
    assert!(row.contains("(+12.1 %)") && row.contains("drops the 1 - kappa"), "{row}");
}

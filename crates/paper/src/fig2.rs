//! Fig. 2: enthalpy rate in excess of maintenance heat, `H - h_0 = -F_M · dl_M/dt + h`
//! (Eq. 20), against force (A) and velocity (B), and efficiency
//! `eps = -F_M · dl_M/dt / H` (Eq. 21) with `h_0` included (C, D), for the four heat
//! models of [`crate::models`].
//!
//! Muscle (Section 3.1, median piglet): `F_M,0 = F_AE,max = 30 N`, `kappa = 0.2`,
//! `D_PDE,max = 1000 N·s/m`, `R_PDE = 0.01` (thick line; `l_M,max = 0.144 m/s`) and
//! `R_PDE = 0` (thin line; `l_M,max = 0.15 m/s`, `A_rel = 1/4`). The comparison models
//! take `A` (Eq. 13) and `B` (Eq. 14) of the `R_PDE = 0.01` muscle.
//!
//! Maintenance heat (Eq. 22) with the paper's `c_h0 = A_rel² = 1/16` (Eq. 25), the same
//! `h_0 = c_h0 · F_M,0 · l_M,max` for all models of one muscle: the maintenance heat is a
//! property of the muscle, not of the heat model. With `R_PDE = 0` this is exactly
//! `A · B` (Eq. 23); with `R_PDE = 0.01` it is 0.0625 · 30 N · 0.1442 m/s = 0.270 W,
//! 9.4 % below `A · B` of that muscle.
//!
//! The time-domain check ([`crate::timedomain`]) adds three sweeps: the gearing closure
//! with the thick-line muscle (must equal the closed form), and the equilibrium closure
//! (Eq. C.1) with `R_PDE = 0.2` (whose steady hyperbola is exactly the thin line's:
//! `A = R/(1-R) · F_AE,max = 7.5 N`, `B = 0.0375 m/s`) and with the median `R_PDE = 0.01`.

use crate::models::HeatModel;
use crate::timedomain::{self, SweepPoint};
use crate::{linspace, Check, Figure, PaperError, Table};
use sedof_core::analytic::HillParams;
use sedof_plot::{Chart, Series, Style};
use serde_json::{json, Value};

/// Isometric force `F_M,0 = F_AE,max` in N.
pub const F0: f64 = 30.0;
/// The paper's maintenance heat coefficient for Fig. 2 (Eq. 25 at `A_rel = 1/4`).
pub const C_H0: f64 = 0.0625;
/// The thick-line muscle (Section 3.1 with `R_PDE = 0.01`).
pub const MEDIAN: HillParams = HillParams { f_ae_max: F0, d_pde_max: 1000.0, r_pde: 0.01, kappa: 0.2 };
/// The thin-line muscle (`R_PDE = 0`).
pub const MEDIAN_R0: HillParams = HillParams { f_ae_max: F0, d_pde_max: 1000.0, r_pde: 0.0, kappa: 0.2 };
/// Grid intervals of the curves.
pub const GRID: usize = 120;

/// The five curves: key, legend, model, maintenance heat rate in W, style, colour.
pub fn curves() -> Vec<(&'static str, &'static str, HeatModel, f64, Style, &'static str)> {
    let h0 = C_H0 * F0 * MEDIAN.v_max(F0);
    let h0_r0 = C_H0 * F0 * MEDIAN_R0.v_max(F0);
    vec![
        ("gs_r001", "this model, R_PDE = 0.01", HeatModel::ThisModel(MEDIAN), h0, Style::Line, "#1f77b4"),
        ("gs_r0", "this model, R_PDE = 0", HeatModel::ThisModel(MEDIAN_R0), h0_r0, Style::Line, "#9ecae1"),
        ("hill1938", "Hill (1938): h = -A dl_M/dt", HeatModel::hill_1938(&MEDIAN, F0), h0, Style::Dashed, "#d62728"),
        ("hill1964", "Hill (1964), reconstructed", HeatModel::hill_1964(&MEDIAN), h0, Style::Dotted, "#2ca02c"),
        ("winters1990", "Winters (1990) damper", HeatModel::winters_1990(&MEDIAN, F0), h0, Style::DashDot, "#ff7f0e"),
    ]
}

/// The closed-form part of Fig. 2 (tables, charts, checks), without the time-domain
/// sweeps.
pub fn closed_form() -> Figure {
    let mut fig = Figure::new("fig2");
    let curves = curves();
    let mut force_cols = vec!["f_m".to_string()];
    let mut vel_cols = vec!["v_m".to_string()];
    for (key, ..) in &curves {
        force_cols.extend(["v_m", "h", "enthalpy_excess", "efficiency"].map(|c| format!("{c}_{key}")));
        vel_cols.extend(["f_m", "h", "enthalpy_excess", "efficiency"].map(|c| format!("{c}_{key}")));
    }
    let mut by_force = Table::new(force_cols);
    for f in linspace(0.0, F0, GRID) {
        let mut row = vec![Some(f)];
        for (_, _, m, h0, ..) in &curves {
            let p = m.at_force(f, F0, *h0);
            row.extend([Some(p.v_m), Some(p.h), Some(p.enthalpy_excess), p.efficiency]);
        }
        by_force.push(row);
    }
    let v_top = curves.iter().map(|c| c.2.v_max(F0)).fold(0.0, f64::max);
    let mut by_velocity = Table::new(vel_cols);
    for v in linspace(-v_top, 0.0, GRID) {
        let mut row = vec![Some(v)];
        for (_, _, m, h0, ..) in &curves {
            match m.at_velocity(v, F0, *h0) {
                Some(p) => row.extend([Some(p.f_m), Some(p.h), Some(p.enthalpy_excess), p.efficiency]),
                None => row.extend([None; 4]),
            }
        }
        by_velocity.push(row);
    }
    let chart = |title: &str, t: &Table, x: &str, xl: &str, y: &str, yl: &str| {
        let mut c = Chart::new(title, xl, yl);
        for (key, legend, _, _, style, color) in &curves {
            c.push(Series::new(*legend, t.xy(x, &format!("{y}_{key}")), *style).color(color));
        }
        if y == "efficiency" {
            crate::headroom(&mut c);
        }
        c
    };
    let fl = "F_M (N)";
    let vl = "dl_M/dt (m/s)";
    let hl = "H - h_0 = -F_M dl_M/dt + h (W)";
    let el = "efficiency eps_M (1)";
    fig.charts.push((
        "fig2a.svg".into(),
        chart("Fig. 2A: enthalpy rate minus maintenance heat vs force", &by_force, "f_m", fl, "enthalpy_excess", hl),
    ));
    fig.charts.push((
        "fig2b.svg".into(),
        chart(
            "Fig. 2B: enthalpy rate minus maintenance heat vs velocity",
            &by_velocity,
            "v_m",
            vl,
            "enthalpy_excess",
            hl,
        ),
    ));
    fig.charts.push((
        "fig2c.svg".into(),
        chart("Fig. 2C: mechanical efficiency vs force", &by_force, "f_m", fl, "efficiency", el),
    ));
    fig.charts.push((
        "fig2d.svg".into(),
        chart("Fig. 2D: mechanical efficiency vs velocity", &by_velocity, "v_m", vl, "efficiency", el),
    ));

    let gs = curves[0].2;
    let h0 = curves[0].3;
    fig.checks.push(Check::new(
        "fig2.v_max_r001",
        "l_M,max at R_PDE = 0.01 (Eq. 15)",
        "m/s",
        Some(0.144),
        MEDIAN.v_max(F0),
    ));
    fig.checks.push(Check::new(
        "fig2.v_max_r0",
        "l_M,max at R_PDE = 0 (Eq. 18)",
        "m/s",
        Some(0.15),
        MEDIAN_R0.v_max(F0),
    ));
    fig.checks.push(Check::new("fig2.a_rel_r0", "A_rel at R_PDE = 0 (Eq. 24)", "1", Some(0.25), MEDIAN_R0.a_rel(F0)));
    fig.checks.push(Check::new("fig2.a_rel_r001", "A_rel at R_PDE = 0.01 (Eq. 13)", "1", None, MEDIAN.a_rel(F0)));
    fig.checks.push(Check::new(
        "fig2.c_h0",
        "c_h0 = A_rel^2 at R_PDE = 0 (Eq. 25)",
        "1",
        Some(0.0625),
        MEDIAN_R0.c_h0(F0),
    ));
    fig.checks.push(Check::new("fig2.h0_r001", "h_0 = c_h0 F_M,0 l_M,max, R_PDE = 0.01 (Eq. 22)", "W", None, h0));
    fig.checks.push(Check::new(
        "fig2.ab_r001",
        "A B at R_PDE = 0.01 (Hill's h_0 = A B)",
        "W",
        None,
        MEDIAN.a(F0) * MEDIAN.b(),
    ));
    fig.checks.push(Check::new(
        "fig2.v_max_hill1964",
        "effective l_M,max of the Hill (1964) curve",
        "m/s",
        None,
        curves[3].2.v_max(F0),
    ));
    // "The maximum deviation of measured efficiencies calculated in our model from those
    // determined by Hill's experiments is about 10 %" (Section 3.2). The text does not say
    // relative or absolute, nor over which range: both are reported, at equal force over
    // 0.1-0.9 F_M,0 (the range where the paper finds the enthalpy rates in agreement).
    for (key_rel, key_abs, idx, name) in [
        ("fig2.eff_dev_rel_hill1938", "fig2.eff_dev_abs_hill1938", 2, "Hill (1938)"),
        ("fig2.eff_dev_rel_hill1964", "fig2.eff_dev_abs_hill1964", 3, "Hill (1964)"),
    ] {
        let other = curves[idx].2;
        let pairs: Vec<(f64, f64)> = linspace(0.1 * F0, 0.9 * F0, 80)
            .into_iter()
            .filter_map(|f| Some((gs.at_force(f, F0, h0).efficiency?, other.at_force(f, F0, h0).efficiency?)))
            .collect();
        let rel = pairs.iter().map(|(a, b)| (a / b - 1.0).abs()).fold(0.0, f64::max);
        let abs = pairs.iter().map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        fig.checks.push(Check::new(
            key_rel,
            format!("max |eps / eps_{name} - 1| at equal force, 0.1-0.9 F_M,0"),
            "1",
            Some(0.10),
            rel,
        ));
        fig.checks.push(Check::new(
            key_abs,
            format!("max |eps - eps_{name}| at equal force, 0.1-0.9 F_M,0"),
            "1",
            Some(0.10),
            abs,
        ));
    }
    // "Our model reasonably approximates Hill's measured enthalpy rates for
    // F_M > F_M,0/10 or |dl_M/dt| < 2/3 l_M,max": the deviation at those bounds.
    let hill = curves[2].2;
    let at_f = gs.at_force(F0 / 10.0, F0, h0).enthalpy_excess / hill.at_force(F0 / 10.0, F0, h0).enthalpy_excess - 1.0;
    fig.checks.push(Check::new(
        "fig2.enthalpy_dev_f0_10",
        "(H-h_0)/(H-h_0)_Hill1938 - 1 at F_M = F_M,0/10",
        "1",
        None,
        at_f,
    ));
    let v23 = -2.0 / 3.0 * gs.v_max(F0);
    let at_v = gs.at_velocity(v23, F0, h0).unwrap().enthalpy_excess
        / hill.at_velocity(v23, F0, h0).unwrap().enthalpy_excess
        - 1.0;
    fig.checks.push(Check::new(
        "fig2.enthalpy_dev_2_3_vmax",
        "(H-h_0)/(H-h_0)_Hill1938 - 1 at dl_M/dt = -2/3 l_M,max",
        "1",
        None,
        at_v,
    ));
    for (key, idx, what) in [
        ("fig2.enthalpy_peak_gs", 0, "force of the largest H - h_0 of this model / F_M,0"),
        ("fig2.enthalpy_peak_hill1964", 3, "force of the largest H - h_0 of Hill (1964) / F_M,0"),
    ] {
        let col = by_force.xy("f_m", &format!("enthalpy_excess_{}", curves[idx].0));
        let peak = col.iter().copied().fold((0.0, f64::NEG_INFINITY), |b, p| if p.1 > b.1 { p } else { b });
        fig.checks.push(Check::new(key, what, "1", None, peak.0 / F0));
    }
    fig.tables.push(("fig2-force.csv".into(), by_force));
    fig.tables.push(("fig2-velocity.csv".into(), by_velocity));
    fig
}

/// The muscles of the time-domain sweeps: key, legend, scenario `muscle` object.
pub fn sweep_muscles() -> Vec<(&'static str, &'static str, Value)> {
    let serial = json!({"law": "linear", "slack_length": 0.01, "stiffness": 30000.0});
    vec![
        (
            "gearing",
            "gearing kappa 0.2",
            json!({"f_ae_max": F0, "d_pde_max": 1000.0, "r_pde": 0.01, "serial": serial, "c_h0": C_H0,
                   "closure": {"type": "gearing", "kappa": 0.2}}),
        ),
        (
            "equilibrium_r02",
            "C.1 R_PDE 0.2",
            json!({"f_ae_max": F0, "d_pde_max": 1000.0, "r_pde": 0.2, "serial": serial}),
        ),
        (
            "equilibrium_r001",
            "C.1 R_PDE 0.01",
            json!({"f_ae_max": F0, "d_pde_max": 1000.0, "r_pde": 0.01, "serial": serial}),
        ),
    ]
}

/// Target forces of the sweeps in N: 0.1 to 0.9 `F_M,0`.
pub fn sweep_forces() -> Vec<f64> {
    (1..=9).map(|k| 0.1 * k as f64 * F0).collect()
}

/// The time-domain sweeps, their tables, charts and checks, appended to `fig`.
pub fn add_time_domain(fig: &mut Figure) -> Result<(), PaperError> {
    let mut enthalpy =
        Chart::new("Fig. 2 time-domain check: H - h_0 at the end of isovelocity ramps", "F_M (N)", "H - h_0 (W)");
    // The equilibrium closure at R_PDE = 0.01 reaches about 90 W, forty times the others:
    // it gets its own panel so that the other two are not squashed flat.
    let mut enthalpy_r001 =
        Chart::new("Fig. 2 time-domain check: H - h_0, C.1 at R_PDE 0.01 (own scale)", "F_M (N)", "H - h_0 (W)");
    let mut efficiency = Chart::new(
        "Fig. 2 time-domain check: efficiency at the end of isovelocity ramps",
        "F_M (N)",
        "efficiency eps_M (1)",
    );
    let colors = ["#1f77b4", "#d62728", "#2ca02c"];
    for ((key, legend, muscle), color) in sweep_muscles().into_iter().zip(colors) {
        let points = timedomain::sweep(&muscle, &sweep_forces())?;
        let table = sweep_table(&points);
        // Closed-form curve of the same closure, through the same force range.
        let reference = timedomain::sweep_scenario(&muscle, -1e-3).0;
        let problem = sedof_core::problem::Problem::new(
            &sedof_core::scenario::Scenario::from_value(&reference).map_err(|e| PaperError(e.to_string()))?,
        )
        .map_err(|e| PaperError(e.to_string()))?;
        let hill = problem.hill();
        let c_h0 = problem.muscle().c_h0();
        let closed: Vec<_> = linspace(0.0, F0, GRID).into_iter().map(|f| hill.steady_at_force(f, F0, c_h0)).collect();
        let panel = if key == "equilibrium_r001" { &mut enthalpy_r001 } else { &mut enthalpy };
        panel.push(
            Series::new(
                format!("{legend} closed"),
                closed.iter().map(|p| (p.f_m, p.enthalpy_rate - p.maintenance_heat)).collect(),
                Style::Line,
            )
            .color(color),
        );
        panel.push(
            Series::new(
                format!("{legend} run"),
                points.iter().map(|p| (p.f_m, p.enthalpy_excess)).collect(),
                Style::Markers,
            )
            .color(color),
        );
        efficiency.push(
            Series::new(
                format!("{legend} closed"),
                closed.iter().filter_map(|p| Some((p.f_m, p.efficiency?))).collect(),
                Style::Line,
            )
            .color(color),
        );
        efficiency.push(
            Series::new(
                format!("{legend} run"),
                points.iter().filter_map(|p| Some((p.f_m, p.efficiency?))).collect(),
                Style::Markers,
            )
            .color(color),
        );
        let what = format!("time domain vs closed form ({legend}): max relative deviation of F_M, H - h_0, eps");
        let key_dev: &'static str = match key {
            "gearing" => "fig2.td_dev_gearing",
            "equilibrium_r02" => "fig2.td_dev_equilibrium_r02",
            _ => "fig2.td_dev_equilibrium_r001",
        };
        fig.checks.push(Check::new(key_dev, what, "1", None, timedomain::max_deviation(&points)));
        let kappa_key: &'static str = match key {
            "gearing" => "fig2.td_kappa_eff_gearing",
            "equilibrium_r02" => "fig2.td_kappa_eff_equilibrium_r02",
            _ => "fig2.td_kappa_eff_equilibrium_r001",
        };
        let k = points.iter().filter_map(|p| p.kappa_eff).map(f64::abs).fold(0.0, f64::max);
        fig.checks.push(Check::new(
            kappa_key,
            format!("largest |kappa_eff| at the end of the ramps ({legend})"),
            "1",
            None,
            k,
        ));
        fig.tables.push((format!("fig2-td-{key}.csv"), table));
    }
    crate::headroom(&mut efficiency);
    fig.charts.push(("fig2-td-enthalpy.svg".into(), enthalpy));
    fig.charts.push(("fig2-td-enthalpy-r001.svg".into(), enthalpy_r001));
    fig.charts.push(("fig2-td-efficiency.svg".into(), efficiency));
    Ok(())
}

fn sweep_table(points: &[SweepPoint]) -> Table {
    let cols = [
        "v_m",
        "ramp",
        "f_m",
        "enthalpy_excess",
        "h0",
        "efficiency",
        "kappa_eff",
        "se_share",
        "settle",
        "f_m_closed",
        "enthalpy_excess_closed",
        "efficiency_closed",
    ];
    let mut t = Table::new(cols.iter().map(|c| c.to_string()).collect());
    for p in points {
        t.push(vec![
            Some(p.v_cmd),
            Some(p.ramp),
            Some(p.f_m),
            Some(p.enthalpy_excess),
            Some(p.h0),
            p.efficiency,
            p.kappa_eff,
            p.se_share,
            Some(p.settle),
            Some(p.closed.f_m),
            Some(p.closed.enthalpy_rate - p.closed.maintenance_heat),
            p.closed.efficiency,
        ]);
    }
    t
}

/// The whole of Fig. 2: closed forms and the time-domain check.
pub fn figure() -> Result<Figure, PaperError> {
    let mut fig = closed_form();
    add_time_domain(&mut fig)?;
    Ok(fig)
}

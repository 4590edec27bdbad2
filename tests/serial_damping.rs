//! Serial damping (issue 9; seed paper Section 4.1): a damper `d_SE` parallel to the SE,
//! `F_M = F_SE + d_SE · dl_SE/dt = F_AE + d_PDE(F_M) · (dl_M/dt - dl_SE/dt)`, with
//! `d_SE = d_se_max · ((1 - r_se) · F_AE / F_AE,max + r_se)`. The derivation is in
//! `docs/model.md`.
//!
//! Every expected value here comes from a closed form derived in the test or from an
//! independent run of the undamped model (Eq. C.1), never from the damped code itself.

use crate::common::*;
use sedof_core::problem::Sample;
use serde_json::{json, Value};

fn shipped(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(scenario(name)).unwrap()).unwrap()
}

/// Largest `|a - b|` of one quantity over two runs on the same output grid.
fn max_diff(a: &[Sample], b: &[Sample], f: impl Fn(&Sample) -> f64) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (f(x) - f(y)).abs()).fold(0.0, f64::max)
}

/// Bisection for the root of a function that changes sign on `[lo, hi]`.
fn bisect(mut lo: f64, mut hi: f64, g: impl Fn(f64) -> f64) -> f64 {
    let g_lo = g(lo);
    assert!(g_lo * g(hi) <= 0.0, "no sign change on [{lo}, {hi}]");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo.min(hi) || mid >= lo.max(hi) {
            break;
        }
        if (g(mid) < 0.0) == (g_lo < 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Guards the root choice of the quadratic in `dl_SE/dt` (eval.rs): the root taken must
/// tend to Eq. (C.1) as `d_se_max -> 0`. Full time series of three protocols (kinematic
/// with an activation step, an isovelocity ramp, an inertial quick release) are compared
/// with the undamped runs; the difference must shrink in proportion to `d_se_max` (a
/// regular first-order perturbation: the SDE force is `d_SE · dl_SE/dt`).
#[test]
fn vanishing_serial_damping_reproduces_eq_c1_runs() {
    for name in ["isometric-tetanus.json", "isovelocity-ramp.json", "quick-release.json"] {
        let mut base = shipped(name);
        base["output"] = json!({"rate": 2000});
        if name == "quick-release.json" {
            // The shipped 500 g is thrown by the SE recoil faster than the AE can follow:
            // the SE goes slack for 11 ms, where any serial damper would push (a stop,
            // tests/impossible.rs). 1 kg keeps the SE taut, so the limit is regular.
            base["protocol"]["mass"] = json!(1.0);
        }
        let undamped = run_samples(&base);
        let f_max = base["muscle"]["f_ae_max"].as_f64().unwrap();
        let mut errs = Vec::new();
        for d in [0.1, 0.01, 0.001] {
            let mut v = base.clone();
            v["muscle"]["serial_damping"] = json!({"d_se_max": d, "r_se": 0.01});
            let damped = run_samples(&v);
            let e_f = max_diff(&undamped, &damped, |s| s.state.f_m);
            let e_l = max_diff(&undamped, &damped, |s| s.state.l_se);
            let e_v = max_diff(&undamped, &damped, |s| s.state.v_m);
            errs.push((d, e_f, e_l, e_v));
        }
        eprintln!("{name}: (d_se_max, max|dF_M| N, max|dl_SE| m, max|dv_M| m/s) = {errs:?}");
        for w in errs.windows(2) {
            let (_, f0, l0, _) = w[0];
            let (_, f1, l1, _) = w[1];
            // Tenfold smaller damping: about tenfold smaller deviation (first order).
            assert!(f1 < 0.2 * f0 && f1 > 0.05 * f0, "{name}: F_M deviation {f0:e} -> {f1:e}");
            assert!(l1 < 0.2 * l0, "{name}: l_SE deviation {l0:e} -> {l1:e}");
        }
        let (_, f_last, l_last, _) = errs[2];
        assert!(f_last < 2e-4 * f_max, "{name}: F_M deviation {f_last:e} N at d_se_max = 0.001");
        // The same bound on the elastic force k_SE · Δl_SE.
        let k_se = base["muscle"]["serial"]["stiffness"].as_f64().unwrap();
        assert!(k_se * l_last < 2e-4 * f_max, "{name}: l_SE deviation {l_last:e} m at d_se_max = 0.001");
    }
}

/// The analytic damped-SE case: linear SE (stiffness k), plateau force-length, q = 1
/// (so F_AE and d_SE = c are constant), isometric, started off equilibrium through
/// `initial.l_se`. With e = F_M - F_AE, D(F) = d_PDE(F) = D* + a·(F - F_AE),
/// D* = d_PDE(F_AE), a = D_PDE,max (1 - R_PDE) / F_AE,max:
///
/// * force balance: `e = -D(F_M) · dl_SE/dt`, and `F_SE = F_M - c · dl_SE/dt`, so the SE
///   force is `F_SE = F_AE + e + c·e / (D* + a·e)`;
/// * `dF_SE/dt = k · dl_SE/dt = -k·e / (D* + a·e)` together with
///   `dF_SE/de = 1 + c·D* / (D* + a·e)²` gives a separable ODE whose integral is
///   `k·t = (D* + c)·ln(e0/e) + a·(e0 - e) + c·ln((D* + a·e) / (D* + a·e0))`.
///
/// For small offsets this is a first-order relaxation with the combined time constant
/// `tau = (d_PDE(F_AE) + d_SE) / k_SE`: the PDE and the SDE act in series-sum on the one
/// SE spring. The relative error of that linearisation is bounded by `a·|e0| / D*`.
#[test]
fn damped_se_relaxes_by_its_closed_form() {
    let (f_max, d_max, r_pde, k, slack, c) = (30.0, 1000.0, 0.01, 30000.0, 0.01, 500.0);
    let a = d_max * (1.0 - r_pde) / f_max;
    let d_star = d_max; // d_PDE(F_AE) at F_AE = F_AE,max
    let l_eq = slack + f_max / k;
    let scenario = |l_se0: f64| {
        json!({
            "name": "damped-se-relaxation", "duration": 0.3,
            "muscle": {"f_ae_max": f_max, "d_pde_max": d_max, "r_pde": r_pde,
                       "serial": {"law": "linear", "slack_length": slack, "stiffness": k},
                       // r_se is irrelevant at q = 1 (d_SE = d_se_max); 0.2 so that a
                       // wrong evaluation point of d_SE would show.
                       "serial_damping": {"d_se_max": c, "r_se": 0.2}},
            "activation": 1.0,
            "protocol": {"type": "isometric", "length": 0.06},
            "initial": {"l_se": l_se0},
            "output": {"rate": 2000}
        })
    };
    // F_SE - F_AE as a function of e (the parametrisation above), and its inverse.
    let ds_of_e = |e: f64| e + c * e / (d_star + a * e);
    let e_of_ds = |ds: f64| bisect(ds, 0.0, |e| ds_of_e(e) - ds);
    let t_of_e = |e: f64, e0: f64| {
        ((d_star + c) * (e0 / e).ln() + a * (e0 - e) + c * ((d_star + a * e) / (d_star + a * e0)).ln()) / k
    };

    // Large offset (F_SE = 15 N below F_AE = 30 N): the exact implicit solution.
    let l0 = slack + 15.0 / k;
    let samples = run_samples(&scenario(l0));
    let e0 = e_of_ds(k * (l0 - slack) - f_max);
    // Solver tolerance rtol = 1e-8 on l_SE ~ 0.011 m, times k, with a margin of 10.
    let tol = 10.0 * k * 1e-8 * l_eq;
    let mut worst: f64 = 0.0;
    for s in &samples {
        let e_sim = s.state.f_m - s.state.f_ae;
        let e_exact = if s.state.t == 0.0 { e0 } else { bisect(e0, e0 * 1e-12, |e| t_of_e(e, e0) - s.state.t) };
        worst = worst.max((e_sim - e_exact).abs());
        // The elastic force follows from e by the same parametrisation.
        assert!((s.state.f_se - (f_max + ds_of_e(e_exact))).abs() < tol, "t = {}: F_SE", s.state.t);
    }
    eprintln!("large offset: e0 = {e0:.6} N, max |e_sim - e_exact| = {worst:e} N (tol {tol:e})");
    assert!(worst < tol, "max |F_M - F_M,exact| = {worst:e} N");

    // Small offset (0.3 N): the exponential with the combined time constant.
    let tau = (d_star + c) / k; // 50 ms; without the SDE it would be 33 ms
    let l0 = l_eq - 0.3 / k;
    let samples = run_samples(&scenario(l0));
    let e0 = e_of_ds(-0.3);
    let lin_rel = a * e0.abs() / d_star;
    let (mut worst, mut excess, mut undamped): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for s in samples.iter().filter(|s| s.state.t <= 5.0 * tau) {
        let e_sim = s.state.f_m - s.state.f_ae;
        let e_lin = e0 * (-s.state.t / tau).exp();
        worst = worst.max((e_sim - e_lin).abs() / e0.abs());
        excess = excess.max((e_sim - e_lin).abs() - (1.1 * lin_rel * e_lin.abs() + tol));
        let e_wrong = e0 * (-s.state.t * k / d_star).exp();
        undamped = undamped.max((e_sim - e_wrong).abs() / e0.abs());
    }
    eprintln!(
        "small offset: tau = {tau} s, max |e_sim - e0·exp(-t/tau)| / |e0| = {worst:e} (linearisation bound a|e0|/D* = {lin_rel:e}); with the undamped time constant instead: {undamped:e}"
    );
    assert!(excess <= 0.0, "deviation from the exponential exceeds its bound by {excess:e} N");
    // The test discriminates: the undamped time constant d_PDE/k_SE misses by far.
    assert!(undamped > 20.0 * lin_rel, "{undamped:e}");
}

/// Guards the root choice far from the `d_SE -> 0` limit. Lengthening at 0.1 m/s, 3.3
/// times `B = F_AE,max / (D_PDE,max (1 - R_PDE))` (Eq. 14), with `d_se_max = 1000 N·s/m`
/// makes the linear coefficient of the quadratic negative (`p1 < 0` while
/// `v_M > B (1 + d_PDE(F_SE)/d_SE)`), where the root of smaller magnitude is the
/// unphysical one: a negative PDE coefficient and a compressive muscle force (this is what
/// an earlier version returned: F_M = -8.8 N right after the ramp start). Every sample
/// must satisfy both force balances with the damper laws evaluated here independently,
/// and keep `d_PDE > 0`, i.e. `dl_AE/dt < B`.
#[test]
fn fast_lengthening_with_a_large_serial_damper_keeps_the_physical_root() {
    let (f_max, d_max, r_pde, d_se_max, r_se, v) = (30.0, 1000.0, 0.01, 1000.0, 0.1, 0.1);
    let b = f_max / (d_max * (1.0 - r_pde));
    let v_json = json!({
        "name": "fast-lengthening-sde", "duration": 0.3,
        "muscle": {"f_ae_max": f_max, "d_pde_max": d_max, "r_pde": r_pde,
                   "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0},
                   "serial_damping": {"d_se_max": d_se_max, "r_se": r_se}},
        "activation": 1.0,
        "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.2, "velocity": v, "stop": 0.3},
        "output": {"rate": 10000}
    });
    let samples = run_samples(&v_json);
    let mut saw_negative_p1 = false;
    for s in &samples {
        let m = s.state;
        let d_pde = d_max * ((1.0 - r_pde) * m.f_m / f_max + r_pde); // Eq. (4) at F_M
        let d_se = d_se_max * ((1.0 - r_se) * m.f_ae / f_max + r_se);
        let scale = 1e-9 * m.f_m.abs().max(1.0);
        assert!(
            m.f_m > 0.0 && d_pde > 0.0 && m.v_ae < b,
            "t = {}: F_M = {}, d_PDE = {d_pde}, v_AE = {}",
            m.t,
            m.f_m,
            m.v_ae
        );
        assert!((m.d_pde - d_pde).abs() < 1e-9 * d_pde, "t = {}", m.t);
        assert!((m.d_se - d_se).abs() < 1e-9 * d_se, "t = {}", m.t);
        assert!((m.f_m - (m.f_ae + d_pde * m.v_ae)).abs() < scale, "t = {}: AE + PDE balance", m.t);
        assert!((m.f_m - (m.f_se + d_se * m.v_se)).abs() < scale, "t = {}: SE + SDE balance", m.t);
        let d0 = d_max * ((1.0 - r_pde) * m.f_se / f_max + r_pde);
        saw_negative_p1 |= d_se * (1.0 - v / b) + d0 < 0.0 && m.v_m == v;
    }
    assert!(saw_negative_p1, "the run never reached the p1 < 0 regime it is meant to guard");
    // No steady state beyond B: the force keeps rising through the ramp.
    let f = |t: f64| samples.iter().find(|s| (s.state.t - t).abs() < 1e-9).unwrap().state.f_m;
    assert!(f(0.25) > f(0.2) && f(0.3) > f(0.25));
}

/// Under a force clamp with serial damping `l_SE` is a state and the quick-release recoil
/// becomes a relaxation: `d_SE · dl_SE/dt = F_clamp - k·(l_SE - slack)`, so
/// `l_SE(t) = l_c + (l_SE(t_r) - l_c) · exp(-(t - t_r) · k / d_SE)` with
/// `l_c = slack + F_clamp / k` (q = 1 on a plateau keeps d_SE constant). Its dissipation
/// `Q_SDE = ∫ (k·Δl·e^(-t/tau))² / d_SE dt = k·Δl²/2` does not depend on d_SE and equals
/// the energy the undamped model books as lost at the jump (`F·Δl - ΔE_SE`).
#[test]
fn force_clamp_recoil_through_the_damper() {
    let (k, slack, force, c, t_r) = (30000.0, 0.01, 10.0, 30.0, 0.05);
    let mut v = json!({
        "name": "clamp-recoil", "duration": 0.1,
        "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.01,
                   "serial": {"law": "linear", "slack_length": slack, "stiffness": k}},
        "activation": 1.0,
        "protocol": {"type": "isotonic", "length": 0.06, "release": t_r, "force": force},
        "output": {"rate": 10000}
    });
    let undamped = run_samples(&v);
    v["muscle"]["serial_damping"] = json!({"d_se_max": c, "r_se": 0.5});
    let damped = run_samples(&v);
    let l_r = slack + 30.0 / k; // isometric equilibrium before the release
    let l_c = slack + force / k;
    let tau = c / k;
    let mut worst: f64 = 0.0;
    for s in damped.iter().filter(|s| s.state.t >= t_r) {
        let l_exact = l_c + (l_r - l_c) * (-(s.state.t - t_r) / tau).exp();
        worst = worst.max((s.state.l_se - l_exact).abs());
        assert_eq!(s.state.f_m, force);
    }
    assert!(worst < 1e-9, "max |l_SE - closed form| = {worst:e} m");
    let half_k_dl2 = 0.5 * k * (l_r - l_c).powi(2);
    let q_sde = damped.last().unwrap().q_sde;
    let q_jump = undamped.last().unwrap().q_events;
    eprintln!("recoil: k·Δl²/2 = {half_k_dl2:e} J, Q_SDE = {q_sde:e} J, undamped jump loss = {q_jump:e} J");
    // After 50 tau the remaining exp(-100) is nothing; the rest is quadrature error.
    assert!((q_sde / half_k_dl2 - 1.0).abs() < 1e-6);
    assert!((q_jump / half_k_dl2 - 1.0).abs() < 1e-9);
    // The AE does not see the damper: same shortening in both runs.
    let dv = max_diff(&undamped, &damped, |s| s.state.l_ae);
    assert!(dv < 1e-10, "l_AE differs by {dv:e} m");
}

/// CSV columns by name.
fn csv_columns(path: &std::path::Path, names: &[&str]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').map(crate::common::bare).collect();
    let idx: Vec<usize> = names.iter().map(|n| header.iter().position(|h| h == n).unwrap()).collect();
    let mut cols = vec![Vec::new(); names.len()];
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        for (c, &i) in cols.iter_mut().zip(&idx) {
            c.push(cells[i].parse().unwrap());
        }
    }
    cols
}

/// Zero crossings of a sampled signal (linear interpolation), ignoring values within
/// `noise` of zero so that round-off on a settled signal does not count.
fn zero_crossings(t: &[f64], x: &[f64], noise: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut last: Option<(f64, f64)> = None;
    for (&ti, &xi) in t.iter().zip(x) {
        if xi.abs() <= noise {
            continue;
        }
        if let Some((tl, xl)) = last {
            if xl * xi < 0.0 {
                out.push(tl - xl * (ti - tl) / (xi - xl));
            }
        }
        last = Some((ti, xi));
    }
    out
}

/// `|Σ x_k e^{-2πi f t_k}| Δt`: the amplitude spectrum of a sampled window at `f`.
fn dft_amplitude(t: &[f64], x: &[f64], f: f64) -> f64 {
    let dt = t[1] - t[0];
    let (mut re, mut im) = (0.0, 0.0);
    for (&ti, &xi) in t.iter().zip(x) {
        let w = 2.0 * std::f64::consts::PI * f * ti;
        re += xi * w.cos();
        im -= xi * w.sin();
    }
    (re * re + im * im).sqrt() * dt
}

/// Quick release against a 2.5 kg mass (the two shipped scenarios), measured from the
/// CSV output. After the release the load settles where F_M = m·g; the signal is
/// `F_M - m·g` over the 0.4 s after the release.
///
/// Stated frequency: the mass on the SE spring, `f0 = sqrt(k_SE/m) / (2π) = 17.4 Hz`.
/// Linearising Eq. (C.1) with the mass about steady shortening at F_M = m·g (q = 1,
/// plateau) gives `F'' + (k_SE·D_PDE,max / d_PDE(mg)²)·F' + (k_SE/m)·(F - mg) = 0`, a
/// damping ratio `zeta = sqrt(k_SE·m) / (2·d_PDE(mg)²/D_PDE,max) = 0.20` and a ringing
/// frequency `f_d = f0·sqrt(1 - zeta²) = 17.1 Hz`. The undamped run must ring at f_d;
/// the damped run must show no oscillation above `1/T = 2.5 Hz` (fewer than two zero
/// crossings in the window T = 0.4 s: any oscillation of frequency f ≥ 1/T crosses zero
/// at least twice) and no spectral peak at f_d.
#[test]
fn serial_damping_removes_quick_release_ringing() {
    let dir = tempfile::tempdir().unwrap();
    let (k, m, g, f_max, d_max, r_pde, t_rel) = (30000.0, 2.5, 9.81, 30.0, 1000.0, 0.01, 0.2);
    let weight: f64 = m * g;
    let d_mg = d_max * ((1.0 - r_pde) * weight / f_max + r_pde);
    let f0 = (k / m).sqrt() / (2.0 * std::f64::consts::PI);
    let d_eff = d_mg * d_mg / d_max; // the damper the mass-SE mode sees (docs/model.md)
    let zeta = (k * m).sqrt() / (2.0 * d_eff);
    let f_d = f0 * (1.0 - zeta * zeta).sqrt();

    // The damped scenario's d_se_max was chosen to make the linearised mode overdamped:
    // with c = d_SE, D_s = c + d_eff, the mode has trace -(k + c·d_eff/m)/D_s and
    // determinant k·d_eff/(m·D_s); real eigenvalues need trace² > 4·det.
    let c = 1000.0;
    let d_s = c + d_eff;
    let trace = (k + c * d_eff / m) / d_s;
    let det = k * d_eff / (m * d_s);
    assert!(trace * trace > 4.0 * det, "d_se_max = {c} does not overdamp the mass-SE mode");

    let mut measured = Vec::new();
    for (name, damped) in [("quick-release-ringing.json", false), ("quick-release-serial-damping.json", true)] {
        let csv = dir.path().join("out.csv");
        let o = sedof(dir.path(), &["run", scenario(name).to_str().unwrap(), "--csv", csv.to_str().unwrap(), "--json"]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let summary = json(&o);
        assert!(summary["energy"]["relative_residual"].as_f64().unwrap() < 1e-8, "{name}: energy balance");
        let cols = csv_columns(&csv, &["t", "f_m", "q_sde", "p_sde", "w_m", "w_ae", "q_pde", "e_se", "residual"]);
        let (t, f_m) = (&cols[0], &cols[1]);
        let after: Vec<usize> = (0..t.len()).filter(|&i| t[i] > t_rel).collect();
        let tw: Vec<f64> = after.iter().map(|&i| t[i] - t_rel).collect();
        let x: Vec<f64> = after.iter().map(|&i| f_m[i] - weight).collect();
        let window = tw.last().unwrap() - tw[0];
        let zc = zero_crossings(&tw, &x, 1e-6);
        let peak = dft_amplitude(&tw, &x, f_d) / dft_amplitude(&tw, &x, f_d / 2.0);
        eprintln!("{name}: {} zero crossings in {window:.3} s, |X(f_d)|/|X(f_d/2)| = {peak:.3}", zc.len());
        if damped {
            assert!(zc.len() <= 1, "{name}: {} zero crossings: it oscillates", zc.len());
            assert!(peak < 1.1, "{name}: spectral peak {peak} at f_d");
            // Energy balance with the serial damper, from the output columns:
            // W_M = W_AE + Q_PDE + Q_SDE + ΔE_SE, and Q_SDE is the integral of P_SDE.
            let n = t.len() - 1;
            let balance = cols[4][n] - (cols[5][n] + cols[6][n] + cols[2][n] + cols[7][n] - cols[7][0]);
            assert!(balance.abs() < 1e-9 * cols[5][n].abs(), "balance {balance:e} J");
            let trapz: f64 = (1..t.len()).map(|i| 0.5 * (cols[3][i] + cols[3][i - 1]) * (t[i] - t[i - 1])).sum();
            assert!(cols[2][n] > 1e-4, "the damper dissipates: Q_SDE = {} J", cols[2][n]);
            assert!((trapz / cols[2][n] - 1.0).abs() < 1e-3, "Q_SDE {} vs ∫P_SDE {trapz}", cols[2][n]);
        } else {
            assert!(zc.len() >= 8, "{name}: only {} zero crossings: it does not ring", zc.len());
            assert!(peak > 2.0, "{name}: no spectral peak at f_d ({peak})");
            // Half periods from successive crossings after the first one.
            let halves: Vec<f64> = zc.windows(2).skip(1).map(|w| w[1] - w[0]).collect();
            let f_meas = 1.0 / (2.0 * halves.iter().sum::<f64>() / halves.len() as f64);
            measured.push(f_meas);
            eprintln!("{name}: rings at {f_meas:.3} Hz; f0 = {f0:.3} Hz, zeta = {zeta:.3}, f_d = {f_d:.3} Hz");
            assert!((f_meas / f_d - 1.0).abs() < 0.02, "ringing at {f_meas} Hz, predicted {f_d} Hz");
        }
    }
    assert_eq!(measured.len(), 1);
}

/// Length steps across a damper need an infinite force, and the gearing closure has no SE
/// dynamics to damp: both are invalid input (exit 2) naming the field.
#[test]
fn serial_damping_rejects_length_steps_and_gearing() {
    let dir = tempfile::tempdir().unwrap();
    let mut v = shipped("length-steps.json");
    v["muscle"]["serial_damping"] = json!({"d_se_max": 10.0, "r_se": 0.1});
    let path = dir.path().join("steps.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let o = sedof(dir.path(), &["run", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("serial damping"), "{}", stderr(&o));

    let mut v = shipped("gearing-median-piglet.json");
    v["muscle"]["serial_damping"] = json!({"d_se_max": 10.0, "r_se": 0.1});
    std::fs::write(&path, v.to_string()).unwrap();
    let o = sedof(dir.path(), &["run", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("muscle.serial_damping"), "{}", stderr(&o));

    let mut v = shipped("quick-release.json");
    v["muscle"]["serial_damping"] = json!({"d_se_max": -1.0, "r_se": 0.0});
    std::fs::write(&path, v.to_string()).unwrap();
    let o = sedof(dir.path(), &["run", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("muscle.serial_damping.d_se_max") && err.contains("muscle.serial_damping.r_se"), "{err}");
}

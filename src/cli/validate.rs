//! `sedof validate`: the project's validation suite as one command (see
//! `docs/validation.md`). Every row is a check with the expected value, the obtained
//! value, the tolerance and a verdict; the exit code is 0 only if every row passes.
//!
//! Groups:
//! * `paper`: the reference numbers of Appendix B (Fig. 5), Section 3.1 and Fig. 3,
//!   from the closed forms (Eqs. 13-15, 11, 6, 25).
//! * `steady`: steady-state sweeps fitted with Eq. (10) against the closed forms: the
//!   equilibrium closure (Eq. C.1) at `R_PDE = 0.01` and `0.2` against Eqs. 13-14 at
//!   `kappa = 0`, and the gearing closure at `kappa = 0.2, 0.09, 0.29` against Eqs. 13-14.
//! * `bidirectional`: isotonic and isovelocity sweeps of the equilibrium closure agree.
//! * `energy`: every shipped scenario closes `W_M = W_AE + Q_PDE + Q_SDE + ΔE_SE + Q_events`.
//! * `integrators`: every method ends every shipped scenario in the same state.

use super::hill::chart;
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::Args;
use sedof_core::analytic::HillParams;
use sedof_core::integrate::{self, Control, NullSink, Report};
use sedof_core::problem::Problem;
use sedof_core::scenario::{Method, Scenario};
use sedof_hill::fit::rel_diff;
use sedof_hill::sweep::{self, Selection, Settle};
use sedof_hill::{Analysis, Options};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `sedof validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Print the table as JSON.
    #[arg(long)]
    pub json: bool,
    /// Folder of scenarios for the energy and integrator checks (default: the shipped
    /// scenarios compiled into sedof, so the command works from any folder).
    #[arg(long, value_name = "DIR")]
    pub scenarios: Option<PathBuf>,
    /// Also write the steady-state plots (SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
}

/// One row of the table.
#[derive(Debug, Clone)]
pub struct Check {
    /// Group (`paper`, `steady`, ...).
    pub group: &'static str,
    /// What is checked.
    pub name: String,
    /// Expected value.
    pub expected: f64,
    /// Obtained value.
    pub obtained: f64,
    /// Tolerance and its kind.
    pub tolerance: Tolerance,
}

/// How a row is judged.
#[derive(Debug, Clone, Copy)]
pub enum Tolerance {
    /// `|obtained - expected| <= tol · |expected|`.
    Relative(f64),
    /// `|obtained - expected| <= tol`.
    Absolute(f64),
    /// `obtained <= tol` (expected is the ideal, e.g. 0).
    AtMost(f64),
}

impl Check {
    /// Whether the row passes (NaN never does).
    pub fn pass(&self) -> bool {
        let d = (self.obtained - self.expected).abs();
        match self.tolerance {
            Tolerance::Relative(t) => d <= t * self.expected.abs(),
            Tolerance::Absolute(t) => d <= t,
            Tolerance::AtMost(t) => self.obtained <= t,
        }
    }

    fn tolerance_text(&self) -> String {
        match self.tolerance {
            Tolerance::Relative(t) => format!("rel {t:e}"),
            Tolerance::Absolute(t) => format!("abs {t:e}"),
            Tolerance::AtMost(t) => format!("<= {t:e}"),
        }
    }
}

/// Runs `sedof validate`.
pub fn run(args: &ValidateArgs) -> CliResult {
    let scenarios = shipped(args.scenarios.as_deref())?;
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).map_err(|e| CliError::runtime(anyhow!("--plots {}: {e}", dir.display())))?;
    }
    let mut checks = paper_checks();
    steady_checks(&mut checks, args.plots.as_deref()).map_err(CliError::runtime)?;
    run_checks(&mut checks, &scenarios);
    let failed = checks.iter().filter(|c| !c.pass()).count();
    if args.json {
        let rows: Vec<_> = checks
            .iter()
            .map(|c| {
                json!({"group": c.group, "check": c.name, "expected": c.expected, "obtained": num(c.obtained),
                       "tolerance": c.tolerance_text(), "pass": c.pass()})
            })
            .collect();
        let doc = json!({"checks": rows, "passed": failed == 0, "failed": failed, "total": checks.len()});
        println!("{}", serde_json::to_string_pretty(&doc).expect("JSON"));
    } else {
        print!("{}", markdown_table(&checks));
        println!("\n{} of {} checks passed", checks.len() - failed, checks.len());
    }
    if failed > 0 {
        eprintln!("sedof: {failed} validation check(s) failed:");
        for c in checks.iter().filter(|c| !c.pass()) {
            eprintln!(
                "  [{}] {}: expected {}, obtained {}, tolerance {}",
                c.group,
                c.name,
                c.expected,
                c.obtained,
                c.tolerance_text()
            );
        }
        return Ok(code::RUNTIME);
    }
    Ok(code::OK)
}

fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The table as Markdown (what `docs/validation.md` shows).
pub fn markdown_table(checks: &[Check]) -> String {
    let mut o =
        String::from("| group | check | expected | obtained | tolerance | verdict |\n|---|---|---|---|---|---|\n");
    for c in checks {
        o.push_str(&format!(
            "| {} | {} | {:.6e} | {:.6e} | {} | {} |\n",
            c.group,
            c.name,
            c.expected,
            c.obtained,
            c.tolerance_text(),
            if c.pass() { "pass" } else { "FAIL" }
        ));
    }
    o
}

/// The scenarios as (name, text): those of `--scenarios DIR`, else the compiled-in
/// top-level ones (the same files as `scenarios/*.json` in the repository).
fn shipped(dir: Option<&Path>) -> CliResult<Vec<(String, String)>> {
    let Some(dir) = dir else {
        let v = sedof_core::scenario::shipped::in_folder("").map(|s| (s.name().to_string(), s.text.to_string()));
        return Ok(v.collect());
    };
    let rd = std::fs::read_dir(dir)
        .map_err(|e| CliError::invalid(anyhow!("--scenarios = {}: cannot read the folder ({e})", dir.display())))?;
    let mut v: Vec<PathBuf> =
        rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|e| e == "json")).collect();
    v.sort();
    if v.is_empty() {
        return Err(CliError::invalid(anyhow!("--scenarios = {}: no *.json scenario files in it", dir.display())));
    }
    v.iter()
        .map(|p| {
            let name = p.file_stem().map_or("?".into(), |s| s.to_string_lossy().into_owned());
            let text = std::fs::read_to_string(p)
                .map_err(|e| CliError::invalid(anyhow!("--scenarios = {}: {}: {e}", dir.display(), p.display())))?;
            Ok((name, text))
        })
        .collect()
}

fn rel(group: &'static str, name: impl Into<String>, expected: f64, obtained: f64, tol: f64) -> Check {
    Check { group, name: name.into(), expected, obtained, tolerance: Tolerance::Relative(tol) }
}

/// The paper's printed numbers (rounded in the paper, hence the tolerances).
fn paper_checks() -> Vec<Check> {
    let mut c = Vec::new();
    let b = HillParams { f_ae_max: 30.0, d_pde_max: 2200.0, r_pde: 0.0, kappa: 0.09 };
    let v6 = b.velocity(6.0, 30.0);
    c.push(rel("paper", "App. B: l_M,max (m/s), kappa 0.09, D 2200", 0.152, b.v_max(30.0), 5e-3));
    c.push(rel("paper", "App. B: A_rel", 0.1, b.a_rel(30.0), 2e-2));
    c.push(rel("paper", "App. B: dl_M/dt at F_M = 6 N (m/s)", -0.040, v6, 5e-3));
    c.push(rel("paper", "App. B: dl_SE/dt at F_M = 6 N (m/s)", -0.0036, b.kappa * v6, 1e-2));
    c.push(rel("paper", "App. B: F_AE at F_M = 6 N (N)", 22.0, b.f_ae(v6, 30.0), 5e-3));
    let m = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.0, kappa: 0.2 };
    c.push(rel("paper", "Sec. 3.1: l_M,max (m/s), R_PDE 0", 0.15, m.v_max(30.0), 1e-12));
    c.push(rel("paper", "Sec. 3.1: A_rel, R_PDE 0", 0.25, m.a_rel(30.0), 1e-12));
    c.push(rel("paper", "Sec. 3.1: c_h0 = A_rel^2 (Eq. 25)", 0.0625, m.c_h0(30.0), 1e-12));
    let m1 = HillParams { r_pde: 0.01, ..m };
    c.push(rel("paper", "Sec. 3.1: l_M,max (m/s), R_PDE 0.01", 0.144, m1.v_max(30.0), 5e-3));
    // Fig. 3: kappa·D fixed at 198 N s/m (R = 0.01) makes Eq. 15 reduce to
    // l_M,max = F_AE,max / (D (R + kappa (1 - R))), which depends only slightly on kappa
    // (the caption's remark); Eqs. 13-15 are checked against that reduced form.
    for kappa in [0.09, 0.20, 0.29] {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 198.0 / kappa, r_pde: 0.01, kappa };
        let expected = 30.0 / (p.d_pde_max * (0.01 + kappa * 0.99));
        c.push(rel(
            "paper",
            format!("Fig. 3: l_M,max (m/s) at kappa {kappa}, kappa*D = 198"),
            expected,
            p.v_max(30.0),
            1e-12,
        ));
    }
    c
}

fn median(d_pde_max: f64, r_pde: f64, closure: &str) -> Scenario {
    let text = format!(
        r#"{{"name": "median", "duration": 0.1,
        "muscle": {{"f_ae_max": 30, "d_pde_max": {d_pde_max}, "r_pde": {r_pde},
                   "serial": {{"law": "linear", "slack_length": 0.01, "stiffness": 30000}}{closure}}},
        "activation": 1.0, "protocol": {{"type": "isometric", "length": 0.06}}}}"#
    );
    Scenario::from_json(&text).expect("the built-in validation muscle is valid")
}

fn steady_checks(c: &mut Vec<Check>, plots: Option<&Path>) -> anyhow::Result<()> {
    let threads = sweep::default_threads();
    let settle = Settle::default();
    let mut cases: Vec<(String, Scenario, f64, f64)> = Vec::new();
    for r in [0.01, 0.2] {
        cases.push((format!("equilibrium R_PDE {r}"), median(1000.0, r, ""), 5e-3, 1e-3));
    }
    for (kappa, d) in [(0.2, 1000.0), (0.09, 198.0 / 0.09), (0.29, 198.0 / 0.29)] {
        let closure = format!(r#", "closure": {{"type": "gearing", "kappa": {kappa}}}"#);
        cases.push((format!("gearing kappa {kappa}"), median(d, 0.01, &closure), 1e-3, 1e-3));
    }
    for (label, s, tol_ab, tol_f0) in cases {
        let a = Analysis::run(
            &s,
            &Options { selection: Selection::Both, points: 8, settle, paper_kappa: None, threads, record: false },
            None,
            &|| {},
        )
        .map_err(|e| anyhow!("steady-state sweep {label}: {e}"))?;
        let settled = a.points.iter().filter(|p| p.settled).count();
        c.push(Check {
            group: "steady",
            name: format!("{label}: runs settled"),
            expected: a.points.len() as f64,
            obtained: settled as f64,
            tolerance: Tolerance::Absolute(0.0),
        });
        let (fa, fb, ff) = a.fit.as_ref().map_or((f64::NAN, f64::NAN, f64::NAN), |f| (f.a, f.b, f.f_m0));
        c.push(rel("steady", format!("{label}: fitted A (N) vs Eq. 13"), a.predicted_a(), fa, tol_ab));
        c.push(rel("steady", format!("{label}: fitted B (m/s) vs Eq. 14"), a.predicted_b(), fb, tol_ab));
        c.push(rel("steady", format!("{label}: fitted F_M,0 (N)"), a.setup.f_m0, ff, tol_f0));
        if label.starts_with("equilibrium") {
            if let Some((i, v)) = &a.by_mode {
                let get = |f: &Result<sedof_hill::fit::HillFit, _>, k: usize| {
                    f.as_ref().map_or(f64::NAN, |f| [f.a, f.b, f.f_m0][k])
                };
                for (k, name) in ["A", "B", "F_M,0"].iter().enumerate() {
                    let (x, y) = (get(i, k), get(v, k));
                    c.push(Check {
                        group: "bidirectional",
                        name: format!("{label}: {name} isovelocity vs isotonic (relative difference)"),
                        expected: 0.0,
                        obtained: rel_diff(y, x).abs(),
                        tolerance: Tolerance::AtMost(5e-3),
                    });
                }
            }
        }
        if let Some(dir) = plots {
            let file = dir.join(format!("hill-{}.svg", label.replace([' ', '.'], "-").replace("--", "-")));
            let title = format!("Steady states, {label} (median piglet muscle)");
            std::fs::write(&file, chart(&a, &title).to_svg()).map_err(|e| anyhow!("{}: {e}", file.display()))?;
        }
    }
    Ok(())
}

fn run_one(s: &Scenario) -> Result<Report, String> {
    let p = Problem::new(s.clone()).map_err(|e| e.to_string())?;
    Ok(integrate::run(&p, &mut NullSink, &Control::default()))
}

fn run_checks(c: &mut Vec<Check>, files: &[(String, String)]) {
    for (name, text) in files {
        let loaded = Scenario::from_json(text);
        let scenario = match loaded {
            Ok(s) => s,
            Err(_) => {
                c.push(Check {
                    group: "energy",
                    name: format!("{name}: loads"),
                    expected: 1.0,
                    obtained: 0.0,
                    tolerance: Tolerance::Absolute(0.0),
                });
                continue;
            }
        };
        let base = run_one(&scenario);
        let residual = match &base {
            Ok(r) if r.outcome.is_ok() => r.relative_residual(),
            _ => f64::NAN,
        };
        c.push(Check {
            group: "energy",
            name: format!("{name}: relative energy-balance residual"),
            expected: 0.0,
            obtained: residual,
            tolerance: Tolerance::AtMost(1e-6),
        });
        let Ok(reference) = base else { continue };
        let Some(ref_last) = reference.last else {
            continue;
        };
        let f_scale = scenario.muscle.f_ae_max;
        let mut worst_f: f64 = 0.0;
        let mut worst_l: f64 = 0.0;
        let mut failed = Vec::new();
        for method in Method::ALL {
            let mut s = scenario.clone();
            s.solver.method = method;
            match run_one(&s) {
                Ok(r) if r.outcome.is_ok() => {
                    let l = r.last.expect("a completed run has a last sample");
                    worst_f = worst_f.max((l.s.f_m - ref_last.s.f_m).abs() / f_scale);
                    worst_l = worst_l.max((l.s.l_m - ref_last.s.l_m).abs().max((l.s.l_se - ref_last.s.l_se).abs()));
                }
                _ => failed.push(method.name()),
            }
        }
        let label = if failed.is_empty() { String::new() } else { format!(" (failed: {})", failed.join(", ")) };
        c.push(Check {
            group: "integrators",
            name: format!("{name}: max |ΔF_M| / F_AE,max at the end over {} methods{label}", Method::ALL.len()),
            expected: 0.0,
            obtained: if failed.is_empty() { worst_f } else { f64::NAN },
            tolerance: Tolerance::AtMost(1e-5),
        });
        c.push(Check {
            group: "integrators",
            name: format!("{name}: max |Δl_M|, |Δl_SE| (m) at the end over the methods"),
            expected: 0.0,
            obtained: if failed.is_empty() { worst_l } else { f64::NAN },
            tolerance: Tolerance::AtMost(1e-7),
        });
    }
}

//! `sedof analytic`: the paper's closed forms without a simulation — Hill's `A` and `B`
//! (Eqs. 13-14), `A_rel`, `l_M,max` (Eq. 15), the maintenance heat coefficient `c_h0`
//! (Eq. 25 by default, `A_rel²`), and the steady curves of velocity (Eq. 11), enthalpy
//! rate (Eq. 20) and efficiency (Eq. 21) against force. Defaults: the median piglet
//! muscle of the paper's Section 3.1 (30 N, kappa 0.2, 1000 N·s/m, R_PDE 0).

use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::Args;
use sedof_core::analytic::HillParams;
use sedof_output::atomic::AtomicFile;
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `sedof analytic`.
#[derive(Debug, Args)]
pub struct AnalyticArgs {
    /// Gearing ratio kappa in [0, 1).
    #[arg(long, default_value_t = 0.2)]
    pub kappa: f64,
    /// F_AE,max in N (> 0).
    #[arg(long, default_value_t = 30.0, value_name = "N")]
    pub f_ae_max: f64,
    /// D_PDE,max in N·s/m (> 0).
    #[arg(long, default_value_t = 1000.0, value_name = "N*s/m")]
    pub d_pde_max: f64,
    /// R_PDE in [0, 1).
    #[arg(long, default_value_t = 0.0)]
    pub r_pde: f64,
    /// Isometric force F_M,0 in N (> 0; default F_AE,max, i.e. full activation at the
    /// plateau).
    #[arg(long, value_name = "N")]
    pub f_m0: Option<f64>,
    /// Maintenance heat coefficient c_h0 (>= 0; default A_rel², Eq. 25).
    #[arg(long)]
    pub c_h0: Option<f64>,
    /// Print JSON (keys a, b, a_rel, v_max, c_h0, ...) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the steady curves against force (0 to F_M,0, 101 rows) as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// Runs `sedof analytic`.
pub fn run(args: &AnalyticArgs) -> CliResult {
    let f_m0 = args.f_m0.unwrap_or(args.f_ae_max);
    let mut bad = Vec::new();
    let mut need = |ok: bool, msg: String| {
        if !ok {
            bad.push(msg);
        }
    };
    need(
        args.kappa.is_finite() && (0.0..1.0).contains(&args.kappa),
        format!("--kappa = {}: must be in [0, 1)", args.kappa),
    );
    need(args.f_ae_max.is_finite() && args.f_ae_max > 0.0, format!("--f-ae-max = {}: must be > 0", args.f_ae_max));
    need(args.d_pde_max.is_finite() && args.d_pde_max > 0.0, format!("--d-pde-max = {}: must be > 0", args.d_pde_max));
    need(
        args.r_pde.is_finite() && (0.0..1.0).contains(&args.r_pde),
        format!("--r-pde = {}: must be in [0, 1)", args.r_pde),
    );
    need(f_m0.is_finite() && f_m0 > 0.0, format!("--f-m0 = {f_m0}: must be > 0"));
    if let Some(c) = args.c_h0 {
        need(c.is_finite() && c >= 0.0, format!("--c-h0 = {c}: must be >= 0"));
    }
    if bad.is_empty() && args.kappa == 0.0 && args.r_pde == 0.0 {
        bad.push(
            "--kappa = 0 with --r-pde = 0: A = 0 (Eq. 13) and l_M,max is infinite; give kappa > 0 or r_pde > 0".into(),
        );
    }
    if !bad.is_empty() {
        return Err(CliError::invalid(anyhow!("{}", bad.join("\n"))));
    }
    let p = HillParams { f_ae_max: args.f_ae_max, d_pde_max: args.d_pde_max, r_pde: args.r_pde, kappa: args.kappa };
    let c_h0 = args.c_h0.unwrap_or_else(|| p.c_h0(f_m0));
    let h0 = p.maintenance_heat(c_h0, f_m0);
    if let Some(path) = &args.csv {
        write_csv(path, &p, f_m0, c_h0).map_err(|e| CliError::runtime(anyhow!("--csv {}: {e}", path.display())))?;
    }
    if args.json {
        let doc = json!({
            "inputs": {"kappa": p.kappa, "f_ae_max": p.f_ae_max, "d_pde_max": p.d_pde_max, "r_pde": p.r_pde, "f_m0": f_m0},
            "a": p.a(f_m0), "b": p.b(), "a_rel": p.a_rel(f_m0), "v_max": p.v_max(f_m0), "c_h0": c_h0,
            "maintenance_heat": h0, "kappa_d_pde_max": p.kappa * p.d_pde_max,
        });
        println!("{}", serde_json::to_string_pretty(&doc).expect("JSON"));
    } else {
        println!(
            "Closed forms (kappa = {}, F_AE,max = {} N, D_PDE,max = {} N*s/m, R_PDE = {}, F_M,0 = {} N)",
            p.kappa, p.f_ae_max, p.d_pde_max, p.r_pde, f_m0
        );
        println!("  A        = {:.6} N      (Eq. 13)", p.a(f_m0));
        println!("  B        = {:.6} m/s    (Eq. 14)", p.b());
        println!("  A_rel    = {:.6}", p.a_rel(f_m0));
        println!("  l_M,max  = {:.6} m/s    (Eq. 15)", p.v_max(f_m0));
        println!("  c_h0     = {:.6}        ({})", c_h0, if args.c_h0.is_some() { "given" } else { "A_rel², Eq. 25" });
        println!("  h_0      = {:.6} W      (Eq. 22)", h0);
    }
    Ok(code::OK)
}

fn write_csv(path: &std::path::Path, p: &HillParams, f_m0: f64, c_h0: f64) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    let w = f.writer();
    // One header row `name [unit]`, numbers in their shortest round-trip form (as every
    // CSV sedof writes).
    writeln!(
        w,
        "f_m [N],v_m [m/s],shortening_velocity [m/s],f_ae [N],v_se [m/s],power [W],shortening_heat [W],maintenance_heat [W],enthalpy_rate [W],efficiency [1]"
    )?;
    for i in 0..=100 {
        let force = f_m0 * i as f64 / 100.0;
        let s = p.steady_at_force(force, f_m0, c_h0);
        let cells = [
            Some(s.f_m),
            Some(s.v_m),
            Some(-s.v_m),
            Some(s.f_ae),
            Some(s.v_se),
            Some(-s.f_m * s.v_m),
            Some(s.shortening_heat),
            Some(s.maintenance_heat),
            Some(s.enthalpy_rate),
            s.efficiency,
        ];
        let cells: Vec<String> = cells.iter().map(|c| c.map_or(String::new(), sedof_output::shortest)).collect();
        writeln!(w, "{}", cells.join(","))?;
    }
    f.commit()
}

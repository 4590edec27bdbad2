//! `sedof analytic [SCEN]`: the paper's closed forms without a simulation — Hill's `A`
//! and `B` (Eqs. 13-14), `A_rel`, `l_M,max` (Eq. 15), the maintenance heat coefficient
//! `c_h0` (Eqs. 23-25; built in `sedof_hill::closed_forms`, which the Python package
//! shares), and the steady curves of velocity (Eq. 11),
//! enthalpy rate (Eq. 20) and efficiency (Eq. 21) against force.
//!
//! With a scenario file the muscle is the scenario's, at the operating point `sedof hill`
//! sweeps: full activation, the isometric equilibrium at the protocol's initial length,
//! `F_M,0 = F_AE,max · f_L(l_AE,0)`, and the closure's kappa (0 under Eq. C.1, whose
//! steady states have `dl_SE/dt = 0`). Without one, the flags describe the muscle; their
//! defaults are the paper's median piglet muscle of Section 3.1 under gearing (30 N,
//! kappa 0.2, 1000 N·s/m, R_PDE 0).

use super::load;
use crate::cli::stdout::say;
use crate::error::{code, CliError, CliResult};
use anyhow::anyhow;
use clap::Args;
use sedof_core::analytic::HillParams;
use sedof_core::scenario::Scenario;
use sedof_hill::closed_forms::{ClosedForms, BOTH_ZERO};
use sedof_output::atomic::AtomicFile;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `sedof analytic`.
#[derive(Debug, Args)]
pub struct AnalyticArgs {
    /// Scenario file whose muscle is evaluated (instead of the muscle flags below).
    pub scenario: Option<PathBuf>,
    /// Override a scenario field by its dotted path (as in `sedof run`). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE", requires = "scenario")]
    pub sets: Vec<String>,
    /// Gearing ratio kappa in [0, 1) [default: 0.2].
    #[arg(long, conflicts_with = "scenario")]
    pub kappa: Option<f64>,
    /// F_AE,max in N (> 0) [default: 30].
    #[arg(long, value_name = "N", conflicts_with = "scenario")]
    pub f_ae_max: Option<f64>,
    /// D_PDE,max in N·s/m (> 0) [default: 1000].
    #[arg(long, value_name = "N*s/m", conflicts_with = "scenario")]
    pub d_pde_max: Option<f64>,
    /// R_PDE in [0, 1) [default: 0].
    #[arg(long, conflicts_with = "scenario")]
    pub r_pde: Option<f64>,
    /// Isometric force F_M,0 in N (> 0; default F_AE,max, i.e. full activation at the
    /// plateau).
    #[arg(long, value_name = "N", conflicts_with = "scenario")]
    pub f_m0: Option<f64>,
    /// Maintenance heat coefficient c_h0 (>= 0; default: the scenario's `muscle.c_h0`, else
    /// (kappa/(1-kappa))² for kappa > 0 and (R/(1-R))² at kappa = 0, Eqs. 23-25).
    #[arg(long)]
    pub c_h0: Option<f64>,
    /// Print JSON (keys closure, a, b, a_rel, v_max, c_h0, ...) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the steady curves against force (0 to F_M,0, 101 rows) as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// Runs `sedof analytic`.
pub fn run(args: &AnalyticArgs) -> CliResult {
    let mut s = match &args.scenario {
        Some(path) => from_scenario(path, &args.sets)?,
        None => from_flags(args)?,
    };
    if let Some(c) = args.c_h0 {
        s = s.with_c_h0(c).map_err(|rule| CliError::invalid(anyhow!("--c-h0 = {c}: {rule}")))?;
    }
    let (p, f_m0, c_h0) = (&s.p, s.f_m0, s.c_h0);
    let h0 = s.maintenance_heat();
    if let Some(path) = &args.csv {
        write_csv(path, p, f_m0, c_h0).map_err(|e| CliError::runtime(anyhow!("--csv {}: {e}", path.display())))?;
    }
    let closure = s.closure_name();
    if args.json {
        say!("{}", serde_json::to_string_pretty(&s.to_json()).expect("JSON"));
    } else {
        if let Some(name) = &s.scenario {
            say!("Scenario {name}: {closure} closure at full activation and its operating length");
        }
        say!(
            "Closed forms ({closure}, kappa = {}, F_AE,max = {} N, D_PDE,max = {} N*s/m, R_PDE = {}, F_M,0 = {} N)",
            p.kappa,
            p.f_ae_max,
            p.d_pde_max,
            p.r_pde,
            f_m0
        );
        say!("  A        = {:.6} N      (Eq. 13)", p.a(f_m0));
        say!("  B        = {:.6} m/s    (Eq. 14)", p.b());
        say!("  A_rel    = {:.6}", p.a_rel(f_m0));
        say!("  l_M,max  = {:.6} m/s    (Eq. 15)", p.v_max(f_m0));
        say!("  c_h0     = {:.6}        ({})", c_h0, s.c_h0_source);
        say!("  h_0      = {:.6} W      (Eq. 22)", h0);
    }
    Ok(code::OK)
}

fn from_scenario(path: &std::path::Path, sets: &[String]) -> CliResult<ClosedForms> {
    let (value, _) = load::read_value(path, sets)?;
    let scenario = Scenario::from_value(&value).map_err(|e| CliError::invalid(anyhow!("{}: {e}", path.display())))?;
    ClosedForms::of_scenario(&scenario).map_err(|e| CliError::invalid(anyhow!("{}: {e}", path.display())))
}

fn from_flags(args: &AnalyticArgs) -> CliResult<ClosedForms> {
    let (kappa, f_ae_max, d_pde_max, r_pde) = (
        args.kappa.unwrap_or(0.2),
        args.f_ae_max.unwrap_or(30.0),
        args.d_pde_max.unwrap_or(1000.0),
        args.r_pde.unwrap_or(0.0),
    );
    ClosedForms::of_params(kappa, f_ae_max, d_pde_max, r_pde, args.f_m0).map_err(|bad| {
        if bad.is_empty() {
            return CliError::invalid(anyhow!(
                "--kappa = 0 with --r-pde = 0: {BOTH_ZERO}; give kappa > 0 or r_pde > 0"
            ));
        }
        let lines: Vec<String> =
            bad.iter().map(|b| format!("--{} = {}: {}", b.name.replace('_', "-"), b.value, b.rule)).collect();
        CliError::invalid(anyhow!("{}", lines.join("\n")))
    })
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

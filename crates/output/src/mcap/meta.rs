//! The MCAP metadata records `scenario`, `model` and `run`. Values are strings (MCAP
//! metadata is a string map); numbers are written as their shortest round-trip decimal,
//! so `value.parse::<f64>()` gives back the exact number.

use crate::number::write_f64;
use mcap::records::Metadata;
use sedof_core::integrate::Report;
use sedof_core::problem::RunHeader;
use std::collections::BTreeMap;

/// What the `run` record reports.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RunInfo<'a> {
    /// The run's report.
    pub report: &'a Report,
    /// Samples the scenario asks for, `floor(duration · rate) + 1`.
    pub expected_samples: u64,
    /// The `sedof` version that made the file.
    pub version: &'a str,
    /// Wall-clock time of the run in s; only with `--record-timing`, since it makes two
    /// runs of one scenario differ.
    pub wall_time_s: Option<f64>,
}

fn num(x: f64) -> String {
    let mut out = Vec::with_capacity(24);
    write_f64(&mut out, x);
    String::from_utf8(out).expect("numbers are ASCII")
}

struct Rec(BTreeMap<String, String>);

impl Rec {
    fn new() -> Self {
        Rec(BTreeMap::new())
    }
    fn s(&mut self, k: &str, v: impl Into<String>) -> &mut Self {
        self.0.insert(k.to_string(), v.into());
        self
    }
    fn n(&mut self, k: &str, v: f64) -> &mut Self {
        self.s(k, num(v))
    }
    fn i(&mut self, k: &str, v: u64) -> &mut Self {
        self.s(k, v.to_string())
    }
    fn done(&mut self, name: &str) -> Metadata {
        Metadata { name: name.to_string(), metadata: std::mem::take(&mut self.0) }
    }
}

/// Where the `model` record's equations come from (its `equations` entry, also a field of
/// `/run/info`).
pub(crate) const MODEL_EQUATIONS: &str =
    "hill_a: Eq. 13, hill_b: Eq. 14, v_max = l_M,max: Eq. 15, all at f_m0 = F_AE,max; \
     kappa is the gearing ratio (Eq. 8), 0 for the equilibrium closure, whose steady states \
     have dl_SE/dt = 0; c_h0: Eq. 22";

/// Where `c_h0` came from (the `model` record's `c_h0_source`).
pub(crate) fn c_h0_source(given: bool) -> &'static str {
    if given {
        "scenario"
    } else {
        "default A_rel^2 of the closure's curvature parameter (Eqs. 23-25)"
    }
}

/// `scenario` and `model`, written when the run begins.
pub(crate) fn start_records(run: &RunHeader) -> [Metadata; 2] {
    let mut r = Rec::new();
    r.s("name", run.name.clone())
        .s("description", run.description.clone())
        .s("resolved", run.resolved.clone())
        .n("duration", run.duration)
        .n("rate", run.rate)
        .i("expected_samples", run.expected_samples)
        .s("protocol", run.protocol)
        .s("units", r#"{"duration":"s","rate":"1/s"}"#);
    let scenario = r.done("scenario");

    // The closed forms at full activation and optimal length, F_M,0 = F_AE,max.
    let c = &run.closed_forms;
    let hill = c.hill;
    let mut m = Rec::new();
    m.s("closure", c.closure)
        .n("kappa", hill.kappa)
        .n("f_ae_max", hill.f_ae_max)
        .n("d_pde_max", hill.d_pde_max)
        .n("r_pde", hill.r_pde)
        .n("f_m0", c.f_m0)
        .n("hill_a", c.hill_a)
        .n("hill_b", c.hill_b)
        .n("hill_a_rel", c.hill_a_rel)
        .n("v_max", c.v_max)
        .n("c_h0", c.c_h0)
        .s("c_h0_source", c_h0_source(c.c_h0_given))
        .s("equations", MODEL_EQUATIONS)
        .s(
            "units",
            r#"{"kappa":"1","f_ae_max":"N","d_pde_max":"N*s/m","r_pde":"1","f_m0":"N","hill_a":"N","hill_b":"m/s","hill_a_rel":"1","v_max":"m/s","c_h0":"1"}"#,
        );
    [scenario, m.done("model")]
}

/// `run`, written when the file is finished.
pub(crate) fn run_record(run: &RunInfo<'_>) -> Metadata {
    let rep = run.report;
    let mut r = Rec::new();
    let status = match &rep.outcome {
        Ok(()) => "completed",
        Err(e) if e.kind() == "interrupted" => "interrupted",
        Err(_) => "failed",
    };
    r.s("sedof_version", run.version)
        .s("status", status)
        .i("samples", rep.samples)
        .i("expected_samples", run.expected_samples)
        .i("events", rep.events)
        .s("method", rep.method.name())
        .i("steps", rep.stats.steps)
        .i("rejected", rep.stats.rejected)
        .i("rhs_evals", rep.stats.rhs_evals)
        .i("switches", rep.stats.switches)
        .i("phases", rep.stats.phases)
        .n("energy_max_abs_residual", rep.max_residual)
        .n("energy_max_term", rep.max_energy_term)
        .n("energy_relative_residual", rep.relative_residual());
    if let Some(last) = &rep.last {
        r.n("end_time", last.state.t);
    }
    if let Err(e) = &rep.outcome {
        r.s("error_kind", e.kind()).s("error_message", e.to_string());
        if let Some(t) = e.time() {
            r.n("error_time", t);
        }
    }
    if let Some(w) = run.wall_time_s {
        r.n("wall_time_s", w);
    }
    r.s(
        "units",
        r#"{"end_time":"s","error_time":"s","wall_time_s":"s","energy_max_abs_residual":"J","energy_max_term":"J","energy_relative_residual":"1"}"#,
    );
    r.done("run")
}

//! `/run/info`: what the run is, as one message at `t = 0`.
//!
//! The same facts are in the file's `scenario` and `model` metadata records and in the
//! scenario attachment, but a viewer such as Lichtblick shows neither metadata nor
//! attachments; a message is what every panel can show. The fields: the scenario's name,
//! description, protocol and resolved JSON (every default filled in, as a string), the
//! run's duration, output rate, integration method and scene rate, and the `model` record's entries: the closure and its `kappa` (Eq. 8),
//! `F_AE,max`, `D_PDE,max`, `R_PDE`, Hill's `a`, `b` and `l_M,max` at
//! `F_M,0 = F_AE,max` (Eqs. 13-15) and `c_h0` (Eq. 22) with where it came from. Names and
//! units are those of the metadata; the schema is generated from [`INFO`] like every
//! other channel's (JSON Schema or protobuf descriptor).

use super::field::{f, Field, Get};
use super::meta::{c_h0_source, MODEL_EQUATIONS};
use super::scene::SCENE_RATE;
use sedof_core::problem::RunHeader;

/// The `/run/info` message of a run.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Info {
    pub name: String,
    pub description: String,
    pub protocol: &'static str,
    pub resolved: String,
    pub duration: f64,
    pub rate: f64,
    pub method: &'static str,
    pub closure: &'static str,
    pub kappa: f64,
    pub f_ae_max: f64,
    pub d_pde_max: f64,
    pub r_pde: f64,
    pub f_m0: f64,
    pub hill_a: f64,
    pub hill_b: f64,
    pub hill_a_rel: f64,
    pub v_max: f64,
    pub c_h0: f64,
    pub c_h0_source: &'static str,
    pub version: &'static str,
    /// The unit of every field, as a JSON object (shown by a raw-message panel).
    pub units: String,
}

impl Info {
    /// The message of a run with header `run` (the same in both encodings).
    pub fn of(run: &RunHeader) -> Self {
        let c = &run.closed_forms;
        Info {
            name: run.name.clone(),
            description: run.description.clone(),
            protocol: run.protocol,
            resolved: run.resolved.clone(),
            duration: run.duration,
            rate: run.rate,
            method: run.method.name(),
            closure: c.closure,
            kappa: c.hill.kappa,
            f_ae_max: c.hill.f_ae_max,
            d_pde_max: c.hill.d_pde_max,
            r_pde: c.hill.r_pde,
            f_m0: c.f_m0,
            hill_a: c.hill_a,
            hill_b: c.hill_b,
            hill_a_rel: c.hill_a_rel,
            v_max: c.v_max,
            c_h0: c.c_h0,
            c_h0_source: c_h0_source(c.c_h0_given),
            version: run.version,
            units: units(),
        }
    }
}

/// `{"field": "unit", ...}` for every field of [`INFO`], in field order.
fn units() -> String {
    let pairs: Vec<String> = INFO
        .iter()
        .map(|fd| format!("{}:{}", serde_json::Value::from(fd.name), serde_json::Value::from(fd.unit)))
        .collect();
    format!("{{{}}}", pairs.join(","))
}

/// The channel's fields, in message order.
pub(crate) const INFO: &[Field<Info>] = &[
    f("t", "s", "Simulation time of the message (always 0)", Get::Num(|_| 0.0)),
    f("scenario", "1", "Scenario name", Get::Str(|i| &i.name, &[])),
    f("description", "1", "Scenario description (empty when it has none)", Get::Str(|i| &i.description, &[])),
    f("protocol", "1", "Protocol kind (isometric, isovelocity, length_steps, ...)", Get::Str(|i| i.protocol, &[])),
    f("duration", "s", "Simulated time", Get::Num(|i| i.duration)),
    f("rate", "1/s", "Output rate: samples per second of the sampled channels", Get::Num(|i| i.rate)),
    f("scene_rate", "1/s", "Most messages per second of /muscle/scene", Get::Num(|_| SCENE_RATE)),
    f("method", "1", "Integration method asked for", Get::Str(|i| i.method, &[])),
    f("closure", "1", "Closure of the model: equilibrium or gearing (Eq. 8)", Get::Str(|i| i.closure, &[])),
    f("kappa", "1", "Gearing ratio kappa (Eq. 8); 0 for the equilibrium closure", Get::Num(|i| i.kappa)),
    f("f_ae_max", "N", "Isometric force of the active element at full activation", Get::Num(|i| i.f_ae_max)),
    f("d_pde_max", "N*s/m", "Damping coefficient of the parallel damper at full force", Get::Num(|i| i.d_pde_max)),
    f("r_pde", "1", "Force-independent share of the parallel damping", Get::Num(|i| i.r_pde)),
    f("f_m0", "N", "F_M,0 = F_AE,max, where the closed forms are taken", Get::Num(|i| i.f_m0)),
    f("hill_a", "N", "Hill's a (Eq. 13) at F_M,0", Get::Num(|i| i.hill_a)),
    f("hill_b", "m/s", "Hill's b (Eq. 14) at F_M,0", Get::Num(|i| i.hill_b)),
    f("hill_a_rel", "1", "a / F_M,0", Get::Num(|i| i.hill_a_rel)),
    f("v_max", "m/s", "Maximum shortening speed l_M,max (Eq. 15) at F_M,0", Get::Num(|i| i.v_max)),
    f("c_h0", "1", "Maintenance heat coefficient c_h0 (Eq. 22)", Get::Num(|i| i.c_h0)),
    f("c_h0_source", "1", "Where c_h0 comes from", Get::Str(|i| i.c_h0_source, &[])),
    f("equations", "1", "Equations of the closed forms", Get::Str(|_| MODEL_EQUATIONS, &[])),
    f("resolved", "1", "The scenario with every default filled in, as compact JSON", Get::Str(|i| &i.resolved, &[])),
    f("sedof_version", "1", "Version of sedof that wrote the file", Get::Str(|i| i.version, &[])),
    f("units", "1", "Unit of every field of this message, as a JSON object", Get::Str(|i| &i.units, &[])),
];

#[cfg(test)]
mod tests {
    use super::*;
    use sedof_core::scenario::Scenario;

    /// Every `model` metadata entry is a field of `/run/info` with the same value.
    #[test]
    fn the_message_carries_every_model_entry_with_its_value() {
        let text = include_str!("../../../../bench/scenarios/quick-release-1s.json");
        let run = RunHeader::of(&Scenario::from_json(text).unwrap());
        let info = Info::of(&run);
        let [_, model] = super::super::meta::start_records(&run);
        // Numbers as values (the metadata writes `1.0` where a table writes `1`).
        let value = |name: &str| {
            INFO.iter().find(|fd| fd.name == name).map(|fd| match &fd.get {
                Get::Num(g) => g(&info).to_string(),
                Get::Str(g, _) => g(&info).to_string(),
                _ => unreachable!("no other kinds here"),
            })
        };
        for (k, v) in &model.metadata {
            if k == "units" {
                continue;
            }
            let want = v.parse::<f64>().map_or(v.clone(), |x| x.to_string());
            assert_eq!(value(k).as_deref(), Some(want.as_str()), "{k}");
        }
        assert_eq!(value("scenario").unwrap(), run.name);
        assert_eq!(value("resolved").unwrap(), run.resolved);
        assert_eq!(value("protocol").unwrap(), "inertial");
        assert_eq!(value("t").unwrap(), "0");
        let units: serde_json::Value = serde_json::from_str(&value("units").unwrap()).unwrap();
        assert_eq!(units.as_object().unwrap().len(), INFO.len());
        assert_eq!(
            (units["hill_a"].as_str(), units["d_pde_max"].as_str(), units["rate"].as_str()),
            (Some("N"), Some("N*s/m"), Some("1/s"))
        );
    }
}

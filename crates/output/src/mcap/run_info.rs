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

/// `{"field": "unit", ...}` for every field of [`INFO`], in field order (built once).
fn units() -> &'static str {
    static UNITS: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    UNITS.get_or_init(|| {
        let pairs: Vec<String> = INFO
            .iter()
            .map(|fd| format!("{}:{}", serde_json::Value::from(fd.name), serde_json::Value::from(fd.unit)))
            .collect();
        format!("{{{}}}", pairs.join(","))
    })
}

/// The channel's fields, in message order, read from the run's header.
pub(crate) const INFO: &[Field<RunHeader>] = &[
    f("t", "s", "Simulation time of the message (always 0)", Get::Num(|_| 0.0)),
    f("scenario", "1", "Scenario name", Get::Str(|h| &h.name, &[])),
    f("description", "1", "Scenario description (empty when it has none)", Get::Str(|h| &h.description, &[])),
    f("protocol", "1", "Protocol kind (isometric, isovelocity, length_steps, ...)", Get::Str(|h| h.protocol, &[])),
    f("duration", "s", "Simulated time", Get::Num(|h| h.duration)),
    f("rate", "1/s", "Output rate: samples per second of the sampled channels", Get::Num(|h| h.rate)),
    f("scene_rate", "1/s", "Most messages per second of /muscle/scene", Get::Num(|_| SCENE_RATE)),
    f("method", "1", "Integration method asked for", Get::Str(|h| h.method.name(), &[])),
    f(
        "closure",
        "1",
        "Closure of the model: equilibrium or gearing (Eq. 8)",
        Get::Str(|h| h.closed_forms.closure, &[]),
    ),
    f(
        "kappa",
        "1",
        "Gearing ratio kappa (Eq. 8); 0 for the equilibrium closure",
        Get::Num(|h| h.closed_forms.hill.kappa),
    ),
    f(
        "f_ae_max",
        "N",
        "Isometric force of the active element at full activation",
        Get::Num(|h| h.closed_forms.hill.f_ae_max),
    ),
    f(
        "d_pde_max",
        "N*s/m",
        "Damping coefficient of the parallel damper at full force",
        Get::Num(|h| h.closed_forms.hill.d_pde_max),
    ),
    f("r_pde", "1", "Force-independent share of the parallel damping", Get::Num(|h| h.closed_forms.hill.r_pde)),
    f("f_m0", "N", "F_M,0 = F_AE,max, where the closed forms are taken", Get::Num(|h| h.closed_forms.f_m0)),
    f("hill_a", "N", "Hill's a (Eq. 13) at F_M,0", Get::Num(|h| h.closed_forms.hill_a)),
    f("hill_b", "m/s", "Hill's b (Eq. 14) at F_M,0", Get::Num(|h| h.closed_forms.hill_b)),
    f("hill_a_rel", "1", "a / F_M,0", Get::Num(|h| h.closed_forms.hill_a_rel)),
    f("v_max", "m/s", "Maximum shortening speed l_M,max (Eq. 15) at F_M,0", Get::Num(|h| h.closed_forms.v_max)),
    f("c_h0", "1", "Maintenance heat coefficient c_h0 (Eq. 22)", Get::Num(|h| h.closed_forms.c_h0)),
    f("c_h0_source", "1", "Where c_h0 comes from", Get::Str(|h| c_h0_source(h.closed_forms.c_h0_given), &[])),
    f("equations", "1", "Equations of the closed forms", Get::Str(|_| MODEL_EQUATIONS, &[])),
    f("resolved", "1", "The scenario with every default filled in, as compact JSON", Get::Str(|h| &h.resolved, &[])),
    f("sedof_version", "1", "Version of sedof that wrote the file", Get::Str(|h| h.version, &[])),
    f("units", "1", "Unit of every field of this message, as a JSON object", Get::Str(|_| units(), &[])),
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
        let [_, model] = super::super::meta::start_records(&run);
        // Numbers as values (the metadata writes `1.0` where a table writes `1`).
        let value = |name: &str| {
            INFO.iter().find(|fd| fd.name == name).map(|fd| match &fd.get {
                Get::Num(g) => g(&run).to_string(),
                Get::Str(g, _) => g(&run).to_string(),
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

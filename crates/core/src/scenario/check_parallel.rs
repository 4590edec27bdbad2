//! `muscle.parallel`: the optional parallel elastic element (issue 22), one of the laws
//! of `laws/parallel.rs` tagged by `law`. Absent means none (the paper's model).

use super::check_table::spring_table;
use super::read::{Issues, Obj, Rule};
use crate::laws::{ExponentialParallel, LinearParallel, ParallelLaw, PowerParallel};
use serde_json::Value;

/// Allowed values of `muscle.parallel.law`.
pub(super) const PARALLEL_LAWS: &[&str] = &["linear", "power", "exponential", "table"];

/// Checks `muscle.parallel`.
pub(super) fn parallel(v: &Value, is: &mut Issues) -> Option<ParallelLaw> {
    let mut o = Obj::new(v, "muscle.parallel", is)?;
    let law = o.tag("law", PARALLEL_LAWS, is);
    // A closure, so that a missing value (`?`) still lets `finish` report unknown fields.
    let out = (|| match law {
        Some("linear") => {
            let slack_length = o.num("slack_length", Rule::Positive, is);
            let stiffness = o.num("stiffness", Rule::Positive, is);
            Some(ParallelLaw::Linear(LinearParallel { slack_length: slack_length?, stiffness: stiffness? }))
        }
        Some("power") => {
            let slack_length = o.num("slack_length", Rule::Positive, is);
            let stiffness = o.num("stiffness", Rule::Positive, is);
            let exponent = match o.num("exponent", Rule::Positive, is) {
                Some(x) if x < 1.0 => {
                    is.push(
                        "muscle.parallel.exponent",
                        x,
                        "must be >= 1 (the force's slope must stay finite at the slack length)",
                    );
                    None
                }
                x => x,
            };
            Some(ParallelLaw::Power(PowerParallel {
                slack_length: slack_length?,
                stiffness: stiffness?,
                exponent: exponent?,
            }))
        }
        Some("exponential") => {
            let slack_length = o.num("slack_length", Rule::Positive, is);
            let force_at_strain = o.num("force_at_strain", Rule::Positive, is);
            let strain = o.num("strain", Rule::Positive, is);
            let shape = o.num("shape", Rule::Positive, is);
            Some(ParallelLaw::Exponential(ExponentialParallel {
                slack_length: slack_length?,
                force_at_strain: force_at_strain?,
                strain: strain?,
                shape: shape?,
            }))
        }
        Some("table") => {
            spring_table(&mut o, is, "a passive spring stiffens as it is stretched").map(ParallelLaw::Table)
        }
        Some(other) => o.unknown_tag("law", other, PARALLEL_LAWS, is),
        None => None,
    })();
    o.finish(is);
    out
}

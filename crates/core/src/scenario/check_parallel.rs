//! `muscle.parallel`: the optional parallel elastic element (issue 22), one of the laws
//! of `laws/parallel.rs` tagged by `law`. Absent means none (the paper's model).

use super::check_table::{interpolation, table_points};
use super::read::{Issues, Obj, Rule};
use crate::laws::{ExponentialParallel, LinearParallel, ParallelLaw, PowerParallel, Table};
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
            let interp = interpolation(&mut o, is);
            let pts = table_points(&mut o, is);
            let mut ok = pts.is_some() && interp.is_some();
            if let Some(pts) = &pts {
                if pts[0].1 != 0.0 {
                    is.push("muscle.parallel.points.0.1", pts[0].1, "must be 0 (the first point is the slack length)");
                    ok = false;
                }
                if pts[0].0 <= 0.0 {
                    is.push("muscle.parallel.points.0.0", pts[0].0, "must be > 0 (a slack length)");
                    ok = false;
                }
                for (i, w) in pts.windows(2).enumerate() {
                    if w[1].1 <= w[0].1 {
                        is.push(
                            &format!("muscle.parallel.points.{}.1", i + 1),
                            w[1].1,
                            format!("forces must increase strictly (previous {}): a passive spring stiffens as it is stretched", w[0].1),
                        );
                        ok = false;
                        break;
                    }
                }
            }
            if !ok {
                return None;
            }
            let pts = pts?;
            Some(ParallelLaw::Table(Table::new(
                pts.iter().map(|p| p.0).collect(),
                pts.iter().map(|p| p.1).collect(),
                interp?,
            )))
        }
        Some(other) => o.unknown_tag("law", other, PARALLEL_LAWS, is),
        None => None,
    })();
    o.finish(is);
    out
}

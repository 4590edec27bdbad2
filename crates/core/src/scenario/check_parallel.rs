//! `muscle.parallel`: the optional parallel elastic element (issue 22), one of the laws
//! of `laws/parallel.rs` tagged by `law`. Absent means none (the paper's model).
//!
//! The `power` law takes either its own constants (`slack_length`, `stiffness`,
//! `exponent`) or Haeufle et al.'s (2014) parameters (issue 35): the rest length
//! relative to `l_opt` (`rest_length_rel`, their `L_PEE,0`), the exponent (`exponent`,
//! their `nu_PEE`), and the force `force_rel · F_AE,max` reached at
//! `l_AE = stretch_rel · l_opt` (their `F_PEE` at `(1 + ΔW_limb,des) · l_opt`). Then
//! `l_s = rest_length_rel · l_opt` and
//! `K = force_rel · F_AE,max / (l_opt · (stretch_rel - rest_length_rel))^nu`.

use super::check_table::spring_table;
use super::read::{show, Issues, Obj, Rule};
use crate::laws::{ExponentialParallel, ForceLengthLaw, LinearParallel, ParallelLaw, PowerParallel};
use serde_json::Value;

/// Allowed values of `muscle.parallel.law`.
pub(super) const PARALLEL_LAWS: &[&str] = &["linear", "power", "exponential", "table"];

/// Haeufle et al.'s (2014) fields of the `power` law, the alternative to `slack_length`
/// and `stiffness`.
const HAEUFLE_FIELDS: [&str; 4] = ["rest_length_rel", "force_rel", "stretch_rel", "l_opt"];

/// Checks `muscle.parallel`; `f_ae_max` (`None` if invalid, already reported) and the
/// force-length law (whose bell `l_opt` is the default of Haeufle's form; `None` if
/// invalid) come from the muscle.
pub(super) fn parallel(
    v: &Value,
    f_ae_max: Option<f64>,
    force_length: Option<&ForceLengthLaw>,
    is: &mut Issues,
) -> Option<ParallelLaw> {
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
            let haeufle = v.as_object().is_some_and(|m| HAEUFLE_FIELDS.iter().any(|k| m.contains_key(*k)));
            // (slack length in m, force in N, stretch beyond slack in m at that force), or
            // (slack length, K, NaN) for the law's own constants.
            let form = if haeufle {
                haeufle_form(&mut o, f_ae_max, force_length, is)
            } else {
                let slack_length = o.num("slack_length", Rule::Positive, is);
                let stiffness = o.num("stiffness", Rule::Positive, is);
                slack_length.zip(stiffness).map(|(l, k)| (l, k, f64::NAN))
            };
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
            let ((slack_length, k_or_force, stretch), exponent) = (form?, exponent?);
            // Haeufle's K_PEE = F_PEE F_max / (l_opt (stretch_rel - L_PEE,0))^nu.
            let stiffness = if haeufle { k_or_force / stretch.powf(exponent) } else { k_or_force };
            Some(ParallelLaw::Power(PowerParallel { slack_length, stiffness, exponent }))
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

/// Checks Haeufle's fields of the `power` law, reporting every problem (`slack_length`
/// and `stiffness` beside them included), and returns the slack length
/// `rest_length_rel · l_opt` in m, the force `force_rel · F_AE,max` in N and the stretch
/// `(stretch_rel - rest_length_rel) · l_opt` in m at which it is reached.
fn haeufle_form(
    o: &mut Obj<'_>,
    f_ae_max: Option<f64>,
    force_length: Option<&ForceLengthLaw>,
    is: &mut Issues,
) -> Option<(f64, f64, f64)> {
    let mut mixed = false;
    for own in ["slack_length", "stiffness"] {
        if let Some(x) = o.get(own) {
            is.push(
                &o.path_of(own),
                show(x),
                "give either slack_length and stiffness or Haeufle et al.'s rest_length_rel, force_rel and stretch_rel (with l_opt), not both",
            );
            mixed = true;
        }
    }
    let rest = o.num("rest_length_rel", Rule::Positive, is);
    let force = o.num("force_rel", Rule::Positive, is);
    let stretch = o.num("stretch_rel", Rule::Positive, is);
    let l_opt = match o.opt_num("l_opt", Rule::Positive, is) {
        Ok(Some(l)) => Some(l),
        Ok(None) => match force_length {
            Some(ForceLengthLaw::Bell(b)) => Some(b.l_opt),
            Some(_) => {
                is.push(
                    &o.path_of("l_opt"),
                    "<missing>",
                    "is required with rest_length_rel unless muscle.force_length is a bell curve (whose l_opt is then used)",
                );
                None
            }
            None => None,
        },
        Err(()) => None,
    };
    let (rest, force, stretch, l_opt) = (rest?, force?, stretch?, l_opt?);
    if stretch <= rest {
        is.push(
            &o.path_of("stretch_rel"),
            stretch,
            format!("must be > rest_length_rel = {rest} (the force is reached beyond the rest length)"),
        );
        return None;
    }
    if mixed {
        return None;
    }
    Some((rest * l_opt, force * f_ae_max?, (stretch - rest) * l_opt))
}

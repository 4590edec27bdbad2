//! The sensitivity columns of `sedof run --sensitivity PATH` (issue 34): after the plain
//! CSV columns, one column `d(QUANTITY)/d(PATH) [UNIT]` per scenario path and quantity
//! that has a derivative, for example `d(f_m)/d(muscle.f_ae_max) [1]`.
//!
//! * **Which quantities.** Every column of a run with sensitivities
//!   ([`sedof_core::sensitivity::COLUMNS`], 36), whatever the scenario: a `d(f_pee)/d(…)`
//!   column exists without a parallel elastic element (and is zero), so the files of
//!   different scenarios line up. The order is by path (in the order given), then by
//!   quantity in the order of `COLUMNS`.
//! * **Units.** The quantity's unit (the quantity table's) over the path's SI unit
//!   ([`parameter_unit`]), with common factors cancelled ([`derivative_unit`]): `N` per
//!   `N·s/m` is `m/s`, `m` per `N/m` is `m^2/N`.
//! * **Values.** The derivatives of a run with forward sensitivities at full error control
//!   (`sedof_core::sensitivity::run_directions`), on the scenario's output grid, which is
//!   the plain run's: row `i` of the CSV takes sample `i` of the sensitivity run, and a row
//!   whose time differs is refused rather than written beside the wrong sample.

use crate::number::write_shortest;
use sedof_core::laws::ParallelLaw;
use sedof_core::problem::quantity;
use sedof_core::scenario::Scenario;
use sedof_core::sensitivity::{field_of, Field, Sensitivities, SensitivityError, COLUMNS};
use std::io;

/// The SI unit of the scenario value a path names (as `sedof schema` documents it).
pub fn parameter_unit(path: &str, scenario: &Scenario) -> Result<String, SensitivityError> {
    let unit = match field_of(path, scenario)? {
        Field::FAeMax | Field::ToeDf0 | Field::Force => "N",
        Field::DPdeMax | Field::SdeDMax => "N*s/m",
        Field::SerialStiffness => "N/m",
        Field::PeeStiffness => match &scenario.muscle().parallel {
            Some(ParallelLaw::Power(p)) => return Ok(format!("N/m^{}", p.exponent)),
            _ => "N/m",
        },
        Field::SerialSlack
        | Field::FlLRef
        | Field::BellLOpt
        | Field::PeeSlack
        | Field::Length
        | Field::InitialLSe
        | Field::HatzeLOpt
        | Field::StepSize(_) => "m",
        Field::FlSlope => "1/m",
        Field::Velocity => "m/s",
        Field::Gravity => "m/s^2",
        Field::Mass => "kg",
        Field::TauAct
        | Field::TauDeact
        | Field::Release
        | Field::RampStart
        | Field::RampStop
        | Field::StepTime(_)
        | Field::SignalTime(_) => "s",
        Field::HatzeM => "1/s",
        Field::HatzeC => "mol/l",
        Field::HatzeEta => "l/mol",
        Field::RPde
        | Field::CH0
        | Field::ToeDuNll
        | Field::ToeDuL
        | Field::BellAscWidth
        | Field::BellAscExponent
        | Field::BellDesWidth
        | Field::BellDesExponent
        | Field::PeeExponent
        | Field::QMin
        | Field::Kappa
        | Field::SdeR
        | Field::EccForceRatio
        | Field::EccSlopeRatio
        | Field::EccFloor
        | Field::HatzeK
        | Field::HatzeQ0
        | Field::HatzeNu
        | Field::SignalValue(_) => "1",
    };
    Ok(unit.to_string())
}

/// Symbols with their exponents, in order of first appearance.
type Dims = Vec<(String, f64)>;

/// Parses a unit written as the quantity table writes them: factors joined by `*`, the
/// first group the numerator and each `/` starting a divisor, `^` an exponent, `1` none.
fn parse(unit: &str, sign: f64, dims: &mut Dims) {
    for (k, group) in unit.split('/').enumerate() {
        let s = if k == 0 { sign } else { -sign };
        for factor in group.split('*').map(str::trim).filter(|f| !f.is_empty() && *f != "1") {
            let (sym, exp) = match factor.split_once('^') {
                Some((sym, e)) => (sym, e.parse::<f64>().unwrap_or(1.0)),
                None => (factor, 1.0),
            };
            match dims.iter_mut().find(|(d, _)| d == sym) {
                Some((_, e)) => *e += s * exp,
                None => dims.push((sym.to_string(), s * exp)),
            }
        }
    }
}

fn power(sym: &str, e: f64) -> String {
    if e == 1.0 {
        sym.to_string()
    } else {
        format!("{sym}^{e}")
    }
}

/// The unit of `d(quantity)/d(parameter)`: `quantity_unit / parameter_unit` with common
/// symbols cancelled (`1` when nothing is left).
pub fn derivative_unit(quantity_unit: &str, parameter_unit: &str) -> String {
    let mut dims = Dims::new();
    parse(quantity_unit, 1.0, &mut dims);
    parse(parameter_unit, -1.0, &mut dims);
    let up: Vec<String> = dims.iter().filter(|(_, e)| *e > 1e-12).map(|(s, e)| power(s, *e)).collect();
    let down: Vec<String> = dims.iter().filter(|(_, e)| *e < -1e-12).map(|(s, e)| power(s, -e)).collect();
    match (up.is_empty(), down.is_empty()) {
        (true, true) => "1".to_string(),
        (false, true) => up.join("*"),
        (true, false) => format!("1/{}", down.join("/")),
        (false, false) => format!("{}/{}", up.join("*"), down.join("/")),
    }
}

/// The sensitivity headers for `paths` in `scenario`: `d(q)/d(path) [unit]` for every
/// path, then every quantity of [`COLUMNS`]. An unsupported path is refused with the
/// reason (the same check a run with sensitivities makes).
pub fn headers(paths: &[String], scenario: &Scenario) -> Result<Vec<String>, SensitivityError> {
    let mut out = Vec::with_capacity(paths.len() * COLUMNS.len());
    for path in paths {
        let pu = parameter_unit(path, scenario)?;
        for q in COLUMNS {
            let qu = quantity::find(q).map_or("1", |q| q.unit);
            out.push(format!("d({q})/d({path}) [{}]", derivative_unit(qu, &pu)));
        }
    }
    Ok(out)
}

/// The sensitivity columns of one run, appended to each CSV row ([`crate::csv::CsvSink`]).
#[derive(Debug)]
pub struct SensitivityColumns {
    sens: Sensitivities,
    headers: Vec<String>,
    /// Index of each of [`COLUMNS`] in the run's columns.
    index: Vec<usize>,
}

impl SensitivityColumns {
    /// The columns of a finished run with sensitivities of `scenario` (all of [`COLUMNS`]).
    pub fn new(sens: Sensitivities, scenario: &Scenario) -> Result<Self, SensitivityError> {
        let headers = headers(&sens.directions, scenario)?;
        let index = COLUMNS
            .iter()
            .map(|c| {
                sens.column(c)
                    .ok_or_else(|| SensitivityError::Column { name: c.to_string(), known: sens.columns.join(", ") })
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { sens, headers, index })
    }

    /// The header cells, in order.
    pub fn headers(&self) -> &[String] {
        &self.headers
    }

    /// Samples of the run.
    pub fn len(&self) -> usize {
        self.sens.len()
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.sens.is_empty()
    }

    /// The derivatives of sample `row` in header order.
    pub fn row(&self, row: usize) -> Vec<f64> {
        (0..self.sens.directions.len())
            .flat_map(|k| self.index.iter().map(move |&c| (k, c)))
            .map(|(k, c)| self.sens.derivative(k, row, c))
            .collect()
    }

    /// Appends `,d1,d2,...` of sample `row` to `line`; an error if the plain run's sample
    /// time `t` is not the sensitivity run's.
    pub fn write_row(&self, row: usize, t: f64, line: &mut Vec<u8>) -> io::Result<()> {
        let Some(&ts) = self.sens.t.get(row) else {
            return Err(io::Error::other(format!(
                "sensitivity columns: the plain run has a sample {row} at t = {t} s, the run with sensitivities only {} samples",
                self.sens.len()
            )));
        };
        if (ts - t).abs() > 1e-9 * t.abs().max(1.0) {
            return Err(io::Error::other(format!(
                "sensitivity columns: sample {row} is at t = {t} s in the plain run but at {ts} s in the run with sensitivities"
            )));
        }
        for x in self.row(row) {
            line.push(b',');
            write_shortest(line, x);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_cancel() {
        assert_eq!(derivative_unit("N", "N"), "1");
        assert_eq!(derivative_unit("N", "N*s/m"), "m/s");
        assert_eq!(derivative_unit("m", "N/m"), "m^2/N");
        assert_eq!(derivative_unit("m/s", "s"), "m/s^2");
        assert_eq!(derivative_unit("1", "s"), "1/s");
        assert_eq!(derivative_unit("N*s/m", "1"), "N*s/m");
        assert_eq!(derivative_unit("W", "N/m^2.5"), "W*m^2.5/N");
        assert_eq!(derivative_unit("N", "1/s"), "N*s");
        assert_eq!(derivative_unit("J", "mol/l"), "J*l/mol");
    }

    #[test]
    fn headers_are_fixed_per_quantity_and_name_their_units() {
        let sc = Scenario::from_value(&serde_json::json!({
            "name": "t", "duration": 0.1,
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
            "activation": 1.0,
            "protocol": {"type": "isometric", "length": 0.06}
        }))
        .unwrap();
        let h = headers(&["muscle.f_ae_max".into(), "muscle.serial.stiffness".into()], &sc).unwrap();
        assert_eq!(h.len(), 2 * COLUMNS.len());
        assert!(h.contains(&"d(f_m)/d(muscle.f_ae_max) [1]".to_string()), "{h:?}");
        assert!(h.contains(&"d(l_se)/d(muscle.serial.stiffness) [m^2/N]".to_string()), "{h:?}");
        // No PEE in this scenario, yet its columns are there.
        assert!(h.contains(&"d(f_pee)/d(muscle.f_ae_max) [1]".to_string()));
        assert_eq!(h[0], "d(q)/d(muscle.f_ae_max) [1/N]");
        let e = headers(&["muscle.nope".into()], &sc).unwrap_err().to_string();
        assert!(e.contains("muscle.nope"), "{e}");
    }
}

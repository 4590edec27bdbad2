//! One row of the validation table and how it is judged.

/// One row of the table.
#[derive(Debug, Clone)]
pub struct Check {
    /// Group (`paper`, `steady`, `bidirectional`, `eq11`, `energy`, `integrators`).
    pub group: &'static str,
    /// What is compared.
    pub name: String,
    /// What a failure of this row would point at (and what it cannot see).
    pub tests: &'static str,
    /// Expected value.
    pub expected: f64,
    /// Obtained value.
    pub obtained: f64,
    /// Tolerance and its kind.
    pub tolerance: Tolerance,
}

/// How a row is judged.
#[derive(Debug, Clone, Copy, PartialEq)]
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

    /// The tolerance as text: `rel 2e-5`, `abs 5e-4`, `<= 1e-6`.
    pub fn tolerance_text(&self) -> String {
        let short = |t: f64| format!("{:.1e}", t).replace(".0e", "e");
        match self.tolerance {
            Tolerance::Relative(t) => format!("rel {}", short(t)),
            Tolerance::Absolute(t) => format!("abs {}", short(t)),
            Tolerance::AtMost(t) => format!("<= {}", short(t)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(expected: f64, obtained: f64, tolerance: Tolerance) -> Check {
        Check { group: "paper", name: "x".into(), tests: "", expected, obtained, tolerance }
    }

    #[test]
    fn verdicts_and_tolerance_text() {
        assert!(row(1.0, 1.00001, Tolerance::Relative(2e-5)).pass());
        assert!(!row(1.0, 1.00003, Tolerance::Relative(2e-5)).pass());
        assert!(!row(1.0, f64::NAN, Tolerance::Absolute(1.0)).pass());
        assert!(!row(0.0, f64::NAN, Tolerance::AtMost(1.0)).pass());
        assert!(row(0.0, 0.5, Tolerance::AtMost(1.0)).pass());
        assert_eq!(row(1.0, 1.0, Tolerance::Relative(2e-5)).tolerance_text(), "rel 2e-5");
        assert_eq!(row(1.0, 1.0, Tolerance::Absolute(5e-4)).tolerance_text(), "abs 5e-4");
        assert_eq!(row(1.0, 1.0, Tolerance::AtMost(3.9e-6)).tolerance_text(), "<= 3.9e-6");
    }
}

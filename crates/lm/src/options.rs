//! Solver settings. The fields are private: every setter checks its argument at once and
//! refuses it with an [`LmError`] naming the setting, the value and the allowed range, so
//! an [`Options`] value is always usable.

use crate::LmError;

/// Settings of [`crate::minimize`]: box bounds, iteration limit, stopping tolerances and
/// the initial damping. Build from [`Options::default`] with the `with_*` setters.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    lower: Option<Vec<f64>>,
    upper: Option<Vec<f64>>,
    max_iterations: usize,
    ftol: f64,
    xtol: f64,
    gtol: f64,
    lambda0: f64,
}

impl Default for Options {
    /// Unbounded, 200 iterations, `ftol = 1e-15`, `xtol = 1e-13`, `gtol = 1e-14`,
    /// `lambda0 = 1e-3`: tight enough to reach round-off on exact data.
    fn default() -> Self {
        Self { lower: None, upper: None, max_iterations: 200, ftol: 1e-15, xtol: 1e-13, gtol: 1e-14, lambda0: 1e-3 }
    }
}

/// A tolerance: finite and not negative (zero switches the criterion off).
fn tolerance(name: &'static str, value: f64) -> Result<f64, LmError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(LmError::Setting { name, value, allowed: "finite and >= 0" })
    }
}

impl Options {
    /// Sets box bounds, one pair per parameter, each `lower[i] <= upper[i]` (infinite
    /// values leave a side open).
    pub fn with_bounds(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Result<Self, LmError> {
        if lower.len() != upper.len() {
            return Err(LmError::BoundsLength { lower: lower.len(), upper: upper.len() });
        }
        for (index, (&l, &u)) in lower.iter().zip(&upper).enumerate() {
            if l.is_nan() || u.is_nan() || l > u {
                return Err(LmError::BoundsOrder { index, lower: l, upper: u });
            }
        }
        self.lower = Some(lower);
        self.upper = Some(upper);
        Ok(self)
    }

    /// Sets the iteration limit (`>= 1`).
    pub fn with_max_iterations(mut self, n: usize) -> Result<Self, LmError> {
        if n == 0 {
            return Err(LmError::Setting { name: "max_iterations", value: 0.0, allowed: ">= 1" });
        }
        self.max_iterations = n;
        Ok(self)
    }

    /// Stop when an accepted step lowers the cost by less than `ftol` relative (finite, `>= 0`).
    pub fn with_ftol(mut self, ftol: f64) -> Result<Self, LmError> {
        self.ftol = tolerance("ftol", ftol)?;
        Ok(self)
    }

    /// Stop when every parameter moves by less than `xtol · (|p| + xtol)` (finite, `>= 0`).
    pub fn with_xtol(mut self, xtol: f64) -> Result<Self, LmError> {
        self.xtol = tolerance("xtol", xtol)?;
        Ok(self)
    }

    /// Stop when the largest free gradient component, scaled by `|p| + 1`, is below
    /// `gtol` times the cost (finite, `>= 0`).
    pub fn with_gtol(mut self, gtol: f64) -> Result<Self, LmError> {
        self.gtol = tolerance("gtol", gtol)?;
        Ok(self)
    }

    /// Sets the initial damping `λ` (finite, `> 0`).
    pub fn with_lambda0(mut self, lambda0: f64) -> Result<Self, LmError> {
        if !(lambda0.is_finite() && lambda0 > 0.0) {
            return Err(LmError::Setting { name: "lambda0", value: lambda0, allowed: "finite and > 0" });
        }
        self.lambda0 = lambda0;
        Ok(self)
    }

    /// Lower bounds, if set.
    pub fn lower(&self) -> Option<&[f64]> {
        self.lower.as_deref()
    }

    /// Upper bounds, if set.
    pub fn upper(&self) -> Option<&[f64]> {
        self.upper.as_deref()
    }

    /// The iteration limit.
    pub fn max_iterations(&self) -> usize {
        self.max_iterations
    }

    /// The relative cost-reduction tolerance.
    pub fn ftol(&self) -> f64 {
        self.ftol
    }

    /// The step tolerance.
    pub fn xtol(&self) -> f64 {
        self.xtol
    }

    /// The gradient tolerance.
    pub fn gtol(&self) -> f64 {
        self.gtol
    }

    /// The initial damping.
    pub fn lambda0(&self) -> f64 {
        self.lambda0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setters_store_accepted_values() {
        let o = Options::default()
            .with_bounds(vec![0.0, f64::NEG_INFINITY], vec![1.0, 2.0])
            .and_then(|o| o.with_max_iterations(7))
            .and_then(|o| o.with_ftol(1e-8))
            .and_then(|o| o.with_xtol(0.0))
            .and_then(|o| o.with_gtol(1e-9))
            .and_then(|o| o.with_lambda0(0.5))
            .unwrap();
        assert_eq!(o.lower(), Some(&[0.0, f64::NEG_INFINITY][..]));
        assert_eq!(o.upper(), Some(&[1.0, 2.0][..]));
        assert_eq!((o.max_iterations(), o.ftol(), o.xtol(), o.gtol(), o.lambda0()), (7, 1e-8, 0.0, 1e-9, 0.5));
    }

    #[test]
    fn setter_errors_name_setting_value_and_range() {
        let e = Options::default().with_ftol(-1e-3).unwrap_err();
        assert_eq!(e, LmError::Setting { name: "ftol", value: -1e-3, allowed: "finite and >= 0" });
        assert_eq!(e.to_string(), "ftol = -0.001: must be finite and >= 0");
        assert_eq!(
            Options::default().with_xtol(f64::NAN).unwrap_err().to_string(),
            "xtol = NaN: must be finite and >= 0"
        );
        let e = Options::default().with_gtol(f64::INFINITY).unwrap_err();
        assert!(matches!(e, LmError::Setting { name: "gtol", value, .. } if value == f64::INFINITY), "{e:?}");
        assert_eq!(
            Options::default().with_lambda0(0.0).unwrap_err().to_string(),
            "lambda0 = 0: must be finite and > 0"
        );
        assert_eq!(
            Options::default().with_max_iterations(0).unwrap_err().to_string(),
            "max_iterations = 0: must be >= 1"
        );
        let e = Options::default().with_bounds(vec![1.0], vec![0.0]).unwrap_err();
        assert_eq!(e, LmError::BoundsOrder { index: 0, lower: 1.0, upper: 0.0 });
        assert_eq!(e.to_string(), "bounds[0] = [1, 0]: must satisfy lower <= upper");
        let e = Options::default().with_bounds(vec![0.0, 0.0], vec![1.0]).unwrap_err();
        assert_eq!(e, LmError::BoundsLength { lower: 2, upper: 1 });
        let e = Options::default().with_bounds(vec![0.0, f64::NAN], vec![1.0, 1.0]).unwrap_err();
        assert!(matches!(e, LmError::BoundsOrder { index: 1, .. }), "{e:?}");
    }
}

//! Why the solver refused a setting or a problem. Every variant carries the offending
//! values, and its message names the parameter, the value and the rule it breaks.

/// Why no fit was produced, or why a setting was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LmError {
    /// A scalar setting of [`crate::Options`] outside its allowed range.
    #[error("{name} = {value}: must be {allowed}")]
    Setting {
        /// The setting's name (`ftol`, `xtol`, `gtol`, `lambda0`, `max_iterations`).
        name: &'static str,
        /// The refused value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The lower and upper bound vectors differ in length.
    #[error("bounds: lower has {lower} entries, upper {upper}: must have one per parameter")]
    BoundsLength {
        /// Entries of the lower bounds.
        lower: usize,
        /// Entries of the upper bounds.
        upper: usize,
    },
    /// A bound pair with `lower > upper` or a NaN.
    #[error("bounds[{index}] = [{lower}, {upper}]: must satisfy lower <= upper")]
    BoundsOrder {
        /// The parameter's index.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// The start point has no parameters.
    #[error("p0 is empty: need at least one parameter")]
    EmptyStart,
    /// The problem has no residuals.
    #[error("the problem has no residuals")]
    NoResiduals,
    /// The bounds were set for a different number of parameters than the start point has.
    #[error("bounds have {bounds} entries but p0 has {params}: must match")]
    StartLength {
        /// Entries of the bounds.
        bounds: usize,
        /// Entries of the start point.
        params: usize,
    },
    /// A start parameter that is not finite or lies outside its bounds.
    #[error("p0[{index}] = {value}: must be finite and inside [{lower}, {upper}]")]
    StartOutside {
        /// The parameter's index.
        index: usize,
        /// Its start value.
        value: f64,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// The residuals are not finite at the start point.
    #[error("residuals are not finite at the start point {0:?}")]
    NonFiniteStart(Vec<f64>),
}

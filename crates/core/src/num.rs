//! Numbers in messages: the shortest text that reads back to the same `f64`, in
//! exponent form when plain decimals would be long (`1e308`, not 309 digits; `2.5e-9`,
//! not `0.0000000025`).

use std::fmt;

/// Displays an `f64` for a message. Without a precision it is the shortest round-trip
/// text (`0.35`, `30`, `1e308`); with one (`{:.6}`) moderate magnitudes keep it
/// (`1500.000000`) and the others fall back to the shortest exponent form.
///
/// ```
/// use sedof_core::num::Num;
/// assert_eq!(Num(1e308).to_string(), "1e308");
/// assert_eq!(Num(0.35).to_string(), "0.35");
/// assert_eq!(Num(30.0).to_string(), "30");
/// assert_eq!(Num(2.5e-9).to_string(), "2.5e-9");
/// assert_eq!(format!("{:.3}", Num(1500.0)), "1500.000");
/// assert_eq!(format!("{:.3}", Num(1e300)), "1e300");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        let moderate = a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a);
        match (moderate, f.precision()) {
            (true, Some(p)) if a < 1e9 => write!(f, "{x:.p$}"),
            (true, _) => write!(f, "{x}"),
            (false, _) => write!(f, "{x:e}"),
        }
    }
}

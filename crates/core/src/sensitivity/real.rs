//! The scalar the differentiated right-hand side is written over: `f64` for values, a
//! forward-mode [`Dual`](super::Dual) for values with their derivatives.
//!
//! Only what the model's laws need (Eqs. 4, C.1 and the laws of `crate::laws`): the four
//! arithmetic operations, `exp`, `ln`, `powf`, `sqrt`, `abs`, `max`/`min`. Branches of the
//! laws compare real parts ([`Real::re`]), so a dual takes the branch its value takes.

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number with the operations of the muscle model.
pub trait Real:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (zero derivative).
    fn cst(x: f64) -> Self;
    /// The value.
    fn re(self) -> f64;
    /// `e^x`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// `x^y`.
    fn powf(self, y: Self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Magnitude.
    fn abs(self) -> Self;
    /// The larger of two (the first at a tie, as `f64::max` for distinct values).
    fn max(self, o: Self) -> Self;
    /// The smaller of two.
    fn min(self, o: Self) -> Self;
    /// `c - x` for a constant `c`, in that operation order.
    fn rsub(self, c: f64) -> Self {
        Self::cst(c) - self
    }
    /// `g(x)` for a function whose value `value` and slope `slope` at `x` are known (the
    /// chain rule through a law's analytic slope).
    fn chain(self, value: f64, slope: f64) -> Self;
    /// The same derivatives with another value.
    fn with_re(self, re: f64) -> Self;
    /// A value with the given derivative lanes (ignored by `f64`).
    fn lift(re: f64, lanes: &[f64]) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn powf(self, y: Self) -> Self {
        f64::powf(self, y)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn rsub(self, c: f64) -> Self {
        c - self
    }
    #[inline(always)]
    fn chain(self, value: f64, _slope: f64) -> Self {
        value
    }
    #[inline(always)]
    fn with_re(self, re: f64) -> Self {
        re
    }
    #[inline(always)]
    fn lift(re: f64, _lanes: &[f64]) -> Self {
        re
    }
}

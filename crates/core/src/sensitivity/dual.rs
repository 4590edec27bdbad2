//! Forward-mode dual numbers with `K` derivative lanes: `x + Σ_k x_k ε_k` with
//! `ε_j ε_k = 0`. One evaluation of the right-hand side in `Dual<K>` gives the value and
//! `K` directional derivatives `f_x s_k + f_p e_k` at once (the forward sensitivity
//! equations' right-hand side). The value lane is computed by the same `f64` operations,
//! in the same order, as the plain evaluation.

use super::real::Real;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A value and its derivatives along `K` directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const K: usize> {
    /// The value.
    pub re: f64,
    /// The derivative along each direction.
    pub eps: [f64; K],
}

impl<const K: usize> Dual<K> {
    /// A value with the given derivatives.
    #[inline(always)]
    pub fn new(re: f64, eps: [f64; K]) -> Self {
        Dual { re, eps }
    }
}

impl<const K: usize> Add for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(o.eps) {
            *e += b;
        }
        Dual { re: self.re + o.re, eps }
    }
}

impl<const K: usize> Sub for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(o.eps) {
            *e -= b;
        }
        Dual { re: self.re - o.re, eps }
    }
}

impl<const K: usize> Mul for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(o.eps) {
            *e = *e * o.re + self.re * b;
        }
        Dual { re: self.re * o.re, eps }
    }
}

impl<const K: usize> Div for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let re = self.re / o.re;
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(o.eps) {
            *e = (*e - re * b) / o.re;
        }
        Dual { re, eps }
    }
}

impl<const K: usize> Neg for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.chain(-self.re, -1.0)
    }
}

impl<const K: usize> Add<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Dual { re: self.re + o, eps: self.eps }
    }
}

impl<const K: usize> Sub<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        Dual { re: self.re - o, eps: self.eps }
    }
}

impl<const K: usize> Mul<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.chain(self.re * o, o)
    }
}

impl<const K: usize> Div<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e /= o;
        }
        Dual { re: self.re / o, eps }
    }
}

impl<const K: usize> Real for Dual<K> {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        Dual { re: x, eps: [0.0; K] }
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn exp(self) -> Self {
        let v = self.re.exp();
        self.chain(v, v)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        self.chain(self.re.ln(), 1.0 / self.re)
    }
    #[inline(always)]
    fn powf(self, y: Self) -> Self {
        let v = self.re.powf(y.re);
        if self.re == 0.0 {
            // 0^y for y > 0 (the only use: Bell and toe laws at their kink): the
            // derivative in x vanishes for y > 1, and x^y ln x -> 0.
            return Dual { re: v, eps: [0.0; K] };
        }
        // x^(y-1) = x^y / x: one power instead of two (derivative lanes only).
        let dx = y.re * v / self.re;
        let dy = if y.eps.iter().any(|e| *e != 0.0) { v * self.re.ln() } else { 0.0 };
        let mut eps = [0.0; K];
        for (k, e) in eps.iter_mut().enumerate() {
            *e = dx * self.eps[k] + if dy == 0.0 { 0.0 } else { dy * y.eps[k] };
        }
        Dual { re: v, eps }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let v = self.re.sqrt();
        self.chain(v, 0.5 / v)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        if self.re < 0.0 {
            -self
        } else {
            self
        }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if o.re > self.re || self.re.is_nan() {
            o
        } else {
            self
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if o.re < self.re || self.re.is_nan() {
            o
        } else {
            self
        }
    }
    #[inline(always)]
    fn rsub(self, c: f64) -> Self {
        self.chain(c - self.re, -1.0)
    }
    #[inline(always)]
    fn chain(self, re: f64, d: f64) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e *= d;
        }
        Dual { re, eps }
    }
    #[inline(always)]
    fn with_re(self, re: f64) -> Self {
        Dual { re, eps: self.eps }
    }
    #[inline(always)]
    fn lift(re: f64, lanes: &[f64]) -> Self {
        let mut eps = [0.0; K];
        eps.copy_from_slice(&lanes[..K]);
        Dual { re, eps }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(re: f64, e: f64) -> Dual<1> {
        Dual::new(re, [e])
    }

    #[test]
    fn derivatives_of_the_elementary_functions() {
        let x = d(0.7, 1.0);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-14 * (1.0 + b.abs());
        assert!(close((x * x).eps[0], 1.4));
        assert!(close((Dual::cst(1.0) / x).eps[0], -1.0 / 0.49));
        assert!(close(x.exp().eps[0], 0.7f64.exp()));
        assert!(close(x.ln().eps[0], 1.0 / 0.7));
        assert!(close(x.sqrt().eps[0], 0.5 / 0.7f64.sqrt()));
        assert!(close(x.powf(Dual::cst(2.5)).eps[0], 2.5 * 0.7f64.powf(1.5)));
        // d/dy x^y = x^y ln x
        let y = d(2.5, 1.0);
        assert!(close(Dual::cst(0.7).powf(y).eps[0], 0.7f64.powf(2.5) * 0.7f64.ln()));
        assert_eq!((-x).abs().eps[0], 1.0);
        assert_eq!(x.max(Dual::cst(0.0)).eps[0], 1.0);
        assert_eq!(x.min(Dual::cst(0.0)).eps[0], 0.0);
        assert_eq!(x.rsub(1.0), d(1.0 - 0.7, -1.0));
    }

    #[test]
    fn the_value_lane_is_plain_f64_arithmetic() {
        let (a, b) = (0.1234567, 3.7654321);
        let (x, y) = (d(a, 1.0), d(b, -2.0));
        assert_eq!((x / y + x * y - x).re, a / b + a * b - a);
        assert_eq!(x.powf(y).re, a.powf(b));
    }
}

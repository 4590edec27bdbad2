//! Force laws of the three elements (paper Fig. 1) and of the optional parallel elastic
//! element (issue 22).
//!
//! Each law is a small trait with the value, its slope and, for elastic laws, the stored
//! energy and the inverse. Every implementation is property-tested: the slope against a
//! central finite difference, the energy against a quadrature of the force.
//!
//! The concrete laws the scenario format knows are collected in [`ForceLengthLaw`],
//! [`SerialLaw`], [`ParallelLaw`]; library users who need another shape implement the trait and wrap it in
//! the `Custom` variant.

mod damping;
mod eccentric;
mod force_length;
mod linear_spring;
mod parallel;
mod serial;
mod table;
mod table_spring;

pub use damping::{ParallelDamper, SerialDamper};
pub use eccentric::EccentricDamping;
pub use force_length::{Bell, BellLimb, ForceLength, ForceLengthLaw, LinearForceLength};
pub use parallel::{ExponentialParallel, LinearParallel, ParallelElastic, ParallelLaw, PowerParallel};
pub use serial::{LinearSerial, SerialElastic, SerialLaw, ToeLinear};
pub use table::{Interpolation, Table};

#[cfg(test)]
pub(crate) mod testing {
    //! Shared checks for the law property tests.

    /// Central finite difference of `f` at `x` with a step scaled to `x`.
    pub fn central_difference(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-6 * x.abs().max(1e-3);
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    /// Composite Gauss-Legendre (3 points) quadrature of `f` over `[a, b]` in `n` panels.
    pub fn quadrature(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let nodes = [-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()];
        let weights = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
        let h = (b - a) / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            let mid = a + (i as f64 + 0.5) * h;
            for (x, w) in nodes.iter().zip(weights) {
                sum += w * f(mid + 0.5 * h * x);
            }
        }
        0.5 * h * sum
    }
}

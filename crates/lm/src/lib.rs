//! A small bounded Levenberg-Marquardt least-squares solver with a covariance-based
//! parameter uncertainty: the one solver the workspace's fits share (`sedof-hill` fits
//! Hill's hyperbola, Eq. 10 of Günther & Schmitt; `sedof-experiments` fits scenario
//! parameters over full simulations).
//!
//! Minimises `cost(p) = ½ Σ r_i(p)²` over `lower <= p <= upper`. Each iteration solves
//! the damped normal equations `(JᵀJ + λ · diag(JᵀJ)) δ = -Jᵀr` (Marquardt's scaling,
//! which makes the step invariant to the units of each parameter) by nalgebra's Cholesky
//! factorisation, accepts the step if the cost falls (then `λ /= 3`) and otherwise raises
//! `λ` (`λ *= 4`). A damped matrix that is not positive definite (a rank-deficient `J`
//! with a tiny `λ`) counts as a refused step: `λ` rises until it is.
//!
//! Bounds are handled by projection with a simple active set: a parameter that sits on a
//! bound while the gradient pushes it outwards is held fixed for that iteration, and
//! every trial point is clipped into the box. This is enough for the smooth, low
//! dimensional fits sedof does (three to a dozen parameters); it is not a general
//! constrained optimiser.
//!
//! Uncertainty: at the optimum the covariance is estimated as `s² (JᵀJ)⁻¹` over the free
//! parameters, with `s² = Σ r² / (m - n_free)` (the usual linearised estimate for
//! independent residuals of equal variance); the inverse comes from nalgebra's Cholesky
//! of the equilibrated matrix. Parameters on an active bound get no standard error
//! (`None`); a singular `JᵀJ` gives no covariance at all. With exact (noise-free) data
//! the covariance is ~0: it then measures the numerical floor of the fit, not an
//! experimental error.
//!
//! Whether the end is an optimum: [`Fit::gradient_norm`] is the projected gradient scaled
//! as the gradient stop test scales it, [`Fit::newton_step`] the Gauss-Newton step that
//! remains in standard errors, and [`Fit::stationary`] their verdict (a stop on a small
//! step or gain can happen away from the optimum, e.g. with a noisy Jacobian).
//!
//! Settings are an [`Options`] built with checking setters; every refusal is an
//! [`LmError`] that carries the offending values.
//!
//! ```
//! use sedof_lm::{minimize, Options, Residuals};
//! // Fit y = a · exp(b · x) to exact data with a = 2, b = -1.5.
//! struct Exp(Vec<(f64, f64)>);
//! impl Residuals for Exp {
//!     fn len(&self) -> usize { self.0.len() }
//!     fn residuals(&self, p: &[f64], r: &mut [f64]) {
//!         for (ri, (x, y)) in r.iter_mut().zip(&self.0) { *ri = p[0] * (p[1] * x).exp() - y; }
//!     }
//! }
//! let data = (0..20).map(|i| { let x = 0.1 * i as f64; (x, 2.0 * (-1.5 * x).exp()) }).collect();
//! let opts = Options::default().with_bounds(vec![0.0, -10.0], vec![10.0, 0.0]).unwrap();
//! let fit = minimize(&Exp(data), &[1.0, -1.0], &opts).unwrap();
//! assert!((fit.params[0] - 2.0).abs() < 1e-9 && (fit.params[1] + 1.5).abs() < 1e-9);
//! ```

mod error;
mod linalg;
mod options;
mod solve;

pub use error::LmError;
pub use options::Options;
pub use solve::{minimize, Fit, Residuals, Termination, STATIONARY_GRADIENT, STATIONARY_STEP};

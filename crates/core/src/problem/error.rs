//! Why a problem could not be set up from a checked scenario.

use crate::num::Num;

/// Why a problem could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// No isometric equilibrium exists at the initial length and activation.
    #[error("no isometric equilibrium at l_M = {} m, q = {}: the SE carries only {:.6} N when stretched to the whole muscle length but the AE pulls {:.6} N; lengthen `protocol.length` or soften the AE", Num(*.l_m), Num(*.q), Num(*.f_se), Num(*.f_ae))]
    NoEquilibrium {
        /// Muscle length in m.
        l_m: f64,
        /// Activation.
        q: f64,
        /// `F_SE(l_M)` in N.
        f_se: f64,
        /// `F_AE` at `l_AE -> 0` in N.
        f_ae: f64,
    },
    /// The Hatze model has no value at the initial AE length.
    #[error("activation_dynamics (hatze): l_AE / l_opt = {:.4} at t = 0 must be < k = {}", Num(*.ratio), Num(*.k))]
    HatzeRange {
        /// `l_AE / l_opt`.
        ratio: f64,
        /// `k`.
        k: f64,
    },
}

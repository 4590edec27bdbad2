//! Force-length laws `f_L(l_AE)` of the active element.
//!
//! * `plateau`: `f_L = 1` (the paper's Section 2 setting: `F_AE` depends on `q` only).
//! * `linear`: `f_L = max(0, 1 + slope · (l - l_ref))`, a sloped law for the Appendix A
//!   study of the gearing ratio, Eq. (A.2).
//! * `bell`: the asymmetric curve of Haeufle et al. (2014, J. Biomech. 47:1531):
//!   `f_L = exp(-|(l / l_opt - 1) / width|^exponent)` with its own `width` and `exponent`
//!   on the ascending (`l < l_opt`) and descending (`l >= l_opt`) limbs.
//! * `table`: interpolated `[l, f]` points, held constant beyond the ends.

use super::Table;
use std::fmt::Debug;
use std::sync::Arc;

/// Normalised force-length relation `f_L(l_AE)` of the active element (dimensionless,
/// `>= 0`). The active force is `F_AE = q · F_AE,max · f_L(l_AE)`.
pub trait ForceLength: Debug + Send + Sync {
    /// `f_L(l)` for an active-element length `l` in m.
    fn value(&self, l: f64) -> f64;
    /// `d f_L / d l` in 1/m.
    fn slope(&self, l: f64) -> f64;
}

/// One limb of the [`Bell`] curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BellLimb {
    /// Width, dimensionless (> 0).
    pub width: f64,
    /// Exponent, dimensionless (> 0).
    pub exponent: f64,
}

/// Asymmetric bell curve after Haeufle et al. (2014).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bell {
    /// Optimal length in m.
    pub l_opt: f64,
    /// Limb for `l < l_opt`.
    pub ascending: BellLimb,
    /// Limb for `l >= l_opt`.
    pub descending: BellLimb,
}

impl Bell {
    fn limb(&self, l: f64) -> BellLimb {
        if l < self.l_opt {
            self.ascending
        } else {
            self.descending
        }
    }
}

impl ForceLength for Bell {
    fn value(&self, l: f64) -> f64 {
        let limb = self.limb(l);
        let x = ((l / self.l_opt - 1.0) / limb.width).abs();
        (-x.powf(limb.exponent)).exp()
    }

    fn slope(&self, l: f64) -> f64 {
        let limb = self.limb(l);
        let u = (l / self.l_opt - 1.0) / limb.width;
        let x = u.abs();
        if x == 0.0 {
            return 0.0;
        }
        let f = (-x.powf(limb.exponent)).exp();
        -f * limb.exponent * x.powf(limb.exponent - 1.0) * u.signum() / (limb.width * self.l_opt)
    }
}

/// `f_L = max(0, 1 + slope · (l - l_ref))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearForceLength {
    /// Slope in 1/m.
    pub slope: f64,
    /// Reference length in m where `f_L = 1`.
    pub l_ref: f64,
}

impl ForceLength for LinearForceLength {
    fn value(&self, l: f64) -> f64 {
        (1.0 + self.slope * (l - self.l_ref)).max(0.0)
    }

    fn slope(&self, l: f64) -> f64 {
        if 1.0 + self.slope * (l - self.l_ref) > 0.0 {
            self.slope
        } else {
            0.0
        }
    }
}

/// The force-length laws a scenario can name, plus user-supplied ones.
#[derive(Debug, Clone)]
pub enum ForceLengthLaw {
    /// `f_L = 1`.
    Plateau,
    /// See [`LinearForceLength`].
    Linear(LinearForceLength),
    /// See [`Bell`].
    Bell(Bell),
    /// Interpolated points, constant beyond the ends.
    Table(Table),
    /// Any other law.
    Custom(Arc<dyn ForceLength>),
}

impl ForceLength for ForceLengthLaw {
    #[inline]
    fn value(&self, l: f64) -> f64 {
        match self {
            Self::Plateau => 1.0,
            Self::Linear(law) => law.value(l),
            Self::Bell(law) => law.value(l),
            Self::Table(t) => t.value(l).max(0.0),
            Self::Custom(law) => law.value(l),
        }
    }

    #[inline]
    fn slope(&self, l: f64) -> f64 {
        match self {
            Self::Plateau => 0.0,
            Self::Linear(law) => law.slope(l),
            Self::Bell(law) => law.slope(l),
            Self::Table(t) => {
                if l < t.x_min() || l > t.x_max() {
                    0.0
                } else {
                    t.slope(l)
                }
            }
            Self::Custom(law) => law.slope(l),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::testing::central_difference;
    use crate::laws::Interpolation;
    use proptest::prelude::*;

    fn haeufle() -> Bell {
        // Haeufle et al. (2014), Table 1: W_asc 0.45, nu_asc 3, W_des 0.45, nu_des 1.5.
        Bell {
            l_opt: 0.05,
            ascending: BellLimb { width: 0.45, exponent: 3.0 },
            descending: BellLimb { width: 0.45, exponent: 1.5 },
        }
    }

    #[test]
    fn bell_is_one_at_optimum_and_exp_minus_one_at_one_width() {
        let b = haeufle();
        assert!((b.value(0.05) - 1.0).abs() < 1e-15);
        let l = 0.05 * (1.0 + 0.45);
        assert!((b.value(l) - (-1.0f64).exp()).abs() < 1e-12);
        let l = 0.05 * (1.0 - 0.45);
        assert!((b.value(l) - (-1.0f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn linear_law_is_clipped_at_zero() {
        let law = LinearForceLength { slope: 20.0, l_ref: 0.05 };
        assert_eq!(law.value(0.0), 0.0);
        assert_eq!(law.slope(0.0), 0.0);
        assert!((law.value(0.06) - 1.2).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn bell_slope_matches_finite_difference(l in 0.01f64..0.1) {
            let b = haeufle();
            prop_assume!((l - b.l_opt).abs() > 1e-5);
            let fd = central_difference(|x| b.value(x), l);
            prop_assert!((b.slope(l) - fd).abs() < 1e-5 * (1.0 + fd.abs()), "{} vs {}", b.slope(l), fd);
        }

        #[test]
        fn linear_slope_matches_finite_difference(l in 0.0f64..0.1) {
            let law = LinearForceLength { slope: 20.0, l_ref: 0.05 };
            prop_assume!((l - 0.0).abs() > 1e-4);
            let fd = central_difference(|x| law.value(x), l);
            prop_assert!((law.slope(l) - fd).abs() < 1e-6 * (1.0 + fd.abs()));
        }

        #[test]
        fn table_law_slope_matches_finite_difference(l in 0.031f64..0.069) {
            let t = Table::new(vec![0.03, 0.05, 0.07], vec![0.2, 1.0, 0.4], Interpolation::Cubic);
            let law = ForceLengthLaw::Table(t);
            prop_assume!((l - 0.05).abs() > 1e-5);
            let fd = central_difference(|x| law.value(x), l);
            prop_assert!((law.slope(l) - fd).abs() < 1e-4 * (1.0 + fd.abs()));
        }
    }
}

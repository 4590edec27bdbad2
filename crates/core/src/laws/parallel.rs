//! Parallel elastic element laws `F_PEE(l_AE)` (issue 22): a passive spring beside the
//! active element and the parallel damper, in series with the SE (the topology of
//! Haeufle et al. 2014), so `F_SE = F_AE + F_PDE + F_PEE(l_AE)`. Every law is zero at and
//! below its slack length `l_s`, never negative and non-decreasing.
//!
//! * `linear`: `F = k · (l - l_s)`.
//! * `power` (Haeufle et al. 2014, their Eq. for the PEE): `F = K · (l - l_s)^nu`, with
//!   `nu = 2.5` in that paper; `K` in N/m^nu.
//! * `exponential` (Thelen 2003, Eq. 3, with the slack length as the zero-force length):
//!   `F = F_0 · (exp(k_PE · e) - 1) / (exp(k_PE) - 1)`, `e = (l - l_s) / (eps_0 · l_s)`:
//!   `F = F_0` at the strain `eps_0` (Thelen: 0.6 for young adults), `k_PE = 5` (the
//!   value of OpenSim's `Thelen2003Muscle`, `KshapePassive`; only the older
//!   `Thelen2003Muscle_Deprecated` class uses 4).
//! * `table`: points `[l, F]` starting at zero force (that point is the slack length),
//!   forces strictly increasing (the rule of the SE table); beyond the last point the last
//!   slope continues.

use super::Table;
use super::{linear_spring, table_spring};
use std::fmt::Debug;
use std::sync::Arc;

/// Parallel elastic element `F_PEE(l_AE)` in N: zero at and below its slack length, never
/// negative, non-decreasing.
pub trait ParallelElastic: Debug + Send + Sync {
    /// Force in N at AE length `l` in m.
    fn force(&self, l: f64) -> f64;
    /// Stiffness `dF_PEE/dl` in N/m.
    fn stiffness(&self, l: f64) -> f64;
    /// Stored energy `∫_{slack}^{l} F_PEE dl` in J (zero below slack).
    fn energy(&self, l: f64) -> f64;
    /// Slack length in m: the largest length at which the force is still zero.
    fn slack_length(&self) -> f64;
}

/// `F = k · (l - l_s)` above slack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearParallel {
    /// Slack length `l_s` in m.
    pub slack_length: f64,
    /// Stiffness `k` in N/m.
    pub stiffness: f64,
}

impl ParallelElastic for LinearParallel {
    fn force(&self, l: f64) -> f64 {
        linear_spring::force(self.slack_length, self.stiffness, l)
    }
    fn stiffness(&self, l: f64) -> f64 {
        linear_spring::stiffness(self.slack_length, self.stiffness, l)
    }
    fn energy(&self, l: f64) -> f64 {
        linear_spring::energy(self.slack_length, self.stiffness, l)
    }
    fn slack_length(&self) -> f64 {
        self.slack_length
    }
}

/// `F = K · (l - l_s)^nu` above slack (Haeufle et al. 2014).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerParallel {
    /// Slack length `l_s` (Haeufle's `L_PEE,0`) in m.
    pub slack_length: f64,
    /// `K_PEE` in N/m^nu.
    pub stiffness: f64,
    /// Exponent `nu` (>= 1; 2.5 in Haeufle et al. 2014).
    pub exponent: f64,
}

impl ParallelElastic for PowerParallel {
    fn force(&self, l: f64) -> f64 {
        let u = l - self.slack_length;
        if u > 0.0 {
            self.stiffness * u.powf(self.exponent)
        } else {
            0.0
        }
    }
    fn stiffness(&self, l: f64) -> f64 {
        let u = l - self.slack_length;
        if u > 0.0 {
            self.stiffness * self.exponent * u.powf(self.exponent - 1.0)
        } else {
            0.0
        }
    }
    fn energy(&self, l: f64) -> f64 {
        let u = l - self.slack_length;
        if u > 0.0 {
            self.stiffness * u.powf(self.exponent + 1.0) / (self.exponent + 1.0)
        } else {
            0.0
        }
    }
    fn slack_length(&self) -> f64 {
        self.slack_length
    }
}

/// Thelen's (2003) exponential passive force, zero at and below the slack length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExponentialParallel {
    /// Slack length `l_s` in m (Thelen: the optimal fibre length).
    pub slack_length: f64,
    /// Force `F_0` in N reached at the strain `eps_0`.
    pub force_at_strain: f64,
    /// Strain `eps_0 = (l - l_s) / l_s` at which the force is `F_0` (Thelen: 0.6).
    pub strain: f64,
    /// Shape factor `k_PE` (Thelen 2003 as in OpenSim's `Thelen2003Muscle`: 5), > 0.
    pub shape: f64,
}

impl ExponentialParallel {
    /// Length scale `eps_0 · l_s / k_PE` in m of the exponential.
    fn scale(&self) -> f64 {
        self.strain * self.slack_length / self.shape
    }
    /// `F_0 / (exp(k_PE) - 1)` in N.
    fn amplitude(&self) -> f64 {
        self.force_at_strain / self.shape.exp_m1()
    }
}

impl ParallelElastic for ExponentialParallel {
    fn force(&self, l: f64) -> f64 {
        let u = l - self.slack_length;
        if u > 0.0 {
            self.amplitude() * (u / self.scale()).exp_m1()
        } else {
            0.0
        }
    }
    fn stiffness(&self, l: f64) -> f64 {
        let u = l - self.slack_length;
        if u > 0.0 {
            self.amplitude() * (u / self.scale()).exp() / self.scale()
        } else {
            0.0
        }
    }
    fn energy(&self, l: f64) -> f64 {
        let u = l - self.slack_length;
        if u > 0.0 {
            let c = self.scale();
            self.amplitude() * (c * (u / c).exp_m1() - u)
        } else {
            0.0
        }
    }
    fn slack_length(&self) -> f64 {
        self.slack_length
    }
}

/// The parallel laws a scenario can name, plus user-supplied ones.
#[derive(Debug, Clone)]
pub enum ParallelLaw {
    /// See [`LinearParallel`].
    Linear(LinearParallel),
    /// See [`PowerParallel`].
    Power(PowerParallel),
    /// See [`ExponentialParallel`].
    Exponential(ExponentialParallel),
    /// Non-decreasing table starting at zero force.
    Table(Table),
    /// Any other law.
    Custom(Arc<dyn ParallelElastic>),
}

impl ParallelElastic for ParallelLaw {
    #[inline]
    fn force(&self, l: f64) -> f64 {
        match self {
            Self::Linear(law) => law.force(l),
            Self::Power(law) => law.force(l),
            Self::Exponential(law) => law.force(l),
            Self::Table(t) => table_spring::force(t, l),
            Self::Custom(law) => law.force(l),
        }
    }

    #[inline]
    fn stiffness(&self, l: f64) -> f64 {
        match self {
            Self::Linear(law) => law.stiffness(l),
            Self::Power(law) => law.stiffness(l),
            Self::Exponential(law) => law.stiffness(l),
            Self::Table(t) => table_spring::stiffness(t, l),
            Self::Custom(law) => law.stiffness(l),
        }
    }

    fn energy(&self, l: f64) -> f64 {
        match self {
            Self::Linear(law) => law.energy(l),
            Self::Power(law) => law.energy(l),
            Self::Exponential(law) => law.energy(l),
            Self::Table(t) => table_spring::energy(t, l),
            Self::Custom(law) => law.energy(l),
        }
    }

    fn slack_length(&self) -> f64 {
        match self {
            Self::Linear(law) => law.slack_length(),
            Self::Power(law) => law.slack_length(),
            Self::Exponential(law) => law.slack_length(),
            Self::Table(t) => t.x_min(),
            Self::Custom(law) => law.slack_length(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::testing::{central_difference, quadrature};
    use crate::laws::Interpolation;
    use proptest::prelude::*;

    fn laws() -> Vec<ParallelLaw> {
        vec![
            ParallelLaw::Linear(LinearParallel { slack_length: 0.05, stiffness: 2000.0 }),
            ParallelLaw::Power(PowerParallel { slack_length: 0.05, stiffness: 3e6, exponent: 2.5 }),
            ParallelLaw::Exponential(ExponentialParallel {
                slack_length: 0.05,
                force_at_strain: 30.0,
                strain: 0.6,
                shape: 5.0,
            }),
            ParallelLaw::Table(Table::new(
                vec![0.05, 0.052, 0.055, 0.06],
                vec![0.0, 1.0, 5.0, 20.0],
                Interpolation::Cubic,
            )),
            ParallelLaw::Table(Table::new(vec![0.05, 0.054, 0.058], vec![0.0, 2.0, 8.0], Interpolation::Linear)),
        ]
    }

    #[test]
    fn forces_vanish_below_slack_and_reach_their_reference_points() {
        for law in laws() {
            let s = law.slack_length();
            assert_eq!(law.force(s - 1e-4), 0.0, "{law:?}");
            assert_eq!(law.force(s), 0.0, "{law:?}");
            assert_eq!(law.energy(s - 1e-4), 0.0, "{law:?}");
            assert!(law.force(s + 1e-3) > 0.0, "{law:?}");
        }
        // Thelen: F_0 at the strain eps_0; Haeufle: K · u^2.5.
        let thelen = ExponentialParallel { slack_length: 0.05, force_at_strain: 30.0, strain: 0.6, shape: 5.0 };
        assert!((thelen.force(0.05 * 1.6) - 30.0).abs() < 1e-12);
        // OpenSim's Thelen2003Muscle::calcfpe at lceN = 1.3 with e0 = 0.6, kpe = 5:
        // (exp(5 · 0.3 / 0.6) - 1) / (exp(5) - 1) = (e^2.5 - 1) / (e^5 - 1) = 0.075858.
        let by_hand = (2.5f64.exp() - 1.0) / (5f64.exp() - 1.0);
        assert!((by_hand - 0.075_858).abs() < 1e-6, "{by_hand}");
        assert!((thelen.force(0.05 * 1.3) / 30.0 - by_hand).abs() < 1e-14);
        let power = PowerParallel { slack_length: 0.05, stiffness: 3e6, exponent: 2.5 };
        assert!((power.force(0.06) - 3e6 * 0.01f64.powf(2.5)).abs() < 1e-12);
        let linear = LinearParallel { slack_length: 0.05, stiffness: 2000.0 };
        assert!((linear.force(0.055) - 10.0).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn stiffness_matches_finite_difference(u in 1e-5f64..2e-2) {
            for law in laws() {
                let l = law.slack_length() + u;
                let fd = central_difference(|x| law.force(x), l);
                let k = law.stiffness(l);
                prop_assert!((k - fd).abs() < 2e-3 * (1.0 + fd.abs()), "{:?}: {} vs {}", law, k, fd);
            }
        }

        #[test]
        fn energy_is_the_integral_of_force(u in 0.0f64..2e-2) {
            for law in laws() {
                let s = law.slack_length();
                let q = quadrature(|x| law.force(x), s, s + u, 2000);
                prop_assert!((law.energy(s + u) - q).abs() < 1e-7 * (1.0 + q.abs()), "{:?}", law);
            }
        }

        #[test]
        fn force_never_decreases(u in 0.0f64..2e-2, du in 0.0f64..1e-3) {
            for law in laws() {
                let l = law.slack_length() + u;
                prop_assert!(law.force(l + du) >= law.force(l), "{:?}", law);
            }
        }
    }
}

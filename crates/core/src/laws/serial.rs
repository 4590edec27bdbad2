//! Serial elastic element laws `F_SE(l_SE)`: zero at and below the slack length.
//!
//! * `linear`: `F = k · (l - l_s)`.
//! * `toe_linear` (Haeufle et al. 2014 SEE): with `l_nll = (1 + du_nll) · l_s` and
//!   `nu = du_nll / du_l`, a power-law toe `F = df0 · ((l - l_s) / (l_nll - l_s))^nu`
//!   up to `l_nll`, then the straight line `F = df0 + df0 / (du_l · l_s) · (l - l_nll)`,
//!   whose slope equals the toe's slope at `l_nll`.
//! * `table`: a strictly increasing table whose first point has zero force (that point is
//!   the slack length); beyond the last point the last slope continues.

use super::Table;
use super::{linear_spring, table_spring};
use std::fmt::Debug;
use std::sync::Arc;

/// Nonlinear serial elastic element `F_SE(l_SE)` in N: zero at and below its slack
/// length, never negative, non-decreasing.
pub trait SerialElastic: Debug + Send + Sync {
    /// Force in N at length `l` in m.
    fn force(&self, l: f64) -> f64;
    /// Stiffness `dF_SE/dl` in N/m.
    fn stiffness(&self, l: f64) -> f64;
    /// Stored energy `∫_{slack}^{l} F_SE dl` in J (zero below slack).
    fn energy(&self, l: f64) -> f64;
    /// Slack length in m: the largest length at which the force is still zero.
    fn slack_length(&self) -> f64;
    /// The length at which the force equals `f >= 0`; `slack_length()` for `f = 0`.
    fn length_at(&self, f: f64) -> f64;
}

/// `F = k · (l - l_s)` above slack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSerial {
    /// Slack length `l_s` in m.
    pub slack_length: f64,
    /// Stiffness `k` in N/m.
    pub stiffness: f64,
}

impl SerialElastic for LinearSerial {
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
    fn length_at(&self, f: f64) -> f64 {
        self.slack_length + f.max(0.0) / self.stiffness
    }
}

/// Toe-linear law of Haeufle et al. (2014).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToeLinear {
    /// Slack length `l_s` in m.
    pub slack_length: f64,
    /// Relative strain at the end of the toe, `du_nll` (dimensionless).
    pub du_nll: f64,
    /// Relative strain increment per `df0` of the linear part, `du_l` (dimensionless).
    pub du_l: f64,
    /// Force at the end of the toe, `df0`, in N.
    pub df0: f64,
}

impl ToeLinear {
    fn l_nll(&self) -> f64 {
        (1.0 + self.du_nll) * self.slack_length
    }
    fn nu(&self) -> f64 {
        self.du_nll / self.du_l
    }
    fn k_linear(&self) -> f64 {
        self.df0 / (self.du_l * self.slack_length)
    }
    fn toe_span(&self) -> f64 {
        self.l_nll() - self.slack_length
    }
}

impl SerialElastic for ToeLinear {
    fn force(&self, l: f64) -> f64 {
        if l <= self.slack_length {
            0.0
        } else if l < self.l_nll() {
            self.df0 * ((l - self.slack_length) / self.toe_span()).powf(self.nu())
        } else {
            self.df0 + self.k_linear() * (l - self.l_nll())
        }
    }
    fn stiffness(&self, l: f64) -> f64 {
        if l <= self.slack_length {
            0.0
        } else if l < self.l_nll() {
            let s = (l - self.slack_length) / self.toe_span();
            self.df0 * self.nu() * s.powf(self.nu() - 1.0) / self.toe_span()
        } else {
            self.k_linear()
        }
    }
    fn energy(&self, l: f64) -> f64 {
        let span = self.toe_span();
        let nu = self.nu();
        if l <= self.slack_length {
            0.0
        } else if l < self.l_nll() {
            let s = (l - self.slack_length) / span;
            self.df0 * span * s.powf(nu + 1.0) / (nu + 1.0)
        } else {
            let toe = self.df0 * span / (nu + 1.0);
            let u = l - self.l_nll();
            toe + self.df0 * u + 0.5 * self.k_linear() * u * u
        }
    }
    fn slack_length(&self) -> f64 {
        self.slack_length
    }
    fn length_at(&self, f: f64) -> f64 {
        if f <= 0.0 {
            self.slack_length
        } else if f < self.df0 {
            self.slack_length + self.toe_span() * (f / self.df0).powf(1.0 / self.nu())
        } else {
            self.l_nll() + (f - self.df0) / self.k_linear()
        }
    }
}

/// The serial laws a scenario can name, plus user-supplied ones.
#[derive(Debug, Clone)]
pub enum SerialLaw {
    /// See [`LinearSerial`].
    Linear(LinearSerial),
    /// See [`ToeLinear`].
    ToeLinear(ToeLinear),
    /// Strictly increasing table starting at zero force.
    Table(Table),
    /// Any other law.
    Custom(Arc<dyn SerialElastic>),
}

impl SerialElastic for SerialLaw {
    #[inline]
    fn force(&self, l: f64) -> f64 {
        match self {
            Self::Linear(law) => law.force(l),
            Self::ToeLinear(law) => law.force(l),
            Self::Table(t) => table_spring::force(t, l),
            Self::Custom(law) => law.force(l),
        }
    }

    #[inline]
    fn stiffness(&self, l: f64) -> f64 {
        match self {
            Self::Linear(law) => law.stiffness(l),
            Self::ToeLinear(law) => law.stiffness(l),
            Self::Table(t) => table_spring::stiffness(t, l),
            Self::Custom(law) => law.stiffness(l),
        }
    }

    fn energy(&self, l: f64) -> f64 {
        match self {
            Self::Linear(law) => law.energy(l),
            Self::ToeLinear(law) => law.energy(l),
            Self::Table(t) => table_spring::energy(t, l),
            Self::Custom(law) => law.energy(l),
        }
    }

    fn slack_length(&self) -> f64 {
        match self {
            Self::Linear(law) => law.slack_length(),
            Self::ToeLinear(law) => law.slack_length(),
            Self::Table(t) => t.x_min(),
            Self::Custom(law) => law.slack_length(),
        }
    }

    fn length_at(&self, f: f64) -> f64 {
        match self {
            Self::Linear(law) => law.length_at(f),
            Self::ToeLinear(law) => law.length_at(f),
            Self::Table(t) => {
                let f_end = t.ys()[t.ys().len() - 1];
                if f <= 0.0 {
                    t.x_min()
                } else if f >= f_end {
                    t.x_max() + (f - f_end) / t.end_slope()
                } else {
                    crate::bisect::root_of_increasing(|l| self.force(l) - f, t.x_min(), t.x_max())
                }
            }
            Self::Custom(law) => law.length_at(f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::testing::{central_difference, quadrature};
    use crate::laws::Interpolation;
    use proptest::prelude::*;

    fn laws() -> Vec<SerialLaw> {
        vec![
            SerialLaw::Linear(LinearSerial { slack_length: 0.01, stiffness: 3e4 }),
            SerialLaw::ToeLinear(ToeLinear { slack_length: 0.01, du_nll: 0.05, du_l: 0.02, df0: 10.0 }),
            SerialLaw::Table(Table::new(
                vec![0.01, 0.0102, 0.0105, 0.011],
                vec![0.0, 2.0, 10.0, 30.0],
                Interpolation::Cubic,
            )),
        ]
    }

    #[test]
    fn toe_linear_is_continuous_with_continuous_slope_at_l_nll() {
        let law = ToeLinear { slack_length: 0.01, du_nll: 0.05, du_l: 0.02, df0: 10.0 };
        let l = law.l_nll();
        let e = 1e-12;
        assert!((law.force(l - e) - law.force(l + e)).abs() < 1e-6);
        assert!((law.stiffness(l - e) - law.stiffness(l + e)).abs() / law.k_linear() < 1e-6);
        assert!((law.force(l) - 10.0).abs() < 1e-9);
    }

    #[test]
    fn forces_vanish_below_slack() {
        for law in laws() {
            let s = law.slack_length();
            assert_eq!(law.force(s - 1e-4), 0.0, "{law:?}");
            assert_eq!(law.energy(s - 1e-4), 0.0, "{law:?}");
        }
    }

    proptest! {
        #[test]
        fn stiffness_matches_finite_difference(u in 1e-5f64..2e-3) {
            for law in laws() {
                let l = law.slack_length() + u;
                let fd = central_difference(|x| law.force(x), l);
                let k = law.stiffness(l);

                prop_assert!((k - fd).abs() < 2e-3 * (1.0 + fd.abs()), "{:?}: {} vs {}", law, k, fd);
            }
        }

        #[test]
        fn energy_is_the_integral_of_force(u in 0.0f64..2e-3) {
            for law in laws() {
                let s = law.slack_length();
                let q = quadrature(|x| law.force(x), s, s + u, 2000);
                prop_assert!((law.energy(s + u) - q).abs() < 1e-6 * (1.0 + q.abs()), "{:?}", law);
            }
        }

        #[test]
        fn inverse_round_trips(f in 0.0f64..60.0) {
            for law in laws() {
                let l = law.length_at(f);
                prop_assert!((law.force(l) - f).abs() < 1e-7 * (1.0 + f), "{:?}", law);
            }
        }
    }
}

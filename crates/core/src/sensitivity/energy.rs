//! The elastic energies over `R` ([`Lifted`]'s methods): `E_SE(l_SE)` and
//! `E_PEE(l_AE)`, the integrals of the laws' forces from slack (as `crate::laws`
//! computes them), with their derivatives with respect to the laws' parameters; a law
//! without differentiable parameters (table, `Custom`) through `dE/dl = F`.

use super::lifted::{Lifted, Pee, Se};
use super::real::Real;
use crate::laws::{ParallelElastic, SerialElastic};

impl<R: Real> Lifted<'_, R> {
    /// Stored SE energy `E_SE(l)` in J.
    pub fn e_se(&self, l: R) -> R {
        let z = R::cst(0.0);
        match self.serial {
            Se::Linear { slack, k } => {
                let u = (l - slack).max(z);
                k * 0.5 * u * u
            }
            Se::Toe { slack, du_nll, du_l, df0 } => {
                let l_nll = (du_nll + 1.0) * slack;
                let span = l_nll - slack;
                let nu = du_nll / du_l;
                if l.re() <= slack.re() {
                    z
                } else if l.re() < l_nll.re() {
                    df0 * span * ((l - slack) / span).powf(nu + 1.0) / (nu + 1.0)
                } else {
                    let u = l - l_nll;
                    df0 * span / (nu + 1.0) + df0 * u + df0 / (du_l * slack) * 0.5 * u * u
                }
            }
            Se::Chain(law) => l.chain(law.energy(l.re()), law.force(l.re())),
        }
    }

    /// Stored PEE energy `E_PEE(l)` in J, 0 without a parallel elastic element.
    pub fn e_pee(&self, l: R) -> R {
        let z = R::cst(0.0);
        match self.pee {
            None => z,
            Some(Pee::Linear { slack, k }) => {
                let u = (l - slack).max(z);
                k * 0.5 * u * u
            }
            Some(Pee::Power { slack, k, e }) => {
                let u = l - slack;
                if u.re() > 0.0 {
                    k * u.powf(e + 1.0) / (e + 1.0)
                } else {
                    z
                }
            }
            Some(Pee::Chain(law)) => l.chain(law.energy(l.re()), law.force(l.re())),
        }
    }
}

//! Faults for the negative control (`sedof validate --inject-fault[=TERM]`).
//!
//! Each fault changes the muscle the suite *simulates* by 1 % in one term of the model,
//! while every expected value stays computed from the nominal parameters. A suite whose
//! checks can fail must then report failures. Faults go in through the model's own
//! parameters or through wrapper force laws (the `Custom` variants of the law enums), so
//! production types carry no test hooks.

use sedof_core::laws::{ForceLength, ForceLengthLaw, ParallelElastic, ParallelLaw, SerialElastic, SerialLaw};
use sedof_core::model::{Closure, Muscle};
use std::sync::Arc;

/// Relative size of every fault.
pub const FAULT_SIZE: f64 = 0.01;

/// A term of the model that can be perturbed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// Slope `D_PDE,max (1 - R_PDE) / F_AE,max` of Eq. (4) raised by 1 %, offset kept
    /// (the default fault).
    PdeSlope,
    /// Offset `D_PDE,max · R_PDE` of Eq. (4) raised by 1 %, slope kept.
    PdeOffset,
    /// Active force `F_AE = q F_AE,max f_L` 1 % high (a wrapper force-length law).
    ActiveForce,
    /// Gearing ratio `kappa` of Eqs. (6)-(9) raised by 1 % (gearing muscles only).
    Kappa,
    /// Stored energy of the SE law 1 % high, its force unchanged (a wrapper SE law).
    SeEnergy,
    /// Force of the PEE law 1 % high, its stiffness and energy with it (a consistently
    /// wrong wrapper law; muscles with a PEE only).
    PeeForce,
    /// Plateau `F_e` of the eccentric branch raised by 1 % (muscles with the branch only).
    EccentricPlateau,
}

impl Fault {
    /// Every fault, the default first.
    pub const ALL: [Fault; 7] = [
        Fault::PdeSlope,
        Fault::PdeOffset,
        Fault::ActiveForce,
        Fault::Kappa,
        Fault::SeEnergy,
        Fault::PeeForce,
        Fault::EccentricPlateau,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Fault::PdeSlope => "pde-slope",
            Fault::PdeOffset => "pde-offset",
            Fault::ActiveForce => "active-force",
            Fault::Kappa => "kappa",
            Fault::SeEnergy => "se-energy",
            Fault::PeeForce => "pee-force",
            Fault::EccentricPlateau => "eccentric-plateau",
        }
    }

    /// What the fault changes, in words.
    pub fn describe(self) -> &'static str {
        match self {
            Fault::PdeSlope => "slope of Eq. 4, D_PDE,max (1 - R_PDE) / F_AE,max, +1 % (offset kept); the default",
            Fault::PdeOffset => "offset of Eq. 4, D_PDE,max R_PDE, +1 % (slope kept)",
            Fault::ActiveForce => "active force F_AE = q F_AE,max f_L +1 % (wrapper force-length law)",
            Fault::Kappa => "gearing ratio kappa of Eqs. 6-9 +1 % (gearing closure only)",
            Fault::SeEnergy => "stored energy of the SE law +1 %, force unchanged (wrapper SE law)",
            Fault::PeeForce => {
                "force of the PEE law +1 %, stiffness and energy with it (wrapper PEE law; muscles with a PEE)"
            }
            Fault::EccentricPlateau => "plateau F_e of the eccentric branch +1 % (muscles with muscle.eccentric)",
        }
    }

    /// Parses a name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == s)
    }

    /// Applies the fault to a muscle.
    pub fn apply(self, m: &mut Muscle) {
        let k = 1.0 + FAULT_SIZE;
        match self {
            Fault::PdeSlope | Fault::PdeOffset => {
                let (mut slope, mut offset) = (m.pde.slope(), m.pde.offset());
                if self == Fault::PdeSlope {
                    slope *= k;
                } else {
                    offset *= k;
                }
                // d(F) = offset + slope F = d_max ((1 - r) F / f_max + r).
                m.pde.d_max = offset + slope * m.pde.f_max;
                m.pde.r = offset / m.pde.d_max;
            }
            Fault::ActiveForce => {
                let inner = m.force_length.clone();
                m.force_length = ForceLengthLaw::Custom(Arc::new(ScaledForceLength { inner, factor: k }));
            }
            Fault::Kappa => {
                if let Closure::Gearing { kappa } = m.closure {
                    m.closure = Closure::Gearing { kappa: kappa * k };
                }
            }
            Fault::SeEnergy => {
                let inner = m.serial.clone();
                m.serial = SerialLaw::Custom(Arc::new(MisstatedEnergy { inner, factor: k }));
            }
            Fault::PeeForce => {
                if let Some(inner) = m.parallel.take() {
                    m.parallel = Some(ParallelLaw::Custom(Arc::new(ScaledParallel { inner, factor: k })));
                }
            }
            Fault::EccentricPlateau => {
                if let Some(e) = &mut m.eccentric {
                    e.force_ratio *= k;
                }
            }
        }
    }
}

/// `f_L` of another law times a factor.
#[derive(Debug)]
struct ScaledForceLength {
    inner: ForceLengthLaw,
    factor: f64,
}

impl ForceLength for ScaledForceLength {
    fn value(&self, l: f64) -> f64 {
        self.factor * self.inner.value(l)
    }
    fn slope(&self, l: f64) -> f64 {
        self.factor * self.inner.slope(l)
    }
}

/// A PEE law scaled as a whole: force, stiffness and energy agree with each other.
#[derive(Debug)]
struct ScaledParallel {
    inner: ParallelLaw,
    factor: f64,
}

impl ParallelElastic for ScaledParallel {
    fn force(&self, l: f64) -> f64 {
        self.factor * self.inner.force(l)
    }
    fn stiffness(&self, l: f64) -> f64 {
        self.factor * self.inner.stiffness(l)
    }
    fn energy(&self, l: f64) -> f64 {
        self.factor * self.inner.energy(l)
    }
    fn slack_length(&self) -> f64 {
        self.inner.slack_length()
    }
}

/// An SE law whose energy function disagrees with its force by a factor.
#[derive(Debug)]
struct MisstatedEnergy {
    inner: SerialLaw,
    factor: f64,
}

impl SerialElastic for MisstatedEnergy {
    fn force(&self, l: f64) -> f64 {
        self.inner.force(l)
    }
    fn stiffness(&self, l: f64) -> f64 {
        self.inner.stiffness(l)
    }
    fn energy(&self, l: f64) -> f64 {
        self.factor * self.inner.energy(l)
    }
    fn slack_length(&self) -> f64 {
        self.inner.slack_length()
    }
    fn length_at(&self, f: f64) -> f64 {
        self.inner.length_at(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sedof_core::scenario::Scenario;

    fn muscle() -> Muscle {
        let text = r#"{"name": "m", "duration": 0.1,
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000},
                       "closure": {"type": "gearing", "kappa": 0.2}},
            "activation": 1.0, "protocol": {"type": "isometric", "length": 0.06}}"#;
        let mut m = Scenario::from_json(text).unwrap().muscle().clone();
        // A PEE and the eccentric branch set directly (the checker would refuse the branch
        // under gearing; `apply` does not check).
        m.parallel =
            Some(ParallelLaw::Linear(sedof_core::laws::LinearParallel { slack_length: 0.05, stiffness: 2000.0 }));
        m.eccentric = Some(sedof_core::laws::EccentricDamping { force_ratio: 1.5, slope_ratio: 2.0, floor: 1.0 });
        m
    }

    #[test]
    fn every_fault_changes_its_term_by_one_percent_and_nothing_else() {
        let nominal = muscle();
        for f in Fault::ALL {
            let mut m = muscle();
            f.apply(&mut m);
            let rel = |a: f64, b: f64| (a - b) / b;
            let pee = |m: &Muscle, l: f64| m.parallel.as_ref().unwrap().force(l);
            let ecc = |m: &Muscle| m.eccentric.unwrap();
            let terms = [
                rel(m.pde.slope(), nominal.pde.slope()),
                rel(m.pde.offset(), nominal.pde.offset()),
                rel(m.force_length.value(0.05), nominal.force_length.value(0.05)),
                rel(m.closure.hill_kappa(), nominal.closure.hill_kappa()),
                rel(m.serial.energy(0.011), nominal.serial.energy(0.011)),
                rel(pee(&m, 0.055), pee(&nominal, 0.055)),
                rel(ecc(&m).force_ratio, ecc(&nominal).force_ratio),
            ];
            let force = rel(m.serial.force(0.011), nominal.serial.force(0.011));
            let which = Fault::ALL.iter().position(|g| *g == f).unwrap();
            for (i, x) in terms.iter().enumerate() {
                let ok = if i == which { (x - FAULT_SIZE).abs() < 1e-12 } else { x.abs() < 1e-12 };
                assert!(ok, "{}: term {i} changed by {x}", f.name());
            }
            assert!(force.abs() < 1e-15, "{}: SE force must stay", f.name());
            assert_eq!(Fault::from_name(f.name()), Some(f));
            // The PEE fault keeps the law consistent: stiffness and energy scale with it.
            if f == Fault::PeeForce {
                let p = m.parallel.as_ref().unwrap();
                let q = nominal.parallel.as_ref().unwrap();
                assert!((p.stiffness(0.055) / q.stiffness(0.055) - 1.01).abs() < 1e-12);
                assert!((p.energy(0.055) / q.energy(0.055) - 1.01).abs() < 1e-12);
            }
        }
        // The other eccentric parameters stay.
        let mut m = muscle();
        Fault::EccentricPlateau.apply(&mut m);
        let (e, n) = (m.eccentric.unwrap(), nominal.eccentric.unwrap());
        assert_eq!((e.slope_ratio, e.floor), (n.slope_ratio, n.floor));
    }
}

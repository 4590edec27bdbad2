//! States the model cannot represent, and why a run reached one.
//!
//! The three elements (paper Fig. 1) pull; none of them pushes, and no length can be
//! negative. Four quantities are watched in every accepted state (`docs/model.md`,
//! "Impossible states"):
//!
//! * `l_SE < 0`: the outer end has passed the AE's end. A slack SE (`0 <= l_SE < slack`,
//!   `F_SE = 0`) is physical and handled by the laws (the AE then shortens freely at
//!   `F_AE / d_PDE(0)` and takes up the slack); a negative length is not.
//! * `l_AE <= 0`: the AE has shortened through its whole length.
//! * `l_M <= 0`: the muscle has shortened to nothing.
//! * `F_M < 0`: a pushing muscle, from Eq. (9) under gearing past `l_M,max` (Eq. 15), or
//!   from a serial damper in compression.
//!
//! Each ends the run with [`RunError::ImpossibleState`](crate::integrate::RunError)
//! naming the symbol, the time, the value and the likely cause.

use super::{Problem, Snapshot};
use crate::laws::{ForceLength, ForceLengthLaw};
use crate::model::Closure;

/// A state outside what the model can represent.
#[derive(Debug, Clone, PartialEq)]
pub struct Impossible {
    /// `l_SE`, `l_AE`, `l_M` or `F_M`.
    pub symbol: &'static str,
    /// Its value (m or N).
    pub value: f64,
    /// Unit of `value`.
    pub unit: &'static str,
    /// The likely cause, in words, with a remedy.
    pub cause: String,
}

/// Forces above `-FORCE_TOL · F_AE,max` count as zero (rounding at `F_M = 0`).
const FORCE_TOL: f64 = 1e-12;

impl Problem {
    /// The first impossible quantity of a snapshot, if any (lengths first: a collapsed
    /// length makes the force meaningless).
    pub fn impossible(&self, s: &Snapshot) -> Option<Impossible> {
        if s.l_ae <= 0.0 {
            return Some(Impossible { symbol: "l_AE", value: s.l_ae, unit: "m", cause: self.ae_cause() });
        }
        if s.l_m <= 0.0 {
            let cause = "the muscle shortened to zero length: the SE recoil or the load carried the outer end through \
                         the origin, and nothing in the model resists compression; use a heavier mass"
                .to_string();
            return Some(Impossible { symbol: "l_M", value: s.l_m, unit: "m", cause });
        }
        if s.l_se < 0.0 {
            return Some(Impossible { symbol: "l_SE", value: s.l_se, unit: "m", cause: self.se_cause(s) });
        }
        if s.f_m < -FORCE_TOL * self.muscle.f_ae_max {
            return Some(Impossible { symbol: "F_M", value: s.f_m, unit: "N", cause: self.force_cause(s) });
        }
        None
    }

    fn ae_cause(&self) -> String {
        let law = &self.muscle.force_length;
        let f0 = law.value(0.0);
        let name = match law {
            ForceLengthLaw::Plateau => "plateau",
            ForceLengthLaw::Linear(_) => "linear",
            ForceLengthLaw::Bell(_) => "bell",
            ForceLengthLaw::Table(_) => "table",
            ForceLengthLaw::Custom(_) => "custom",
        };
        if f0 > 0.0 {
            format!(
                "the AE shortened through its whole length: the {name} force-length law has no end stop \
                 (f_L = {f0} at l_AE = 0), so the active force does not fall as the AE shortens; use the `bell` \
                 law (muscle.force_length.law = \"bell\"), whose force vanishes at short lengths, or a shorter \
                 duration"
            )
        } else {
            "the AE shortened through its whole length although its force vanishes there: the SE or the load \
             pulled it through (an SE too soft to carry the force within the muscle length, or a clamp force \
             the AE cannot hold); stiffen the SE or lower the load"
                .to_string()
        }
    }

    fn se_cause(&self, s: &Snapshot) -> String {
        let step = self.length_step_at(s.t);
        let unloaded = self.muscle.f_ae_max / self.muscle.pde.coefficient(0.0);
        if let Closure::Gearing { kappa } = self.muscle.closure {
            return format!(
                "under gearing the SE shortens by kappa = {kappa} of every muscle shortening (Eq. 8), and the muscle \
                 has shortened by more than l_SE / kappa since the start; the closure has no slack state, so \
                 shorten the muscle less"
            );
        }
        match step {
            Some(delta) => format!(
                "the length step of {delta} m at t = {} s is longer than the SE was just before it (l_SE = {:.6e} m): \
                 the SE can go slack (force 0) but not below zero length, and the PDE keeps the AE from moving in \
                 zero time; use a smaller step, or a ramp no faster than the unloaded AE speed \
                 F_AE,max / d_PDE(0) = {unloaded:.4} m/s",
                s.t,
                s.l_se - delta
            ),
            None => format!(
                "the outer end moved toward the AE faster than the AE can shorten: the SE went slack and then below \
                 zero length (dl_M/dt = {:.4e} m/s; the unloaded AE shortens at most at F_AE,max / d_PDE(0) = \
                 {unloaded:.4} m/s); a muscle cannot push, so shorten it more slowly",
                s.v_m
            ),
        }
    }

    fn force_cause(&self, s: &Snapshot) -> String {
        match self.muscle.closure {
            Closure::Gearing { .. } => format!(
                "Eq. (9) gives a pushing muscle: it shortens at {:.6} m/s, faster than l_M,max = {:.6} m/s (Eq. 15) \
                 at the present isometric force F_M,0 = {:.6} N; shorten more slowly or keep the activation higher",
                -s.v_m,
                if s.f_m0 > 0.0 { self.hill.v_max(s.f_m0) } else { 0.0 },
                s.f_m0
            ),
            Closure::Equilibrium => format!(
                "the serial damper pushes: the SE shortens at {:.4e} m/s while its elastic force is only \
                 F_SE = {:.6} N (d_SE = {:.4} N*s/m), because the outer end moves toward the AE faster than \
                 the AE can follow (a load thrown by the SE recoil, or a fast ramp); a slack SE carries no force, \
                 but the damper beside it would push, which no tendon does; use a heavier load, a slower \
                 ramp, or no serial damping",
                -s.v_se, s.f_se, s.d_se
            ),
        }
    }
}

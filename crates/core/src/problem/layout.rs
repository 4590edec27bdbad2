//! Which state variables a phase integrates, and where they sit in the state vector.
//!
//! The state is a short slice: the mechanical states of the phase's protocol, the
//! activation state when activation dynamics are on, then the running integrals of the
//! energy balance, carried as quadrature states so the integrator controls their error.

/// Most states any phase has (3 mechanical, 1 activation, 6 quadratures).
pub const MAX_STATES: usize = 10;

/// The mechanical kind of a phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MechKind {
    /// `l_M(t)` prescribed.
    Kinematic,
    /// `F_M` prescribed.
    ForceClamp,
    /// A mass hangs on the muscle.
    Inertial,
}

/// Which optional parts of the model a phase carries as states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StateFeatures {
    /// Activation dynamics: the activation state (`q` or `gamma`) is integrated.
    pub activation: bool,
    /// A serial damper (SDE): its dissipation `Q_SDE` is integrated, and a force clamp
    /// carries `l_SE` as a state.
    pub serial_damping: bool,
    /// The gearing closure: the SE work `W_SE` is integrated, and a force clamp carries
    /// `l_SE` as a state.
    pub gearing: bool,
}

impl StateFeatures {
    /// The plain model: no activation dynamics, no serial damper, equilibrium closure.
    pub const NONE: StateFeatures = StateFeatures { activation: false, serial_damping: false, gearing: false };

    /// Whether a force clamp integrates `l_SE` (with a damper or gearing the SE length is
    /// not a function of the clamp force) rather than computing it from the force.
    pub fn clamp_carries_l_se(self) -> bool {
        self.serial_damping || self.gearing
    }
}

/// Positions of the states in the state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// `l_SE` in m.
    pub l_se: Option<usize>,
    /// `l_AE` in m.
    pub l_ae: Option<usize>,
    /// `l_M` in m.
    pub l_m: Option<usize>,
    /// `dl_M/dt` in m/s.
    pub v_m: Option<usize>,
    /// Activation state (`q` for first order, `gamma` for Hatze).
    pub act: Option<usize>,
    /// `W_M = ∫ F_M · dl_M/dt dt` in J (work done on the muscle).
    pub w_m: usize,
    /// `W_AE = ∫ F_AE · dl_AE/dt dt` in J.
    pub w_ae: usize,
    /// `Q_PDE = ∫ d_PDE · (dl_AE/dt)² dt` in J.
    pub q_pde: usize,
    /// `Q_h0 = ∫ h_0 dt` in J: maintenance heat (Eq. 22 scaled by `q · f_L`), outside the
    /// mechanical balance but needed for the enthalpy `∫ H dt` (Eq. 20).
    pub q_h0: usize,
    /// `Q_SDE = ∫ d_SE · (dl_SE/dt)² dt` in J (with serial damping).
    pub q_sde: Option<usize>,
    /// `W_SE = ∫ F_M · dl_SE/dt dt` in J (gearing closure, where the SE law does not set
    /// the force and so its energy is not a function of `l_SE`).
    pub w_se: Option<usize>,
    /// Number of states.
    pub n: usize,
}

impl Layout {
    /// The layout for a mechanical kind and the optional parts of the model.
    pub fn new(kind: MechKind, features: StateFeatures) -> Self {
        let StateFeatures { activation, serial_damping, gearing } = features;
        let mut n = 0;
        let mut next = || {
            n += 1;
            n - 1
        };
        let (l_m, v_m, l_ae, l_se) = match kind {
            MechKind::Kinematic => (None, None, None, Some(next())),
            MechKind::ForceClamp => {
                let l_ae = Some(next());
                (None, None, l_ae, features.clamp_carries_l_se().then(&mut next))
            }
            MechKind::Inertial => (Some(next()), Some(next()), None, Some(next())),
        };
        let act = activation.then(&mut next);
        let w_m = next();
        let w_ae = next();
        let q_pde = next();
        let q_h0 = next();
        let q_sde = serial_damping.then(&mut next);
        let w_se = gearing.then(&mut next);
        Layout { l_se, l_ae, l_m, v_m, act, w_m, w_ae, q_pde, q_h0, q_sde, w_se, n }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_dense_and_fit_the_buffer() {
        for kind in [MechKind::Kinematic, MechKind::ForceClamp, MechKind::Inertial] {
            for bits in 0..8u32 {
                let features =
                    StateFeatures { activation: bits & 1 != 0, serial_damping: bits & 2 != 0, gearing: bits & 4 != 0 };
                let l = Layout::new(kind, features);
                assert!(l.n <= MAX_STATES);
                let mut used: Vec<usize> = [
                    l.l_se,
                    l.l_ae,
                    l.l_m,
                    l.v_m,
                    l.act,
                    Some(l.w_m),
                    Some(l.w_ae),
                    Some(l.q_pde),
                    Some(l.q_h0),
                    l.q_sde,
                    l.w_se,
                ]
                .into_iter()
                .flatten()
                .collect();
                used.sort();
                assert_eq!(used, (0..l.n).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn a_force_clamp_carries_l_se_only_with_a_damper_or_gearing() {
        let clamp = |serial_damping, gearing| {
            Layout::new(MechKind::ForceClamp, StateFeatures { activation: false, serial_damping, gearing })
        };
        assert_eq!(clamp(false, false).l_se, None);
        assert_eq!(clamp(true, false).l_se, Some(1));
        assert_eq!(clamp(false, true).l_se, Some(1));
        assert_eq!(Layout::new(MechKind::Kinematic, StateFeatures::NONE).n, 5);
    }
}

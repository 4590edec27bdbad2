//! A run with forward sensitivities: the state `y` and `s_k = dy/dp_k` for every
//! direction `k`, integrated together (`s' = f_y s + f_p`, evaluated in one pass of the
//! right-hand side over `Dual<K>`) by Dormand-Prince 5(4) with error control over both,
//! and sampled on the output grid from the dense output, as `integrate::run` samples.
//!
//! * Initial state: the isometric equilibrium `F_SE(l_SE) = F_AE(q, l_M - l_SE)` (plus
//!   `F_PEE`) is found by bisection in `f64`; its derivative follows from the implicit
//!   function theorem, `dl_SE/dp = -(∂g/∂p) / (∂g/∂l_SE)`, both partials by dual
//!   evaluation (one Newton step in dual arithmetic from the converged root).
//! * Stop times: the jump map `G` of `Problem::transition` is evaluated over `Dual<K>`.
//!   A stop time `τ(p)` that moves with a direction (the release, and through it a
//!   lift-off time; a ramp corner, a length step, a point of the input signal) gets the
//!   jump condition `s+ = G_y (s- + f- dτ/dp) + G_τ dτ/dp + G_p - f+ dτ/dp`, the first
//!   three terms from one evaluation of `G` at the stop time over `Dual<K>`.
//! * Grid samples at a stop time take the state after the jump (as `integrate::run`).

use super::dopri::{self, Dense, Failure, Settings};
use super::dual::Dual;
use super::error::SensitivityError;
use super::lifted::{Lifted, Mech, PhaseR};
use super::output::{ErrorControl, Sensitivities, COLUMNS};
use super::params::{directions, Direction, Field};
use super::real::Real;
use super::rhs::{derivative, snapshot, snapshot_at, Snap};
use super::times::time_fields;
use crate::integrate::Control;
use crate::laws::SerialElastic;
use crate::model::activation::{ActivationDynamics, Drive};
use crate::problem::{Phase, Problem, MAX_STATES};
use crate::scenario::{grid_count, Scenario};
use std::sync::atomic::Ordering;

/// Runs `scenario` with the derivatives of every column of [`COLUMNS`] with respect to
/// each scenario path in `paths` (the paths `sedof fit --param` takes).
pub fn run(scenario: &Scenario, paths: &[&str], control: &Control) -> Result<Sensitivities, SensitivityError> {
    let dirs = directions(paths, scenario)?;
    run_directions(scenario, &dirs, control)
}

/// Whether a run of `scenario` with sensitivities along `dirs` can be made: the checks
/// [`run_directions`] makes before it integrates (no simulation).
pub fn check(scenario: &Scenario, dirs: &[Direction]) -> Result<(), SensitivityError> {
    check_supported(scenario, dirs)
}

/// Runs `scenario` with the derivatives along general [`Direction`]s (combinations of
/// fields, e.g. a parameter together with the release time it moves), with full error
/// control.
pub fn run_directions(
    scenario: &Scenario,
    dirs: &[Direction],
    control: &Control,
) -> Result<Sensitivities, SensitivityError> {
    run_with(scenario, dirs, control, ErrorControl::Full)
}

/// [`run_directions`] with a choice of what the error test covers.
pub fn run_with(
    scenario: &Scenario,
    dirs: &[Direction],
    control: &Control,
    errors: ErrorControl,
) -> Result<Sensitivities, SensitivityError> {
    run_columns(scenario, dirs, control, errors, &COLUMNS)
}

/// [`run_with`] for some of the [`COLUMNS`] only, in the order given (a fit needs `f_m`
/// and `v_m`): the samples' other quantities are not computed.
pub fn run_columns(
    scenario: &Scenario,
    dirs: &[Direction],
    control: &Control,
    errors: ErrorControl,
    columns: &[&str],
) -> Result<Sensitivities, SensitivityError> {
    let selected = columns
        .iter()
        .map(|c| {
            COLUMNS
                .iter()
                .position(|x| x == c)
                .ok_or_else(|| SensitivityError::Column { name: c.to_string(), known: COLUMNS.join(", ") })
        })
        .collect::<Result<Vec<usize>, _>>()?;
    check_supported(scenario, dirs)?;
    let problem = Problem::new(scenario)?;
    let mut out: Option<Sensitivities> = None;
    for chunk in dirs.chunks(8) {
        let part = match chunk.len() {
            1 => run_k::<1>(&problem, scenario, chunk, control, errors, &selected),
            2 => run_k::<2>(&problem, scenario, chunk, control, errors, &selected),
            3 => run_k::<3>(&problem, scenario, chunk, control, errors, &selected),
            4 => run_k::<4>(&problem, scenario, chunk, control, errors, &selected),
            5 => run_k::<5>(&problem, scenario, chunk, control, errors, &selected),
            6 => run_k::<6>(&problem, scenario, chunk, control, errors, &selected),
            _ => run_k::<8>(&problem, scenario, chunk, control, errors, &selected),
        }?;
        out = Some(match out {
            None => part,
            Some(mut all) => {
                all.directions.extend(part.directions);
                all.derivatives.extend(part.derivatives);
                all.steps += part.steps;
                all
            }
        });
    }
    out.ok_or_else(|| SensitivityError::Unsupported {
        path: String::new(),
        reason: "no directions given: name at least one scenario path".into(),
    })
}

/// What the differentiated model covers; everything else is refused up front.
fn check_supported(sc: &Scenario, dirs: &[Direction]) -> Result<(), SensitivityError> {
    // A stop time that moves must stay one stop time after t = 0 and before the end.
    let times = time_fields(sc.protocol(), sc.drive().signal());
    for (t, field) in &times {
        let Some(field) = field else { continue };
        if !dirs.iter().any(|d| d.weights.iter().any(|(f, w)| f == field && *w != 0.0)) {
            continue;
        }
        let name = time_name(sc, *field);
        if *t <= 0.0 {
            return Err(SensitivityError::Unsupported {
                path: name,
                reason: format!("{t} s: a stop time at or before t = 0 has no two-sided derivative"),
            });
        }
        if *t >= sc.duration() {
            return Err(SensitivityError::Unsupported {
                path: name,
                reason: format!(
                    "{t} s: at or after the end of the run ({} s) the time has no two-sided derivative",
                    sc.duration()
                ),
            });
        }
        if let Some((_, other)) = times.iter().find(|(x, f)| x == t && f.as_ref() != Some(field)) {
            let other = other.map_or("a length_table point".to_string(), |f| time_name(sc, f));
            return Err(SensitivityError::Unsupported {
                path: name,
                reason: format!("{t} s coincides with {other}: moving one would split one stop time into two"),
            });
        }
    }
    Ok(())
}

/// The scenario path of a time field (for messages).
fn time_name(sc: &Scenario, f: Field) -> String {
    let input = match sc.drive() {
        Drive::Prescribed(_) => "activation",
        Drive::Excited { .. } => "excitation",
    };
    match f {
        Field::RampStart => "protocol.start".into(),
        Field::RampStop => "protocol.stop".into(),
        Field::StepTime(k) => format!("protocol.steps.{k}.0"),
        Field::SignalTime(k) => format!("{input}.points.{k}.0"),
        Field::Release => "protocol.release".into(),
        other => format!("{other:?}"),
    }
}

/// One sample's columns over `Dual<K>`.
type Row<const K: usize> = [Dual<K>; COLUMNS.len()];

/// The energy terms a sample needs beyond the state: the events' work and loss so far
/// and the elastic energies at the start (`Problem::sample`'s `EventTotals`, `e_se0`,
/// `e_pee0`), over `Dual<K>`.
#[derive(Debug, Clone, Copy)]
struct Energies<const K: usize> {
    work: Dual<K>,
    loss: Dual<K>,
    e_se0: Dual<K>,
    e_pee0: Dual<K>,
}

/// The first 20 columns are the snapshot's and the state's quadratures; the rest need
/// the energy terms.
const SNAPSHOT_COLUMNS: usize = 20;

/// One sample's columns (`Problem::sample`'s quantities, in the order of [`COLUMNS`]);
/// without `e` only the first [`SNAPSHOT_COLUMNS`] (the rest are left zero).
fn row<const K: usize>(
    lp: &Lifted<'_, Dual<K>>,
    s: &Snap<Dual<K>>,
    ph: &Phase,
    y: &[Dual<K>],
    e: Option<&Energies<K>>,
) -> Row<K> {
    let l = &ph.layout;
    let z = Dual::cst(0.0);
    let p_m = s.f_m * s.v_m;
    let mut row = [z; COLUMNS.len()];
    row[..SNAPSHOT_COLUMNS].copy_from_slice(&[
        s.q, s.u, s.l_m, s.l_se, s.l_ae, s.v_m, s.v_se, s.v_ae, s.a_m, s.f_m, s.f_se, s.f_ae, s.f_m0, s.f_pde, s.d_pde,
        s.f_pee, p_m, y[l.w_ae], y[l.q_pde], y[l.q_h0],
    ]);
    let Some(e) = e else { return row };
    let p_ae = s.f_ae * s.v_ae;
    let p_pde = s.d_pde * s.v_ae * s.v_ae;
    let p_sde = s.d_se * s.v_se * s.v_se;
    // Under gearing the SE's work is a state (the law does not set the force).
    let (p_se, e_se) = match l.w_se {
        Some(i) => (s.f_m * s.v_se, y[i]),
        None => (s.f_se * s.v_se, lp.e_se(s.l_se)),
    };
    let e_pee = lp.e_pee(s.l_ae);
    let w_m = y[l.w_m] + e.work;
    let q_sde = l.q_sde.map_or(z, |i| y[i]);
    let residual = w_m - (y[l.w_ae] + y[l.q_pde] + q_sde + (e_se - e.e_se0) + (e_pee - e.e_pee0) + e.loss);
    let h0 = lp.h0 * s.f_m0;
    row[SNAPSHOT_COLUMNS..].copy_from_slice(&[
        s.f_sde,
        s.d_se,
        p_ae,
        p_pde,
        p_se,
        p_sde,
        s.f_pee * s.v_ae,
        e_se,
        e_pee,
        w_m,
        q_sde,
        e.loss,
        residual,
        h0,
        -p_m + p_pde + p_sde + h0,
        -p_ae + h0,
    ]);
    row
}

struct Runner<'a, const K: usize> {
    p: &'a Problem,
    lp: Lifted<'a, Dual<K>>,
    control: &'a Control,
    /// Sample times, values and derivatives, in the layout of [`Sensitivities`], written as
    /// the samples come (`n_grid` samples).
    t: Vec<f64>,
    values: Vec<f64>,
    derivatives: Vec<f64>,
    /// Each direction's unit for error control (derivatives are divided by it).
    scales: [f64; K],
    /// Indices into [`COLUMNS`] of the columns kept, and whether any is past the
    /// snapshot's (the energy terms are computed only then).
    selected: Vec<usize>,
    energy_columns: bool,
    n_grid: u64,
    rate: f64,
    grid_tol: f64,
    k: u64,
    steps: u64,
    attempts: u64,
    errors: ErrorControl,
    energies: Energies<K>,
}

fn run_k<const K: usize>(
    p: &Problem,
    sc: &Scenario,
    dirs: &[Direction],
    control: &Control,
    errors: ErrorControl,
    selected: &[usize],
) -> Result<Sensitivities, SensitivityError> {
    let lanes = |f: Field| -> Vec<f64> {
        let mut v = vec![0.0; K];
        for (k, d) in dirs.iter().enumerate() {
            v[k] = d.weights.iter().filter(|(g, _)| *g == f).map(|(_, w)| w * d.scale).sum();
        }
        v
    };
    let lp = Lifted::<Dual<K>>::new(p, sc, &lanes);
    let rate = p.output_rate();
    let n_grid = grid_count(p.duration(), rate);
    let mut r = Runner {
        p,
        lp,
        control,
        t: Vec::with_capacity(n_grid as usize),
        values: Vec::with_capacity(n_grid as usize * selected.len()),
        derivatives: vec![0.0; K * n_grid as usize * selected.len()],
        selected: selected.to_vec(),
        energy_columns: selected.iter().any(|&c| c >= SNAPSHOT_COLUMNS),
        scales: std::array::from_fn(|k| dirs.get(k).map_or(1.0, |d| d.scale)),
        n_grid,
        rate,
        grid_tol: 1e-6 / rate,
        k: 0,
        steps: 0,
        attempts: 0,
        errors,
        energies: Energies {
            work: Dual::cst(0.0),
            loss: Dual::cst(0.0),
            e_se0: Dual::cst(0.0),
            e_pee0: Dual::cst(0.0),
        },
    };
    let (ph0, y0) = p.initial();
    let y0 = initial_state(&r.lp, p, sc, &ph0, y0, &lanes);
    // `Problem`'s e_se0 and e_pee0 over `Dual<K>` (0 under gearing, where W_SE is a state).
    let l_se0 = y0[ph0.layout.l_se.expect("every protocol starts kinematic")];
    if let Mech::Kinematic { l0, .. } = r.lp.phase(&ph0).mech {
        r.energies.e_pee0 = r.lp.e_pee(l0 - l_se0).with_re(p.e_pee0());
    }
    if ph0.layout.w_se.is_none() {
        r.energies.e_se0 = r.lp.e_se(l_se0).with_re(p.e_se0());
    }
    let mut ph = p.phase_at(0.0);
    let mut y = r.jump(&ph0, &ph, 0.0, &y0, [0.0; K]);
    let mut t = 0.0;
    let stops = p.stops().to_vec();
    for (i, &stop) in stops.iter().enumerate() {
        let final_phase = i + 1 == stops.len();
        r.emit_at_start(&ph, t, &y);
        let end_events = final_phase && p.has_event_at(stop);
        y = r.integrate(&ph, t, stop, &y, final_phase && !end_events)?;
        if final_phase {
            if end_events {
                let new = p.phase_at(stop);
                y = r.jump(&ph, &new, stop, &y, r.dtau(stop));
                ph = new;
                r.emit_at_start(&ph, stop, &y);
            }
            r.emit_remaining(&ph, stop, &y);
            break;
        }
        let new = p.phase_at(stop);
        y = r.jump(&ph, &new, stop, &y, r.dtau(stop));
        ph = new;
        t = stop;
    }
    debug_assert_eq!(r.t.len() as u64, r.n_grid, "every grid point is sampled");
    // A chunk of fewer directions than K (K = 8 for 7) leaves lanes unused.
    r.derivatives.truncate(dirs.len() * r.t.len() * selected.len());
    Ok(Sensitivities {
        directions: dirs.iter().map(|d| d.name.clone()).collect(),
        columns: selected.iter().map(|&c| COLUMNS[c]).collect(),
        t: r.t,
        values: r.values,
        derivatives: r.derivatives,
        steps: r.steps,
    })
}

/// The initial state over `Dual<K>`: its value is the problem's, bit for bit.
fn initial_state<const K: usize>(
    lp: &Lifted<'_, Dual<K>>,
    p: &Problem,
    sc: &Scenario,
    ph0: &Phase,
    y0: &[f64],
    lanes: &dyn Fn(Field) -> Vec<f64>,
) -> Vec<Dual<K>> {
    let lay = &ph0.layout;
    let mut y: Vec<Dual<K>> = y0.iter().map(|v| Dual::cst(*v)).collect();
    // The input at t = 0 over `R` (a signal value can be a parameter).
    let u0 = lp.phase(ph0).input.0;
    let act = match (&p.drive, lay.act) {
        (Drive::Excited { dynamics, initial, .. }, Some(i)) => {
            // `ActivationDynamics::steady_state` of the input, unless given.
            let a = match (initial, dynamics, lp.act) {
                (None, ActivationDynamics::FirstOrder { .. }, super::lifted::Act::FirstOrder { q_min, .. }) => {
                    u0.max(q_min)
                }
                (None, ActivationDynamics::Hatze(_), _) => u0,
                _ => Dual::cst(y0[i]),
            };
            y[i] = a.with_re(y0[i]);
            Some(y[i])
        }
        _ => None,
    };
    let i = lay.l_se.expect("every protocol starts kinematic");
    let l_se0 = y0[i];
    let crate::problem::Mechanics::Kinematic { l0: l_m0, .. } = ph0.mech else {
        unreachable!("every protocol starts with a held length")
    };
    let l_m = Dual::<K>::cst(0.0).with_re(l_m0) + Dual::new(0.0, lane_array::<K>(&lanes(Field::Length)));
    y[i] = if sc.initial().l_se.is_some() {
        lp.initial_l_se.with_re(l_se0)
    } else if l_se0 == p.muscle.serial.slack_length() {
        lp.slack().with_re(l_se0)
    } else {
        // g(l_SE, p) = F_SE(l_SE) - F_AE(q, l_M - l_SE) - F_PEE(l_M - l_SE) = 0.
        let g = |lx: &Lifted<'_, Dual<K>>, l_se: Dual<K>, l_m: Dual<K>, act: Option<Dual<K>>, u0: Dual<K>| {
            let l_ae = l_m - l_se;
            let q = act.map_or(u0, |a| lx.activation(a, l_ae));
            lx.f_se(l_se) - (q * lx.f_ae_max * lx.f_l(l_ae) + lx.f_pee(l_ae))
        };
        let gp = g(lp, Dual::cst(l_se0), l_m, act, u0);
        let zero = |_: Field| vec![0.0; K];
        let lz = Lifted::<Dual<K>>::new(p, sc, &zero);
        let gl =
            g(&lz, Dual::new(l_se0, [1.0; K]), Dual::cst(l_m0), act.map(|a| Dual::cst(a.re)), Dual::cst(u0.re)).eps[0];
        let mut eps = [0.0; K];
        for (k, e) in eps.iter_mut().enumerate() {
            *e = -gp.eps[k] / gl;
        }
        Dual::new(l_se0, eps)
    };
    y
}

fn lane_array<const K: usize>(v: &[f64]) -> [f64; K] {
    let mut a = [0.0; K];
    a.copy_from_slice(&v[..K]);
    a
}

impl<const K: usize> Runner<'_, K> {
    fn grid_time(&self, k: u64) -> f64 {
        k as f64 / self.rate
    }

    /// `dτ/dp` of a stop time: the lanes of the fields that set it.
    fn dtau(&self, stop: f64) -> [f64; K] {
        self.lp.stop_time(stop).eps
    }

    fn rhs(&self, ph: &Phase, t: f64, y: &[Dual<K>], dy: &mut [Dual<K>]) {
        let s = snapshot_at(&self.lp, ph, &self.lp.phase(ph), Dual::cst(t), y);
        derivative(&self.lp, &ph.layout, &s, dy);
    }

    /// The state after the stop time `t` with the jump condition for a moving `t`.
    /// The state after the stop time `t` with the jump condition for a moving `t`; the
    /// events' work and loss (a length step, a quick release's recoil) are added up as
    /// `Problem::transition` reports them.
    fn jump(&mut self, old: &Phase, new: &Phase, t: f64, y: &[Dual<K>], dtau: [f64; K]) -> Vec<Dual<K>> {
        let moving = dtau.iter().any(|d| *d != 0.0);
        let mut shifted = y.to_vec();
        if moving {
            let mut f = [Dual::<K>::cst(0.0); MAX_STATES];
            self.rhs(old, t, y, &mut f[..y.len()]);
            for (v, fi) in shifted.iter_mut().zip(&f) {
                for (e, d) in v.eps.iter_mut().zip(dtau) {
                    *e += fi.re * d;
                }
            }
        }
        let mut out = vec![Dual::<K>::cst(0.0); new.layout.n];
        let (lo, ln) = (&old.layout, &new.layout);
        // The jump map along the moving stop time (`G_τ dτ/dp` with `G_y`, `G_p`): the old
        // phase evaluated at the stop time over `R`.
        let s = snapshot_at(&self.lp, old, &self.lp.phase(old), self.lp.stop_time(t), &shifted);
        if let (Some(a), Some(b)) = (lo.act, ln.act) {
            out[b] = shifted[a];
        }
        out[ln.w_m] = shifted[lo.w_m];
        out[ln.w_ae] = shifted[lo.w_ae];
        out[ln.q_pde] = shifted[lo.q_pde];
        out[ln.q_h0] = shifted[lo.q_h0];
        if let (Some(a), Some(b)) = (lo.q_sde, ln.q_sde) {
            out[b] = shifted[a];
        }
        if let (Some(a), Some(b)) = (lo.w_se, ln.w_se) {
            out[b] = shifted[a];
        }
        match self.lp.mechanics(new) {
            Mech::Kinematic { l0, .. } => {
                let delta = l0 - s.l_m;
                let l_se = s.l_se + delta;
                out[ln.l_se.expect("kinematic")] = l_se;
                if delta.re != 0.0 && self.p.length_step_at(t).is_some() {
                    self.energies.work = self.energies.work + (self.lp.e_se(l_se) - self.lp.e_se(s.l_se));
                }
            }
            Mech::ForceClamp { force, l_se: l_clamp } => {
                out[ln.l_ae.expect("clamp")] = s.l_ae;
                match ln.l_se {
                    // A damped or geared SE keeps its length through the force step.
                    Some(i) => out[i] = s.l_se,
                    // The recoil: the load does F · Δl_SE of work, the rest of ΔE_SE is lost.
                    None if old.mech.kind() != new.mech.kind() => {
                        let work = force * (l_clamp - s.l_se);
                        let e = &mut self.energies;
                        e.work = e.work + work;
                        e.loss = e.loss + (work - (self.lp.e_se(l_clamp) - self.lp.e_se(s.l_se)));
                    }
                    None => {}
                }
            }
            Mech::Inertial { .. } => {
                out[ln.l_m.expect("inertial")] = s.l_m;
                out[ln.v_m.expect("inertial")] = s.v_m;
                out[ln.l_se.expect("inertial")] = s.l_se;
            }
        }
        if moving {
            let mut f = [Dual::<K>::cst(0.0); MAX_STATES];
            self.rhs(new, t, &out, &mut f[..out.len()]);
            for (v, fi) in out.iter_mut().zip(&f) {
                for (e, d) in v.eps.iter_mut().zip(dtau) {
                    *e -= fi.re * d;
                }
            }
        }
        out
    }

    /// Samples grid time `tk` at `t` in phase `ph` (over `R`: `phr`).
    fn sample(&mut self, ph: &Phase, phr: &PhaseR<Dual<K>>, t: f64, tk: f64, y: &[Dual<K>]) {
        let s = snapshot_at(&self.lp, ph, phr, Dual::cst(t), y);
        let row = row(&self.lp, &s, ph, y, self.energy_columns.then_some(&self.energies));
        let (i, n, nc) = (self.t.len(), self.n_grid as usize, self.selected.len());
        self.t.push(tk);
        self.values.extend(self.selected.iter().map(|&c| row[c].re));
        for (k, scale) in self.scales.iter().enumerate() {
            let out = &mut self.derivatives[(k * n + i) * nc..][..nc];
            for (o, &c) in out.iter_mut().zip(&self.selected) {
                *o = row[c].eps[k] / scale;
            }
        }
        self.k += 1;
    }

    fn emit_at_start(&mut self, ph: &Phase, t: f64, y: &[Dual<K>]) {
        let phr = self.lp.phase(ph);
        while self.k < self.n_grid && self.grid_time(self.k) <= t + self.grid_tol {
            let tk = self.grid_time(self.k);
            self.sample(ph, &phr, tk.max(ph.t0), tk, y);
        }
    }

    fn emit_remaining(&mut self, ph: &Phase, t_end: f64, y: &[Dual<K>]) {
        let phr = self.lp.phase(ph);
        while self.k < self.n_grid {
            let tk = self.grid_time(self.k);
            self.sample(ph, &phr, t_end, tk, y);
        }
    }

    /// Integrates one phase from `t0` to `t1`, sampling the grid on the way.
    fn integrate(
        &mut self,
        ph: &Phase,
        t0: f64,
        t1: f64,
        y: &[Dual<K>],
        fin: bool,
    ) -> Result<Vec<Dual<K>>, SensitivityError> {
        let n = y.len();
        let mut z = vec![0.0; n * (1 + K)];
        pack(y, &mut z);
        let solver = self.p.solver();
        let controlled = match self.errors {
            ErrorControl::Full => usize::MAX,
            ErrorControl::State => n,
        };
        let opts = Settings {
            rtol: solver.rtol,
            atol: solver.atol,
            budget: solver.max_steps.saturating_sub(self.attempts),
            controlled,
        };
        let phr = self.lp.phase(ph);
        let lp = self.lp.clone();
        let mut f = |t: f64, z: &[f64], dz: &mut [f64]| {
            let mut yd = [Dual::<K>::cst(0.0); MAX_STATES];
            unpack(z, &mut yd[..n]);
            let s = snapshot(&lp, ph, &phr, Dual::cst(t), &yd[..n]);
            let mut dd = [Dual::<K>::cst(0.0); MAX_STATES];
            derivative(&lp, &ph.layout, &s, &mut dd[..n]);
            pack(&dd[..n], dz);
        };
        let mut buf = vec![0.0; z.len()];
        let mut yd = vec![Dual::<K>::cst(0.0); n];
        let mut failure: Option<SensitivityError> = None;
        let mut on_step = |d: &Dense| -> bool {
            let t = d.t_prev + d.h;
            d.at(t, &mut buf);
            unpack(&buf, &mut yd);
            let plain: Vec<f64> = yd.iter().map(|v| v.re).collect();
            if let Some(why) = self.p.impossible(&self.p.snapshot(ph, t, &plain)) {
                failure = Some(SensitivityError::Failed { t, message: format!("{why:?}") });
                return false;
            }
            if self.control.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed)) {
                failure = Some(SensitivityError::Failed { t, message: "interrupted".into() });
                return false;
            }
            self.steps += 1;
            let end = if fin && t >= t1 { t + self.grid_tol } else { t - self.grid_tol };
            while self.k < self.n_grid && self.grid_time(self.k) <= end {
                let tk = self.grid_time(self.k);
                let ti = tk.clamp(d.t_prev, t);
                d.at(ti, &mut buf);
                unpack(&buf, &mut yd);
                self.sample(ph, &phr, ti, tk, &yd);
            }
            true
        };
        let result = dopri::integrate(&mut f, t0, t1, &z, &opts, &mut on_step);
        if let Some(e) = failure {
            return Err(e);
        }
        let (z1, attempts) = result.map_err(|e| match e {
            Failure::StepSize(t) => SensitivityError::Failed { t, message: "step size too small".into() },
            Failure::Budget(t) => SensitivityError::Failed {
                t,
                message: format!("solver.max_steps = {}: step budget exhausted", solver.max_steps),
            },
            Failure::Stopped(t) => SensitivityError::Failed { t, message: "stopped".into() },
        })?;
        self.attempts += attempts;
        let mut out = vec![Dual::<K>::cst(0.0); n];
        unpack(&z1, &mut out);
        Ok(out)
    }
}

/// `[values; lane 0; lane 1; …]`.
#[inline(always)]
fn pack<const K: usize>(y: &[Dual<K>], z: &mut [f64]) {
    let n = y.len();
    for (i, v) in y.iter().enumerate() {
        z[i] = v.re;
        for k in 0..K {
            z[n * (1 + k) + i] = v.eps[k];
        }
    }
}

#[inline(always)]
fn unpack<const K: usize>(z: &[f64], y: &mut [Dual<K>]) {
    let n = y.len();
    for (i, v) in y.iter_mut().enumerate() {
        v.re = z[i];
        for k in 0..K {
            v.eps[k] = z[n * (1 + k) + i];
        }
    }
}

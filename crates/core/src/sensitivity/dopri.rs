//! Dormand-Prince 5(4) on a heap vector of any length, with its 4th-order continuous
//! extension (Hairer, Nørsett & Wanner, *Solving ODEs I*, Sec. II.5-6), for the state
//! augmented with its sensitivities. The error test covers every component (state and
//! sensitivities alike), or the leading state components only
//! ([`ErrorControl`](super::ErrorControl)).
//!
//! The state's own dopri5 (`integrate/explicit.rs`, from `ode_solvers`) is built on stack
//! vectors of 5 to 10 components; the augmented system has `n (1 + K)` of them.

/// Nodes.
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
/// Stage coefficients (row i: a_i1 .. a_i,i-1).
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// 5th-order minus embedded 4th-order weights.
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];
/// Dense-output coefficients.
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Why an integration stopped.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Failure {
    /// The step size fell below round-off at `t`.
    StepSize(f64),
    /// The step budget ran out at `t`.
    Budget(f64),
    /// The caller stopped it at `t`.
    Stopped(f64),
}

/// One accepted step's interpolant: `y(t_prev + θh)`.
pub(crate) struct Dense {
    pub t_prev: f64,
    pub h: f64,
    r: [Vec<f64>; 5],
}

impl Dense {
    /// The interpolated state at `t` in `[t_prev, t_prev + h]`.
    pub fn at(&self, t: f64, out: &mut [f64]) {
        let th = (t - self.t_prev) / self.h;
        let th1 = 1.0 - th;
        let [r1, r2, r3, r4, r5] = &self.r;
        for i in 0..out.len() {
            out[i] = r1[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])));
        }
    }
}

/// The right-hand side `f(t, y, dy)`.
pub(crate) type Rhs<'a> = &'a mut dyn FnMut(f64, &[f64], &mut [f64]);

/// Settings of one integration.
pub(crate) struct Settings {
    pub rtol: f64,
    pub atol: f64,
    /// Largest number of step attempts.
    pub budget: u64,
    /// The error test covers the first `controlled` components (all: `usize::MAX`).
    pub controlled: usize,
}

/// Integrates `y' = f(t, y)` from `t0` to `t1`, handing every accepted step's interpolant
/// to `on_step` (which may stop the run by returning false). Returns the state at `t1`
/// and the attempts used.
pub(crate) fn integrate(
    f: Rhs<'_>,
    t0: f64,
    t1: f64,
    y0: &[f64],
    opts: &Settings,
    on_step: &mut dyn FnMut(&Dense) -> bool,
) -> Result<(Vec<f64>, u64), Failure> {
    let n = y0.len();
    let mut y = y0.to_vec();
    let mut k: [Vec<f64>; 7] = std::array::from_fn(|_| vec![0.0; n]);
    let mut tmp = vec![0.0; n];
    let mut y_new = vec![0.0; n];
    let mut dense = Dense { t_prev: t0, h: 0.0, r: std::array::from_fn(|_| vec![0.0; n]) };
    let mut t = t0;
    let mut attempts = 0u64;
    if t1 <= t0 {
        return Ok((y, 0));
    }
    f(t, &y, &mut k[0]);
    let scale = |a: f64, b: f64| opts.atol + opts.rtol * a.abs().max(b.abs());
    let mut h = initial_step(f, t, &y, &k[0], t1 - t0, opts, &mut tmp);
    let mut err_old: f64 = 1e-4;
    let mut rejected_last = false;
    while t < t1 {
        if attempts >= opts.budget {
            return Err(Failure::Budget(t));
        }
        attempts += 1;
        let last = t + h >= t1 || t + 1.01 * h >= t1;
        if last {
            h = t1 - t;
        }
        if h <= 4.0 * f64::EPSILON * t.abs().max(1e-300) || !h.is_finite() {
            return Err(Failure::StepSize(t));
        }
        for s in 1..7 {
            for i in 0..n {
                let mut acc = 0.0;
                for (j, kj) in k.iter().enumerate().take(s) {
                    acc += A[s][j] * kj[i];
                }
                tmp[i] = y[i] + h * acc;
            }
            f(t + C[s] * h, &tmp, &mut k[s]);
            if s == 6 {
                y_new.copy_from_slice(&tmp);
            }
        }
        let mut err = 0.0;
        let nc = opts.controlled.min(n);
        for i in 0..nc {
            let mut e = 0.0;
            for (j, kj) in k.iter().enumerate() {
                e += E[j] * kj[i];
            }
            let sc = scale(y[i], y_new[i]);
            let r = h * e / sc;
            err += r * r;
        }
        let err = (err / nc as f64).sqrt();
        if !err.is_finite() {
            h *= 0.2;
            rejected_last = true;
            continue;
        }
        if err <= 1.0 {
            // Lund stabilisation (beta = 0.04), as in Hairer's dopri5.
            let mut fac = err.powf(0.2 - 0.04 * 0.75) / err_old.max(1e-4).powf(0.04) / 0.9;
            fac = fac.clamp(0.1, 5.0);
            if rejected_last {
                fac = fac.max(1.0);
            }
            err_old = err.max(1e-4);
            dense.t_prev = t;
            dense.h = h;
            for i in 0..n {
                let ydiff = y_new[i] - y[i];
                let bspl = h * k[0][i] - ydiff;
                dense.r[0][i] = y[i];
                dense.r[1][i] = ydiff;
                dense.r[2][i] = bspl;
                dense.r[3][i] = ydiff - h * k[6][i] - bspl;
                let mut d = 0.0;
                for (j, kj) in k.iter().enumerate() {
                    d += D[j] * kj[i];
                }
                dense.r[4][i] = h * d;
            }
            t = if last { t1 } else { t + h };
            std::mem::swap(&mut y, &mut y_new);
            // First same as last.
            let (first, rest) = k.split_at_mut(1);
            first[0].copy_from_slice(&rest[5]);
            if !on_step(&dense) {
                return Err(Failure::Stopped(t));
            }
            h /= fac;
            rejected_last = false;
        } else {
            h /= (err.powf(0.2 - 0.04 * 0.75) / 0.9).min(5.0);
            rejected_last = true;
        }
    }
    Ok((y, attempts))
}

/// Hairer's starting step guess.
fn initial_step(f: Rhs<'_>, t: f64, y: &[f64], f0: &[f64], span: f64, opts: &Settings, tmp: &mut [f64]) -> f64 {
    let n = y.len() as f64;
    let sc = |i: usize| opts.atol + opts.rtol * y[i].abs();
    let d0 = (y.iter().enumerate().map(|(i, v)| (v / sc(i)).powi(2)).sum::<f64>() / n).sqrt();
    let d1 = (f0.iter().enumerate().map(|(i, v)| (v / sc(i)).powi(2)).sum::<f64>() / n).sqrt();
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    h0 = h0.min(span);
    let y1: Vec<f64> = y.iter().zip(f0).map(|(a, b)| a + h0 * b).collect();
    f(t + h0, &y1, tmp);
    let d2 = (tmp.iter().zip(f0).enumerate().map(|(i, (a, b))| ((a - b) / sc(i)).powi(2)).sum::<f64>() / n).sqrt() / h0;
    let h1 = if d1.max(d2) <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d1.max(d2)).powf(0.2) };
    (100.0 * h0).min(h1).min(span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_an_oscillator_and_interpolates_between_steps() {
        // y'' = -y: y = (cos t, -sin t).
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        };
        let opts = Settings { rtol: 1e-10, atol: 1e-12, budget: 100_000, controlled: usize::MAX };
        let mut worst: f64 = 0.0;
        let mut out = [0.0; 2];
        let mut steps = 0;
        let (y, _) = integrate(&mut f, 0.0, 10.0, &[1.0, 0.0], &opts, &mut |d| {
            steps += 1;
            let t = d.t_prev + 0.37 * d.h;
            d.at(t, &mut out);
            worst = worst.max((out[0] - t.cos()).abs()).max((out[1] + t.sin()).abs());
            true
        })
        .unwrap();
        assert!((y[0] - 10f64.cos()).abs() < 1e-8 && (y[1] + 10f64.sin()).abs() < 1e-8, "{y:?}");
        assert!(worst < 1e-8, "dense output error {worst}");
        assert!(steps > 10 && steps < 2000, "{steps} steps");
    }
}

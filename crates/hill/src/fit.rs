//! Fitting Hill's hyperbola, `(F_M + A) · dl_M/dt = -B · (F_M,0 - F_M)` (Eq. 10), to
//! steady points, and comparing the fit with the closed forms (Eqs. 13-14).
//!
//! Each point is fitted in the variable that was measured: a force-clamp point by its
//! velocity `dl_M/dt = -B (F_M,0 - F) / (F + A)`, a ramp point by its force
//! `F = (B F_M,0 + A v) / (B - v)` (Eq. 10 solved either way). The two kinds of
//! residual are made dimensionless by fixed scales (velocity by `l_M,max`, force by
//! `F_M,0`, both of the closed-form prediction) so a mixed sweep has one objective; the
//! reported `rms` is that dimensionless RMS, and `rms_velocity` (m/s) and `rms_force` (N)
//! are the physical RMS of each kind.
//!
//! The start point comes from the data alone: Eq. (10) is linear in `(A, B, B·F_M,0)`
//! when written as `F·v = -A·v + B·F - B·F_M,0`, so an ordinary least-squares solve of
//! that form gives it; Levenberg-Marquardt ([`crate::lm`]) then minimises the proper
//! residuals within `A >= 0`, `B > 0`, `F_M,0 > 0`.

use crate::sweep::{Mode, SteadyPoint};
use sedof_core::analytic::HillParams;
use sedof_lm::{self as lm, Options, Residuals};

/// A fitted hyperbola.
#[derive(Debug, Clone, PartialEq)]
pub struct HillFit {
    /// `A` in N.
    pub a: f64,
    /// `B` in m/s.
    pub b: f64,
    /// `F_M,0` in N.
    pub f_m0: f64,
    /// Standard errors of `A`, `B`, `F_M,0` (linearised covariance; `None` on a bound or
    /// with too few points).
    pub sigma: [Option<f64>; 3],
    /// Dimensionless RMS of the scaled residuals.
    pub rms: f64,
    /// RMS velocity residual of force-clamp points in m/s (`None` without such points).
    pub rms_velocity: Option<f64>,
    /// RMS force residual of ramp points in N (`None` without such points).
    pub rms_force: Option<f64>,
    /// Points used (settled ones).
    pub n_points: usize,
    /// LM iterations.
    pub iterations: usize,
    /// LM termination, in words.
    pub termination: String,
}

impl HillFit {
    /// `A_rel = A / F_M,0`.
    pub fn a_rel(&self) -> f64 {
        self.a / self.f_m0
    }
    /// `l_M,max = B · F_M,0 / A` in m/s (Eq. 15).
    pub fn v_max(&self) -> f64 {
        self.b * self.f_m0 / self.a
    }
}

struct Hyperbola<'a> {
    points: &'a [(Mode, f64, f64)],
    v_scale: f64,
    f_scale: f64,
}

impl Residuals for Hyperbola<'_> {
    fn len(&self) -> usize {
        self.points.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        let (a, b, f0) = (p[0], p[1], p[2]);
        for (ri, &(mode, f, v)) in r.iter_mut().zip(self.points) {
            *ri = match mode {
                Mode::Isotonic | Mode::Inertial => (-b * (f0 - f) / (f + a) - v) / self.v_scale,
                Mode::Isovelocity => ((b * f0 + a * v) / (b - v) - f) / self.f_scale,
            };
        }
    }
    fn jacobian(&self, p: &[f64], j: &mut [f64]) -> bool {
        let (a, b, f0) = (p[0], p[1], p[2]);
        for (row, &(mode, f, v)) in j.chunks_exact_mut(3).zip(self.points) {
            match mode {
                Mode::Isotonic | Mode::Inertial => {
                    let s = self.v_scale;
                    row[0] = b * (f0 - f) / ((f + a) * (f + a)) / s;
                    row[1] = -(f0 - f) / (f + a) / s;
                    row[2] = -b / (f + a) / s;
                }
                Mode::Isovelocity => {
                    let s = self.f_scale;
                    let d = b - v;
                    row[0] = v / d / s;
                    row[1] = (f0 * d - (b * f0 + a * v)) / (d * d) / s;
                    row[2] = b / d / s;
                }
            }
        }
        true
    }
}

/// Why no fit was made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// Too few settled points.
    #[error("only {0} settled point(s): a fit of (A, B, F_M,0) needs at least 4")]
    TooFewPoints(usize),
    /// The solver failed.
    #[error("fit failed: {0}")]
    Solver(#[from] lm::LmError),
}

/// Fits Eq. (10) to the settled points. `scale` gives the prediction used to scale the
/// residuals (only its `l_M,max` and `F_M,0` matter).
pub fn fit(points: &[SteadyPoint], scale: (&HillParams, f64)) -> Result<HillFit, FitError> {
    let data: Vec<(Mode, f64, f64)> = points
        .iter()
        .filter(|p| p.settled && p.f_m.is_finite() && p.v_m.is_finite())
        .map(|p| (p.job.mode, p.f_m, p.v_m))
        .collect();
    if data.len() < 4 {
        return Err(FitError::TooFewPoints(data.len()));
    }
    let (pred, f_m0) = scale;
    let model = Hyperbola { points: &data, v_scale: pred.v_max(f_m0), f_scale: f_m0 };
    let p0 = linear_start(&data).unwrap_or([pred.a(f_m0), pred.b(), f_m0]);
    let p0 = [p0[0].max(0.0), p0[1].max(1e-12 * pred.b()), p0[2].max(1e-12 * f_m0)];
    let opts = Options::default()
        .with_bounds(vec![0.0, 1e-12 * pred.b(), 1e-12 * f_m0], vec![f64::INFINITY; 3])?
        .with_max_iterations(500)?;
    let r = lm::minimize(&model, &p0, &opts)?;
    let rms_of = |mode: Mode, scale: f64| {
        let v: Vec<f64> = data
            .iter()
            .zip(&r.residuals)
            .filter(|(d, _)| d.0.measures_velocity() == mode.measures_velocity())
            .map(|(_, x)| x * scale)
            .collect();
        (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
    };
    Ok(HillFit {
        a: r.params[0],
        b: r.params[1],
        f_m0: r.params[2],
        sigma: [r.std_errors[0], r.std_errors[1], r.std_errors[2]],
        rms: r.rms,
        rms_velocity: rms_of(Mode::Isotonic, model.v_scale),
        rms_force: rms_of(Mode::Isovelocity, model.f_scale),
        n_points: data.len(),
        iterations: r.iterations,
        termination: r.termination.to_string(),
    })
}

/// Least squares of `A·v - B·F + C = -F·v` for `(A, B, C = B·F_M,0)`.
fn linear_start(data: &[(Mode, f64, f64)]) -> Option<[f64; 3]> {
    let mut m = [[0.0; 3]; 3];
    let mut rhs = [0.0; 3];
    for &(_, f, v) in data {
        let row = [v, -f, 1.0];
        for i in 0..3 {
            rhs[i] += row[i] * (-f * v);
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
        }
    }
    let x = solve3(m, rhs)?;
    (x[1] > 0.0 && x[2] > 0.0).then(|| [x[0], x[1], x[2] / x[1]])
}

/// Gaussian elimination with partial pivoting for a 3 × 3 system.
fn solve3(mut m: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for c in 0..3 {
        let p = (c..3).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if m[p][c].abs() < 1e-300 {
            return None;
        }
        m.swap(c, p);
        b.swap(c, p);
        let pivot = m[c];
        for r in c + 1..3 {
            let k = m[r][c] / pivot[c];
            for (x, y) in m[r].iter_mut().zip(pivot).skip(c) {
                *x -= k * y;
            }
            b[r] -= k * b[c];
        }
    }
    let mut x = [0.0; 3];
    for r in (0..3).rev() {
        x[r] = (b[r] - (r + 1..3).map(|j| m[r][j] * x[j]).sum::<f64>()) / m[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Relative difference `(x - reference) / reference`.
pub fn rel_diff(x: f64, reference: f64) -> f64 {
    (x - reference) / reference
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Job;

    fn point(mode: Mode, f: f64, v: f64) -> SteadyPoint {
        SteadyPoint {
            job: Job { mode, target: 0.0 },
            f_m: f,
            v_m: v,
            kappa_eff: None,
            settled: true,
            t: 0.0,
            spread: 0.0,
            note: None,
        }
    }

    /// Exact points of a known hyperbola (both kinds mixed) give back its parameters.
    #[test]
    fn exact_points_recover_the_hyperbola() {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.01, kappa: 0.2 };
        let f0 = 30.0;
        let mut pts = Vec::new();
        for i in 0..8 {
            let f = f0 * (i as f64 + 0.5) / 8.0;
            pts.push(point(Mode::Isotonic, f, p.velocity(f, f0)));
            let v = -p.v_max(f0) * (i as f64 + 0.5) / 8.0;
            pts.push(point(Mode::Isovelocity, p.force(v, f0).unwrap(), v));
        }
        // A point that did not settle must not count.
        let mut bad = point(Mode::Isotonic, 10.0, 1.0);
        bad.settled = false;
        pts.push(bad);
        let guess = HillParams { r_pde: 0.05, ..p };
        let fit = fit(&pts, (&guess, 25.0)).unwrap();
        assert_eq!(fit.n_points, 16);
        assert!(rel_diff(fit.a, p.a(f0)).abs() < 1e-9, "{} vs {}", fit.a, p.a(f0));
        assert!(rel_diff(fit.b, p.b()).abs() < 1e-9);
        assert!(rel_diff(fit.f_m0, f0).abs() < 1e-9);
        assert!(fit.rms < 1e-9);
    }

    /// A slightly perturbed curve: the fit's standard errors are of the size of the
    /// perturbation, and the true parameters lie within a few of them.
    #[test]
    fn perturbed_points_give_a_plausible_uncertainty() {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.2, kappa: 0.0 };
        let f0 = 30.0;
        let e = [1.0, -0.7, 0.3, -1.2, 0.9, -0.2, 0.5, -0.6, 1.1, -0.9];
        let pts: Vec<_> = (0..10)
            .map(|i| {
                let f = f0 * (i as f64 + 0.5) / 10.0;
                point(Mode::Isotonic, f, p.velocity(f, f0) * (1.0 + 1e-3 * e[i]))
            })
            .collect();
        let fit = fit(&pts, (&p, f0)).unwrap();
        for (k, truth) in [p.a(f0), p.b(), f0].into_iter().enumerate() {
            let got = [fit.a, fit.b, fit.f_m0][k];
            let s = fit.sigma[k].unwrap();
            assert!(s > 0.0 && s < 0.05 * truth.abs(), "sigma {k} = {s}");
            assert!((got - truth).abs() < 5.0 * s, "param {k}: {got} vs {truth} ± {s}");
        }
        assert!(fit.rms_velocity.unwrap() > 0.0 && fit.rms_force.is_none());
    }

    #[test]
    fn too_few_points_is_an_error() {
        let p = HillParams { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.2, kappa: 0.0 };
        let pts = vec![point(Mode::Isotonic, 10.0, -0.1); 3];
        assert_eq!(fit(&pts, (&p, 30.0)).unwrap_err(), FitError::TooFewPoints(3));
    }
}

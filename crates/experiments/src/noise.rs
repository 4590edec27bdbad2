//! How much each record's residuals weigh in a fit (`--weights`), and the noise level
//! of a record estimated from the record alone.
//!
//! The noise estimate needs no model: each interior point is compared with the straight
//! line through its two neighbours, `d_i = y_i − (w y_{i−1} + (1 − w) y_{i+1})` with
//! `w = (x_{i+1} − x_i) / (x_{i+1} − x_{i−1})`. For a smooth curve plus independent noise
//! of standard deviation `σ`, `d_i` is the noise alone up to the curvature term, with
//! variance `σ² (1 + w² + (1 − w)²)`. The estimate is robust, so the few corners of a
//! record (a stimulus onset, a release) do not dominate it:
//! `σ = 1.4826 · median(|d_i| / sqrt(1 + w² + (1 − w)²))` (1.4826 makes the median
//! absolute deviation a standard deviation for Gaussian noise). Points with the same x
//! as both neighbours (a phase-plane curve turning back) take `w = ½`. A record whose
//! estimate is zero (digitised on a perfect line) gets the floor `1e-6 · max |y|`, or 1
//! when all its values are zero, so that no weight is infinite.

use crate::data::Dataset;

/// How the residuals of the records are weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weights {
    /// Each record's residuals divided by its noise level ([`noise_level`]): records of
    /// different kinds (N, m/s) become comparable, and a noisy record weighs less.
    #[default]
    Noise,
    /// Every residual as it is (each point in its record's unit weighs alike).
    Equal,
}

impl Weights {
    /// The name used by `--weights`.
    pub fn name(self) -> &'static str {
        match self {
            Weights::Noise => "noise",
            Weights::Equal => "equal",
        }
    }

    /// The weighting of a name, if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "noise" => Some(Weights::Noise),
            "equal" => Some(Weights::Equal),
            _ => None,
        }
    }

    /// What each residual of a record with this noise level is divided by.
    pub fn scale(self, noise: f64) -> f64 {
        match self {
            Weights::Noise => noise,
            Weights::Equal => 1.0,
        }
    }
}

/// The noise level of a record's y values (see the module docs), in the record's unit.
pub fn noise_level(data: &Dataset) -> f64 {
    let p = &data.points;
    let mut scaled: Vec<f64> = p
        .windows(3)
        .map(|w| {
            let (a, b, c) = (w[0], w[1], w[2]);
            let span = c.0 - a.0;
            let wa = if span != 0.0 { ((c.0 - b.0) / span).clamp(0.0, 1.0) } else { 0.5 };
            let d = b.1 - (wa * a.1 + (1.0 - wa) * c.1);
            d.abs() / (1.0 + wa * wa + (1.0 - wa) * (1.0 - wa)).sqrt()
        })
        .collect();
    let sigma = if scaled.is_empty() {
        0.0
    } else {
        scaled.sort_by(f64::total_cmp);
        let n = scaled.len();
        let median = 0.5 * (scaled[(n - 1) / 2] + scaled[n / 2]);
        1.4826 * median
    };
    if sigma > 0.0 {
        return sigma;
    }
    let top = p.iter().fold(0.0_f64, |m, q| m.max(q.1.abs()));
    if top > 0.0 {
        1e-6 * top
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(points: Vec<(f64, f64)>) -> Dataset {
        Dataset { path: "c100.dat".into(), kind: crate::data::Kind::Concentric, label: Some(100), points }
    }

    #[test]
    fn gaussian_noise_on_a_smooth_curve_is_found() {
        // A smooth curve on an uneven grid plus seeded Gaussian noise of 0.02.
        let mut seed = 7_u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let mut pts = Vec::new();
        let mut x = 0.0;
        for _ in 0..2000 {
            x += 0.001 * (0.5 + uniform());
            let z = (-2.0 * uniform().ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos();
            pts.push((x, (3.0 * x).sin() + 0.02 * z));
        }
        let s = noise_level(&record(pts));
        assert!((s - 0.02).abs() < 0.002, "estimated {s}");
    }

    #[test]
    fn a_perfect_line_gets_the_floor_and_weights_scale_by_name() {
        assert_eq!(noise_level(&record(vec![(0.0, 0.0), (1.0, 2.0), (2.0, 4.0)])), 4e-6);
        assert_eq!(noise_level(&record(vec![(0.0, 0.0), (1.0, 0.0)])), 1.0);
        assert_eq!(Weights::from_name("noise"), Some(Weights::Noise));
        assert_eq!(Weights::from_name("loud"), None);
        assert_eq!((Weights::Noise.scale(0.5), Weights::Equal.scale(0.5)), (0.5, 1.0));
    }
}

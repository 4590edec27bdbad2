//! Uncertainty that respects autocorrelated residuals: the moving-block bootstrap of a
//! fit's residuals (`sedof fit --uncertainty block-bootstrap`).
//!
//! Digitised curves give residuals that are strongly correlated from point to point, so
//! the Wald covariance `s² (JᵀJ)⁻¹`, which assumes independent residuals, is optimistic.
//! The moving-block bootstrap keeps the correlation within blocks of neighbouring points:
//!
//! 1. At the optimum `θ̂` each record's weighted residuals `r̂` are centred (their mean
//!    removed), and the record's block length `ℓ` is chosen from their lag-1
//!    autocorrelation `ρ` (below).
//! 2. A replicate draws, per record, blocks of `ℓ` consecutive centred residuals starting
//!    at uniformly random points (overlapping blocks, `n − ℓ + 1` starts), joins them and
//!    cuts the series to the record's `n` points: `r*`. Blocks never cross from one record
//!    into another.
//! 3. The replicate's data are the fitted curve minus `r*`, so its residuals at `θ` are
//!    `r(θ) − r̂ + r*`; the fit is repeated from `θ̂` with these residuals (same bounds,
//!    gradient and tolerances). An isometric record whose pre-stimulus mean is removed as
//!    a baseline ([`crate::align`]) gets the baseline of its resampled data: all its
//!    residuals shift by minus the mean of `r*` over the pre-stimulus points (the fitted
//!    residuals average zero there), so the baseline's own noise is part of the spread.
//! 4. Over the replicates, each parameter's standard error is the standard deviation of
//!    its refitted values and its 95 % interval their 2.5 % and 97.5 % percentiles.
//!
//! **Block length.** For residuals that behave like a first-order autoregression with
//! lag-1 autocorrelation `ρ`, the variance of a mean of `n` of them is `(1 + ρ)/(1 − ρ)`
//! times that of independent ones (the integrated autocorrelation time `τ`). A block of
//! `ℓ = ⌈2τ⌉` points holds two such times, so that points correlated with each other
//! mostly land in one block; `ℓ = 1` (the ordinary residual bootstrap) when `ρ <= 0`, and
//! at most `n / 4` so that every record is cut into at least four blocks. The choice is
//! stated in the output, per record, with `ρ`.
//!
//! **Reproducible.** Replicate `b` draws from its own generator (SplitMix64 seeded by the
//! seed and `b`), and each result lands in its own slot: the same seed gives the same
//! numbers for any thread count. Replicates run in parallel (one simulation thread each).

/// How a fit states its parameters' uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Uncertainty {
    /// The linearised covariance `s² (JᵀJ)⁻¹` only (independent residuals).
    #[default]
    Wald,
    /// Also the moving-block bootstrap ([`crate::bootstrap`]).
    BlockBootstrap {
        /// Refits (at least [`MIN_REPLICATES`]).
        replicates: usize,
        /// Seed of the resampling.
        seed: u64,
    },
}

/// Fewest bootstrap replicates: below it the 2.5 % and 97.5 % percentiles are no more
/// than the extreme values.
pub const MIN_REPLICATES: usize = 20;

/// Replicates when none are asked for.
pub const DEFAULT_REPLICATES: usize = 200;

impl Uncertainty {
    /// The name `--uncertainty` takes.
    pub fn name(self) -> &'static str {
        match self {
            Uncertainty::Wald => "wald",
            Uncertainty::BlockBootstrap { .. } => "block-bootstrap",
        }
    }
}

/// The block length of a record chosen from its residuals.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockPlan {
    /// Record file name.
    pub file: String,
    /// Points of the record.
    pub points: usize,
    /// Lag-1 autocorrelation of its residuals at the optimum.
    pub lag1_autocorrelation: f64,
    /// Points per block.
    pub block_length: usize,
}

/// The bootstrap estimates of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct BootstrapParam {
    /// Standard deviation of the refitted values.
    pub std_error: f64,
    /// 2.5 % percentile of the refitted values.
    pub lower: f64,
    /// 97.5 % percentile.
    pub upper: f64,
    /// Mean of the refitted values.
    pub mean: f64,
}

/// The result of a moving-block bootstrap.
#[derive(Debug, Clone, PartialEq)]
pub struct Bootstrap {
    /// Replicates asked for.
    pub replicates: usize,
    /// Seed of the resampling.
    pub seed: u64,
    /// Replicates whose refit failed (left out of the estimates).
    pub failed: usize,
    /// Replicates whose refit stopped at the iteration limit (kept).
    pub not_converged: usize,
    /// The block length of each record.
    pub blocks: Vec<BlockPlan>,
    /// One entry per fitted parameter, in the fit's order.
    pub params: Vec<BootstrapParam>,
}

/// The lag-1 autocorrelation of `r` about its mean (0 for fewer than three points or
/// constant residuals).
pub fn lag1_autocorrelation(r: &[f64]) -> f64 {
    let n = r.len();
    if n < 3 {
        return 0.0;
    }
    let mean = r.iter().sum::<f64>() / n as f64;
    let c0: f64 = r.iter().map(|x| (x - mean).powi(2)).sum();
    if c0 <= 0.0 {
        return 0.0;
    }
    let c1: f64 = r.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
    c1 / c0
}

/// The block length for `n` residuals with lag-1 autocorrelation `rho` (module docs).
pub fn block_length(n: usize, rho: f64) -> usize {
    let cap = (n / 4).max(1);
    if rho.is_nan() || rho <= 0.0 {
        return 1;
    }
    let tau = (1.0 + rho) / (1.0 - rho).max(1e-12);
    ((2.0 * tau).ceil() as usize).clamp(1, cap)
}

/// SplitMix64 (Steele, Lea & Flood 2014): a small generator whose consecutive seeds give
/// independent-looking streams, so replicate `b` can start from `seed + b`.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The stream of replicate `replicate` under `seed`.
    pub fn new(seed: u64, replicate: u64) -> Self {
        let mut g = SplitMix64(seed ^ 0x5851_f42d_4c95_7f2d);
        g.0 = g.0.wrapping_add(replicate.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        g.next_u64();
        g
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform integer in `0..n` (`n >= 1`), by Lemire's multiply-shift (the bias is
    /// below 2⁻⁵⁰ for the record sizes here).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }
}

/// One record's resampled residuals: blocks of `l` consecutive centred residuals of `r`
/// from random starts, joined and cut to `r.len()` points.
pub fn resample(r: &[f64], l: usize, rng: &mut SplitMix64) -> Vec<f64> {
    let n = r.len();
    if n == 0 {
        return Vec::new();
    }
    let mean = r.iter().sum::<f64>() / n as f64;
    let l = l.clamp(1, n);
    let mut out = Vec::with_capacity(n + l);
    while out.len() < n {
        let start = rng.below(n - l + 1);
        out.extend(r[start..start + l].iter().map(|x| x - mean));
    }
    out.truncate(n);
    out
}

/// The estimates over the replicates' parameter vectors (`values[b][j]`), `n` parameters.
pub fn summarise(values: &[Vec<f64>], n: usize) -> Vec<BootstrapParam> {
    (0..n)
        .map(|j| {
            let mut x: Vec<f64> = values.iter().map(|v| v[j]).collect();
            x.sort_by(f64::total_cmp);
            let b = x.len();
            let mean = x.iter().sum::<f64>() / b.max(1) as f64;
            let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (b.saturating_sub(1)).max(1) as f64;
            BootstrapParam { std_error: var.sqrt(), lower: quantile(&x, 0.025), upper: quantile(&x, 0.975), mean }
        })
        .collect()
}

/// The `p`-quantile of sorted values, interpolated linearly between order statistics
/// (position `p · (b − 1)`; NaN when empty).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = p * (sorted.len() - 1) as f64;
    let (i, w) = (h.floor() as usize, h - h.floor());
    match sorted.get(i + 1) {
        Some(next) => sorted[i] + w * (next - sorted[i]),
        None => sorted[i],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn autocorrelation_and_block_length() {
        assert_eq!(lag1_autocorrelation(&[1.0, 1.0, 1.0]), 0.0);
        // Alternating signs: strongly negative, so single points are resampled.
        let alt: Vec<f64> = (0..100).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
        assert!(lag1_autocorrelation(&alt) < -0.95);
        assert_eq!(block_length(100, lag1_autocorrelation(&alt)), 1);
        // A slow ramp is nearly perfectly correlated: the block length hits n / 4.
        let ramp: Vec<f64> = (0..100).map(|i| i as f64).collect();
        assert!(lag1_autocorrelation(&ramp) > 0.9);
        assert_eq!(block_length(100, lag1_autocorrelation(&ramp)), 25);
        // rho = 0.5: tau = 3, blocks of 6.
        assert_eq!(block_length(1000, 0.5), 6);
        assert_eq!(block_length(3, 0.5), 1);
        assert_eq!(block_length(100, f64::NAN), 1);
    }

    #[test]
    fn resampled_blocks_are_runs_of_the_centred_residuals() {
        let r: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let mut g = SplitMix64::new(7, 3);
        let s = resample(&r, 5, &mut g);
        assert_eq!(s.len(), 20);
        // Centred: the mean 9.5 is removed; within each block the values rise by 1.
        for block in s.chunks(5) {
            assert!(block.windows(2).all(|w| (w[1] - w[0] - 1.0).abs() < 1e-12), "{block:?}");
            assert!(block[0] >= -9.5 && block[4] <= 9.5);
        }
        // The same seed and replicate give the same draw; another replicate another.
        assert_eq!(resample(&r, 5, &mut SplitMix64::new(7, 3)), s);
        assert_ne!(resample(&r, 5, &mut SplitMix64::new(7, 4)), s);
    }

    #[test]
    fn the_generator_is_uniform_enough() {
        let mut g = SplitMix64::new(1, 0);
        let mut counts = [0usize; 10];
        for _ in 0..100_000 {
            counts[g.below(10)] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn percentiles_and_spread() {
        let v: Vec<Vec<f64>> = (0..=100).map(|i| vec![i as f64, 2.0]).collect();
        let s = summarise(&v, 2);
        assert!((s[0].lower - 2.5).abs() < 1e-12 && (s[0].upper - 97.5).abs() < 1e-12);
        assert!((s[0].mean - 50.0).abs() < 1e-12);
        assert_eq!(s[1].std_error, 0.0);
        assert!((quantile(&[1.0, 3.0], 0.5) - 2.0).abs() < 1e-15);
    }
}

//! The correlation of fitted parameters from their covariance, and the pairs so strongly
//! correlated that the records cannot tell them apart.
//!
//! `corr_ij = cov_ij / sqrt(cov_ii cov_jj)`; it is undefined (`None`) for a parameter
//! without a variance (on a bound, or a zero diagonal). A pair with `|corr| > 0.95` is
//! flagged ([`STRONG`]): along one combination of the two the misfit barely changes, so
//! their standard errors alone overstate what the data pin down.

/// The `|correlation|` above which a pair is flagged.
pub const STRONG: f64 = 0.95;

/// The correlation matrix of a covariance matrix (rows in the same order).
pub fn correlation(cov: &[Vec<f64>]) -> Vec<Vec<Option<f64>>> {
    let sd: Vec<Option<f64>> =
        (0..cov.len()).map(|i| cov[i].get(i).copied().filter(|v| *v > 0.0 && v.is_finite()).map(f64::sqrt)).collect();
    cov.iter()
        .enumerate()
        .map(|(i, row)| {
            row.iter()
                .enumerate()
                .map(|(j, c)| match (sd[i], sd.get(j).copied().flatten()) {
                    // A parameter's correlation with itself is exactly 1; `c / (a a)` with
                    // `a = sqrt(c)` can round to 1 - 1 ulp.
                    (Some(_), Some(_)) if i == j => Some(1.0),
                    (Some(a), Some(b)) => Some((c / (a * b)).clamp(-1.0, 1.0)),
                    _ => None,
                })
                .collect()
        })
        .collect()
}

/// The pairs `(i, j, corr)` with `i < j` and `|corr| > STRONG`.
pub fn strong_pairs(corr: &[Vec<Option<f64>>]) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for (i, row) in corr.iter().enumerate() {
        for (j, c) in row.iter().enumerate().skip(i + 1) {
            if let Some(c) = c.filter(|c| c.abs() > STRONG) {
                out.push((i, j, c));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_of_a_covariance_and_its_strong_pairs() {
        // sd 2 and 3, covariance 5.88: correlation 0.98; the third has no variance.
        let cov = vec![vec![4.0, 5.88, 0.0], vec![5.88, 9.0, 0.0], vec![0.0, 0.0, 0.0]];
        let c = correlation(&cov);
        assert_eq!(c[0][0], Some(1.0));
        assert!((c[0][1].unwrap() - 0.98).abs() < 1e-12);
        assert_eq!(c[2][0], None);
        assert_eq!(c[1][2], None);
        let pairs = strong_pairs(&c);
        assert_eq!(pairs.len(), 1);
        assert_eq!((pairs[0].0, pairs[0].1), (0, 1));
        let weak = correlation(&[vec![4.0, 3.0], vec![3.0, 9.0]]);
        assert!(strong_pairs(&weak).is_empty(), "correlation 0.5 is not flagged");
    }
}

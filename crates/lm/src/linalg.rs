//! The two linear-algebra steps of an iteration, on nalgebra's Cholesky factorisation:
//! the damped normal equations of a step and the inverse behind the covariance. Both work
//! on the sub-matrix of the free parameters; matrices arrive row-major (`n × n`).

use nalgebra::{Cholesky, DMatrix, DVector};

/// The `k × k` sub-matrix of the row-major `n × n` matrix `a` at indices `idx`.
fn sub_matrix(a: &[f64], n: usize, idx: &[usize]) -> DMatrix<f64> {
    let k = idx.len();
    DMatrix::from_fn(k, k, |u, v| a[idx[u] * n + idx[v]])
}

/// Solves `(JᵀJ + λ diag(JᵀJ)) δ = -g` over the free parameters (the others get
/// `δ = 0`). `None` when the damped matrix is not positive definite or the step is not
/// finite; the caller then raises `λ`.
pub(crate) fn damped_step(jtj: &[f64], g: &[f64], free: &[bool], lambda: f64) -> Option<Vec<f64>> {
    let n = g.len();
    let idx: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
    let mut delta = vec![0.0; n];
    if idx.is_empty() {
        return Some(delta);
    }
    let scale = idx.iter().map(|&i| jtj[i * n + i]).fold(0.0, f64::max);
    let mut a = sub_matrix(jtj, n, &idx);
    for (u, &i) in idx.iter().enumerate() {
        // A floor keeps the scaling usable for a parameter the residuals barely see (and
        // makes a rank-deficient JᵀJ positive definite once damped).
        a[(u, u)] += lambda * jtj[i * n + i].max(1e-12 * scale).max(f64::MIN_POSITIVE);
    }
    let b = DVector::from_iterator(idx.len(), idx.iter().map(|&i| -g[i]));
    let x = Cholesky::new(a)?.solve(&b);
    for (u, &i) in idx.iter().enumerate() {
        delta[i] = x[u];
    }
    delta.iter().all(|d| d.is_finite()).then_some(delta)
}

/// Inverse of the symmetric positive definite sub-matrix of `a` at `idx` (row-major
/// `k × k`), or `None` when it is singular. The matrix is equilibrated first
/// (`D A D`, `D = diag(A)^-½`) so that parameters of very different units do not spoil
/// the factorisation.
pub(crate) fn invert_spd(a: &[f64], n: usize, idx: &[usize]) -> Option<Vec<f64>> {
    let m = sub_matrix(a, n, idx);
    let k = idx.len();
    if m.diagonal().iter().any(|x| x.is_nan() || *x <= 0.0) {
        return None;
    }
    let s: Vec<f64> = m.diagonal().iter().map(|x| 1.0 / x.sqrt()).collect();
    let scaled = DMatrix::from_fn(k, k, |u, v| m[(u, v)] * s[u] * s[v]);
    let inv = Cholesky::new(scaled)?.inverse();
    if inv.iter().any(|x| !x.is_finite()) {
        return None;
    }
    Some((0..k * k).map(|uv| inv[(uv / k, uv % k)] * s[uv / k] * s[uv % k]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inverse_of_a_known_matrix() {
        // [[4, 2], [2, 3]]⁻¹ = [[3, -2], [-2, 4]] / 8.
        let inv = invert_spd(&[4.0, 2.0, 2.0, 3.0], 2, &[0, 1]).unwrap();
        let want = [0.375, -0.25, -0.25, 0.5];
        assert!(inv.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-15), "{inv:?}");
    }

    #[test]
    fn a_sub_matrix_is_inverted_on_its_own_indices() {
        // Only rows/columns 0 and 2 of a 3 × 3 matrix: diag(2, 5) -> diag(0.5, 0.2).
        let a = [2.0, 9.0, 0.0, 9.0, 1.0, 9.0, 0.0, 9.0, 5.0];
        let inv = invert_spd(&a, 3, &[0, 2]).unwrap();
        let want = [0.5, 0.0, 0.0, 0.2];
        assert!(inv.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-15), "{inv:?}");
    }

    #[test]
    fn a_singular_matrix_has_no_inverse() {
        assert_eq!(invert_spd(&[1.0, 1.0, 1.0, 1.0], 2, &[0, 1]), None);
        assert_eq!(invert_spd(&[0.0, 0.0, 0.0, 1.0], 2, &[0, 1]), None);
    }

    #[test]
    fn damping_makes_a_singular_system_solvable_and_held_parameters_stay() {
        // JᵀJ of two identical columns is singular; λ·diag makes it definite.
        let jtj = [1.0, 1.0, 1.0, 1.0];
        let d = damped_step(&jtj, &[1.0, 1.0], &[true, true], 1e-3).unwrap();
        // Symmetric system: equal steps, and (2 + λ) δ = -1.
        assert!((d[0] - d[1]).abs() < 1e-12 && (d[0] + 1.0 / 2.001).abs() < 1e-9, "{d:?}");
        let d = damped_step(&jtj, &[1.0, 1.0], &[false, true], 1e-3).unwrap();
        assert_eq!(d[0], 0.0);
        assert!((d[1] + 1.0 / 1.001).abs() < 1e-12, "{d:?}");
    }
}

//! The continuous algebraic Riccati equation `A^T X + X A - X G X + Q = 0` (stabilising
//! solution), for badly conditioned pairs, and the steady-state Kalman filter it gives.
//!
//! The solution is found by the matrix sign function of the Hamiltonian
//! `H = [[A, -G], [-Q, -A^T]]` (Newton's iteration with determinant scaling; its stable
//! invariant subspace gives `X` by least squares), then refined by Newton-Kleinman steps
//! (each a Lyapunov equation, solved exactly in Kronecker form) until the residual stops
//! falling. The result carries its relative residual
//! `|A^T X + X A - X G X + Q| / (|A^T X| + |X A| + |X G X| + |Q|)` (Frobenius norms), so a
//! caller can refuse a poor solution.

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix, DVector};

use crate::error::Error;

/// A solution of the Riccati equation and how well it satisfies it.
#[derive(Clone, Debug, PartialEq)]
pub struct CareSolution {
    /// The stabilising solution (symmetric).
    pub x: DMatrix<f64>,
    /// Relative residual (see the module documentation).
    pub residual: f64,
}

fn numerical(reason: &'static str) -> Error {
    Error::Numerical {
        method: "Riccati equation",
        reason,
    }
}

/// Relative residual of `X` in `A^T X + X A - X G X + Q = 0`.
pub fn care_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    let atx = a.transpose() * x;
    let xa = x * a;
    let xgx = x * g * x;
    let r = &atx + &xa - &xgx + q;
    r.norm() / (atx.norm() + xa.norm() + xgx.norm() + q.norm())
}

/// Solves `A^T X + X A - X G X + Q = 0` for the stabilising `X` (`A - G X` stable), with `G`
/// and `Q` symmetric positive semi-definite; `A` square, all `n x n`.
///
/// ```
/// use itpms_core::estimation::solve_care;
/// use nalgebra::DMatrix;
/// // Scalar: 2 a x - g x^2 + q = 0 with a = 1, g = 1, q = 1: x = 1 + sqrt(2).
/// let one = DMatrix::from_element(1, 1, 1.0);
/// let s = solve_care(&one, &one, &one)?;
/// assert!((s.x[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-12 && s.residual < 1e-14);
/// # Ok::<(), itpms_core::Error>(())
/// ```
pub fn solve_care(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<CareSolution, Error> {
    let n = a.nrows();
    if n == 0 || a.ncols() != n || g.shape() != (n, n) || q.shape() != (n, n) {
        return Err(Error::InvalidParameter {
            name: "riccati_matrices",
            value: n as f64,
            reason: "A, G and Q must be square and of one size",
        });
    }
    if a.iter()
        .chain(g.iter())
        .chain(q.iter())
        .any(|v| !v.is_finite())
    {
        return Err(Error::InvalidParameter {
            name: "riccati_matrices",
            value: f64::NAN,
            reason: "every entry must be finite",
        });
    }
    // Hamiltonian and its sign.
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut z = h;
    for _ in 0..100 {
        let inv = z.clone().try_inverse().ok_or(numerical(
            "the Hamiltonian has an eigenvalue on the imaginary axis",
        ))?;
        let det = z.clone().lu().determinant().abs();
        let c = if det.is_finite() && det > 0.0 {
            libm::pow(det, -1.0 / (2 * n) as f64)
        } else {
            1.0
        };
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if !change.is_finite() {
            return Err(numerical("the sign iteration diverged"));
        }
        if change < 1e-13 {
            break;
        }
    }
    // [W12; W22 + I] X = -[W11 + I; W21] for W = sign(H).
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let normal = lhs.transpose() * &lhs;
    let mut x = normal
        .lu()
        .solve(&(lhs.transpose() * rhs))
        .ok_or(numerical("no stable invariant subspace"))?;
    x = (&x + x.transpose()) * 0.5;
    // Newton-Kleinman refinement: (A - G X)^T X' + X' (A - G X) = -(Q + X G X).
    let mut residual = care_residual(a, g, q, &x);
    for _ in 0..6 {
        let closed = a - g * &x;
        let rhs = -(q + &x * g * &x);
        let Some(next) = solve_lyapunov(&closed, &rhs) else {
            break;
        };
        let next = (&next + next.transpose()) * 0.5;
        let r = care_residual(a, g, q, &next);
        // Stop once the residual no longer falls (NaN included).
        if r.partial_cmp(&residual) != Some(core::cmp::Ordering::Less) {
            break;
        }
        x = next;
        residual = r;
    }
    if !residual.is_finite() {
        return Err(numerical("the solution is not finite"));
    }
    Ok(CareSolution { x, residual })
}

/// Solves `F^T X + X F = R` in Kronecker form `(I (x) F^T + F^T (x) I) vec X = vec R`.
fn solve_lyapunov(f: &DMatrix<f64>, r: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = f.nrows();
    let ft = f.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    let k = eye.kronecker(&ft) + ft.kronecker(&eye);
    let v = DVector::from_column_slice(r.as_slice());
    let sol = k.lu().solve(&v)?;
    Some(DMatrix::from_column_slice(n, n, sol.as_slice()))
}

/// The steady-state continuous Kalman filter of `x' = A x + Gamma w`, `y = C x + v` with
/// `w ~ N(0, Rw)` (scalar) and `v ~ N(0, Rv)` (scalar): the error covariance `P` of
/// `A P + P A^T - P C^T C P / Rv + Gamma Rw Gamma^T = 0`, the gain `K = P C^T / Rv`, the
/// poles of `A - K C`, and the Riccati residual.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyKalman {
    /// Error covariance.
    pub p: DMatrix<f64>,
    /// Gain (one column).
    pub k: DVector<f64>,
    /// Poles of the estimation error, `A - K C`.
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// Relative residual of the Riccati equation.
    pub residual: f64,
}

/// Computes the [`SteadyKalman`] filter of `(A, Gamma, C, Rw, Rv)`.
pub fn steady_kalman(
    a: &DMatrix<f64>,
    gamma: &DVector<f64>,
    c: &DMatrix<f64>,
    rw: f64,
    rv: f64,
) -> Result<SteadyKalman, Error> {
    Error::check_range("kalman_rw", rw, 0.0, f64::MAX)?;
    Error::check_positive("kalman_rv", rv)?;
    let n = a.nrows();
    if gamma.len() != n || c.shape() != (1, n) {
        return Err(Error::InvalidParameter {
            name: "kalman_matrices",
            value: n as f64,
            reason: "Gamma must be n x 1 and C 1 x n",
        });
    }
    // The dual equation: A^T -> A, G = C^T C / Rv, Q = Gamma Rw Gamma^T.
    let g = c.transpose() * c / rv;
    let q = gamma * gamma.transpose() * rw;
    let sol = solve_care(&a.transpose(), &g, &q)?;
    let k = (&sol.x * c.transpose()).column(0) / rv;
    let closed = a - &k * c;
    let poles = closed
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect::<Vec<_>>();
    Ok(SteadyKalman {
        p: sol.x,
        k: k.into_owned(),
        closed_loop_poles: poles,
        residual: sol.residual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stable 2x2 case with a closed form: A = diag(-1, -2), G = I, Q = I:
    /// x_i = a_i + sqrt(a_i^2 + 1).
    #[test]
    fn diagonal_case_matches_the_closed_form() {
        let a = DMatrix::from_diagonal(&DVector::from_vec(alloc::vec![-1.0, -2.0]));
        let eye = DMatrix::identity(2, 2);
        let s = solve_care(&a, &eye, &eye).unwrap();
        for (i, ai) in [-1.0f64, -2.0].iter().enumerate() {
            let want = ai + libm::sqrt(ai * ai + 1.0);
            assert!((s.x[(i, i)] - want).abs() < 1e-12, "{}", s.x);
        }
        assert!(s.x[(0, 1)].abs() < 1e-12 && s.residual < 1e-14);
    }

    #[test]
    fn bad_shapes_and_values_are_refused() {
        let a = DMatrix::<f64>::zeros(2, 3);
        let q = DMatrix::<f64>::identity(2, 2);
        assert!(solve_care(&a, &q, &q).is_err());
        let mut b = DMatrix::<f64>::identity(2, 2);
        b[(0, 0)] = f64::NAN;
        assert!(solve_care(&b, &q, &q).is_err());
    }
}

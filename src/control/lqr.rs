//! Linear quadratic regulator: the stabilising solution of the continuous algebraic Riccati
//! equation AᵀP + PA − PBR⁻¹BᵀP + Q = 0 and K = R⁻¹BᵀP (§7.1.3, Ogata 2010).
//!
//! P comes from the matrix sign function of the Hamiltonian [[A, −BR⁻¹Bᵀ], [−Q, −Aᵀ]] (Roberts
//! 1980, Byers 1987, with determinant scaling), then two Newton-Kleinman refinements, each solving
//! a Lyapunov equation exactly through its Kronecker form. The feedback is u = u_e − K(x − x_e).

use nalgebra::DMatrix;

use crate::error::ModelError;

fn check_square(name: &str, m: &DMatrix<f64>, n: usize) -> Result<(), ModelError> {
    if m.nrows() != n || m.ncols() != n {
        return Err(ModelError::Input(format!(
            "{name} has shape ({}, {}), expected ({n}, {n})",
            m.nrows(),
            m.ncols()
        )));
    }
    Ok(())
}

fn check_finite(name: &str, m: &DMatrix<f64>) -> Result<(), ModelError> {
    if let Some(v) = m.iter().find(|v| !v.is_finite()) {
        return Err(ModelError::Input(format!(
            "{name} holds a non-finite value ({v})"
        )));
    }
    Ok(())
}

/// Solve the Lyapunov equation Fᵀ X + X F = −W through (I⊗Fᵀ + Fᵀ⊗I) vec X = −vec W.
fn lyapunov(f: &DMatrix<f64>, w: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = f.nrows();
    let ft = f.transpose();
    let mut big = DMatrix::<f64>::zeros(n * n, n * n);
    // vec(Fᵀ X) = (I ⊗ Fᵀ) vec X ; vec(X F) = (Fᵀ ⊗ I) vec X (column-major vec).
    for j in 0..n {
        for i in 0..n {
            let row = j * n + i;
            for k in 0..n {
                big[(row, j * n + k)] += ft[(i, k)];
                big[(row, k * n + i)] += f[(k, j)];
            }
        }
    }
    let rhs = DMatrix::from_iterator(n * n, 1, w.iter().map(|v| -v));
    let x = big.lu().solve(&rhs)?;
    let x = DMatrix::from_iterator(n, n, x.iter().copied());
    Some((&x + x.transpose()) * 0.5)
}

/// Shapes, finiteness, Q symmetric positive semi-definite and R symmetric positive definite; R⁻¹.
fn check_inputs(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ModelError> {
    let n = a.nrows();
    let m = b.ncols();
    check_square("A", a, n)?;
    if b.nrows() != n {
        return Err(ModelError::Input(format!(
            "B has shape ({}, {}), expected ({n}, m)",
            b.nrows(),
            b.ncols()
        )));
    }
    check_square("Q", q, n)?;
    check_square("R", r, m)?;
    for (name, mat) in [("A", a), ("B", b), ("Q", q), ("R", r)] {
        check_finite(name, mat)?;
    }
    if (q - q.transpose()).amax() > 1e-12 * q.amax().max(1.0) {
        return Err(ModelError::Input("Q must be symmetric".into()));
    }
    if q.symmetric_eigenvalues().min() < -1e-12 * q.amax().max(1.0) {
        return Err(ModelError::Input("Q must be positive semi-definite".into()));
    }
    if (r - r.transpose()).amax() > 1e-12 * r.amax().max(1.0) {
        return Err(ModelError::Input("R must be symmetric".into()));
    }
    let r_chol = r
        .clone()
        .cholesky()
        .ok_or_else(|| ModelError::Input("R must be symmetric positive definite".into()))?;
    Ok(r_chol.inverse())
}

fn no_solution() -> ModelError {
    ModelError::NoSolution(
        "the Riccati equation has no stabilising solution: (A, B) is not stabilisable or \
         (A, Q) has unobservable modes on the imaginary axis"
            .into(),
    )
}

/// The Hamiltonian [[A, −S], [−Q, −Aᵀ]] with S = BR⁻¹Bᵀ.
fn hamiltonian(a: &DMatrix<f64>, s: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-s));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

/// sign(H) by the Newton iteration Z ← (cZ + Z⁻¹/c)/2 with determinant scaling
/// c = |det Z|^(−1/2n) (Byers 1987), or `None` where Z becomes singular (an eigenvalue of H on
/// the imaginary axis).
fn matrix_sign(h: DMatrix<f64>) -> Option<DMatrix<f64>> {
    let two_n = h.nrows() as f64;
    let mut z = h;
    for _ in 0..100 {
        let lu = z.clone().lu();
        let det = lu.determinant().abs();
        let zi = lu.try_inverse()?;
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / two_n)
        } else {
            1.0
        };
        let next = (&z * c + zi / c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < 1e-13 {
            break;
        }
    }
    Some(z)
}

/// P from W = sign(H): the least-squares solution of [W12; W22 + I] P = −[W11 + I; W21]
/// (Roberts 1980), symmetrised.
fn stable_subspace_solution(w: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = w.nrows() / 2;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    let p = lhs.svd(true, true).solve(&rhs, 1e-14).ok()?;
    Some((&p + p.transpose()) * 0.5)
}

/// Up to three Newton-Kleinman steps from P: (A − SP)ᵀ X + X (A − SP) = −(Q + P S P), P ← X,
/// stopping early where a Lyapunov solve fails.
fn newton_kleinman(
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    q: &DMatrix<f64>,
    mut p: DMatrix<f64>,
) -> DMatrix<f64> {
    for _ in 0..3 {
        let f = a - s * &p;
        let w = q + &p * s * &p;
        match lyapunov(&f, &w) {
            Some(x) if x.iter().all(|v| v.is_finite()) => p = x,
            _ => break,
        }
    }
    p
}

/// The stabilising solution P of the CARE, or an error naming what is wrong.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ModelError> {
    let r_inv = check_inputs(a, b, q, r)?;
    let s = b * &r_inv * b.transpose();
    let w = matrix_sign(hamiltonian(a, &s, q)).ok_or_else(no_solution)?;
    let p = stable_subspace_solution(&w).ok_or_else(no_solution)?;
    let p = newton_kleinman(a, &s, q, p);
    let closed = a - &s * &p;
    if closed.complex_eigenvalues().iter().any(|e| e.re >= 0.0) || !p.iter().all(|v| v.is_finite())
    {
        return Err(no_solution());
    }
    Ok(p)
}

/// LQR gain K = R⁻¹BᵀP for u = u_e − K(x − x_e).
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ModelError> {
    let p = care(a, b, q, r)?;
    let r_inv = r.clone().cholesky().expect("checked in care").inverse();
    Ok(r_inv * b.transpose() * p)
}

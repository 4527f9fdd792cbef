//! Restarted GMRES with right preconditioning, for the Newton systems whose
//! factorization is reused from an earlier iteration (see [`super::lagged`]).
//!
//! Solves A x = b for x with A x computed by `apply` and the preconditioner
//! M^-1 by `precondition` (both in place on the given vector): GMRES on
//! A M^-1 y = b, x = M^-1 y, so the residual it minimises is the true one.
//! The preconditioned basis vectors z_k = M^-1 v_k are kept (the flexible
//! form), so x = Z y needs no further preconditioner application: one per
//! iteration, against one more per restart cycle for x = M^-1 V y (with a
//! fresh factorization GMRES takes one iteration, so that halves the
//! triangular solves of such a call).

/// Outcome of a GMRES solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GmresOutcome {
    pub iterations: usize,
    /// ||b - A x|| / ||b|| at exit (GMRES's own estimate).
    pub relative_residual: f64,
    pub converged: bool,
}

/// Dot product in four lanes (the compiler does not reorder a float sum,
/// so one accumulator would serialize on the add's latency).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// GMRES(restart) from x = 0; `x` receives the solution.
// long-function: the textbook restarted GMRES with Givens rotations (Saad, Alg. 6.9), one loop.
pub fn gmres(
    b: &[f64],
    x: &mut [f64],
    restart: usize,
    max_iterations: usize,
    tolerance: f64,
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&mut [f64]),
) -> GmresOutcome {
    let n = b.len();
    let b_norm = dot(b, b).sqrt();
    x.fill(0.0);
    if b_norm == 0.0 {
        return GmresOutcome {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    let m = restart.max(1);
    // Basis vectors v_k and z_k = M^-1 v_k, allocated as the iteration
    // reaches them (most solves take a few iterations of the `restart`).
    let mut v: Vec<Vec<f64>> = vec![vec![0.0; n]];
    let mut z: Vec<Vec<f64>> = Vec::new();
    let mut w = vec![0.0; n];
    let mut h = vec![vec![0.0; m]; m + 1];
    let (mut cs, mut sn, mut g) = (vec![0.0; m], vec![0.0; m], vec![0.0; m + 1]);
    let mut total = 0;
    let mut r = b.to_vec();
    loop {
        // r = b - A x
        if total > 0 {
            apply(x, &mut w);
            for i in 0..n {
                r[i] = b[i] - w[i];
            }
        }
        let beta = dot(&r, &r).sqrt();
        let rel = beta / b_norm;
        if rel <= tolerance || total >= max_iterations {
            return GmresOutcome {
                iterations: total,
                relative_residual: rel,
                converged: rel <= tolerance,
            };
        }
        for i in 0..n {
            v[0][i] = r[i] / beta;
        }
        g.fill(0.0);
        g[0] = beta;
        let mut k_done = 0;
        for k in 0..m {
            if z.len() == k {
                z.push(vec![0.0; n]);
                v.push(vec![0.0; n]);
            }
            z[k].copy_from_slice(&v[k]);
            precondition(&mut z[k]);
            apply(&z[k], &mut w);
            // Modified Gram-Schmidt.
            for j in 0..=k {
                let hjk = dot(&w, &v[j]);
                h[j][k] = hjk;
                w.iter_mut().zip(&v[j]).for_each(|(wi, vi)| *wi -= hjk * vi);
            }
            h[k + 1][k] = dot(&w, &w).sqrt();
            if h[k + 1][k] > 0.0 {
                let inv = 1.0 / h[k + 1][k];
                v[k + 1]
                    .iter_mut()
                    .zip(&w)
                    .for_each(|(vi, wi)| *vi = wi * inv);
            }
            for j in 0..k {
                let t = cs[j] * h[j][k] + sn[j] * h[j + 1][k];
                h[j + 1][k] = -sn[j] * h[j][k] + cs[j] * h[j + 1][k];
                h[j][k] = t;
            }
            let d = (h[k][k] * h[k][k] + h[k + 1][k] * h[k + 1][k]).sqrt();
            (cs[k], sn[k]) = if d > 0.0 {
                (h[k][k] / d, h[k + 1][k] / d)
            } else {
                (1.0, 0.0)
            };
            h[k][k] = d;
            h[k + 1][k] = 0.0;
            g[k + 1] = -sn[k] * g[k];
            g[k] *= cs[k];
            total += 1;
            k_done = k + 1;
            if g[k + 1].abs() / b_norm <= tolerance || total >= max_iterations {
                break;
            }
        }
        // y = H^-1 g (upper triangular), x += Z y = M^-1 V y
        let mut y = vec![0.0; k_done];
        for i in (0..k_done).rev() {
            let s: f64 = (i + 1..k_done).map(|j| h[i][j] * y[j]).sum();
            y[i] = (g[i] - s) / h[i][i];
        }
        for (yj, zj) in y.iter().zip(&z) {
            x.iter_mut().zip(zj).for_each(|(xi, zi)| *xi += yj * zi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::max_abs_diff;

    #[test]
    fn gmres_solves_an_unsymmetric_system_with_and_without_a_preconditioner() {
        // Tridiagonal, unsymmetric, diagonally dominant.
        let n = 100;
        let apply = |x: &[f64], y: &mut [f64]| {
            for i in 0..n {
                y[i] = 3.0 * x[i];
                if i > 0 {
                    y[i] -= 1.3 * x[i - 1];
                }
                if i + 1 < n {
                    y[i] -= 0.7 * x[i + 1];
                }
            }
        };
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
        let mut b = vec![0.0; n];
        apply(&x_true, &mut b);
        let mut x = vec![0.0; n];
        let o = gmres(&b, &mut x, 20, 500, 1e-12, apply, |_| {});
        assert!(o.converged, "{o:?}");
        let err = max_abs_diff(&x, &x_true);
        // Relative residual 1e-12 on a condition number ~ 10: error < 1e-10.
        assert!(err < 1e-10, "{err:e}");
        // Diagonal (Jacobi) preconditioning converges in fewer iterations.
        let o2 = gmres(&b, &mut x, 20, 500, 1e-12, apply, |z| {
            z.iter_mut().for_each(|v| *v /= 3.0)
        });
        assert!(o2.converged && o2.iterations <= o.iterations);
    }

    #[test]
    fn one_preconditioner_application_per_iteration_also_over_restarts() {
        let n = 60;
        let apply = |x: &[f64], y: &mut [f64]| {
            for i in 0..n {
                y[i] = (2.0 + (i % 7) as f64) * x[i] - if i > 0 { x[i - 1] } else { 0.0 };
            }
        };
        let b: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).sin() + 1.0).collect();
        let mut x = vec![0.0; n];
        let mut applications = 0;
        // Restart 4: several cycles; the preconditioner only scales.
        let o = gmres(&b, &mut x, 4, 400, 1e-10, apply, |z| {
            applications += 1;
            z.iter_mut().for_each(|v| *v *= 0.5)
        });
        assert!(o.converged && o.iterations > 4, "{o:?}");
        assert_eq!(applications, o.iterations);
        let mut ax = vec![0.0; n];
        apply(&x, &mut ax);
        let res = ax
            .iter()
            .zip(&b)
            .map(|(a, c)| (a - c).powi(2))
            .sum::<f64>()
            .sqrt();
        let b_norm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(res <= 1.01e-10 * b_norm, "residual {res:e}");
    }
}

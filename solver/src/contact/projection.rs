//! Closest-point projection of a point onto a bilinear facet.
//!
//! Find (xi, eta) that make x_s - x_m(xi, eta) orthogonal to both tangents:
//!
//!   R_alpha(xi) = (x_s - x_m(xi)) . a_alpha = 0,   alpha = 1, 2,
//!
//! the stationarity condition of f = |x_s - x_m(xi)|^2 / 2. Newton uses the
//! Hessian of f, H_ab = a_a . a_b - (x_s - x_m) . a_ab, where for a bilinear
//! facet a_11 = a_22 = 0 and a_12 is the constant twist; a Gauss-Newton
//! Hessian (a_a . a_b) replaces it where H is not positive definite. The
//! signed normal gap is g_N = (x_s - x_m) . n_m (mm), negative = penetration.
//!
//! Exact derivatives of (xi, eta). Once the f64 iteration has converged,
//! R(xi*(q), q) = 0 for all nodal coordinates q, so by the implicit-function
//! theorem dxi*/dq = H^{-1} dR/dq (partial). One Newton step performed in
//! dual numbers from the converged f64 value (whose gradient is zero) gives
//! exactly xi* + H^{-1} R with gradient H^{-1} dR/dq, i.e. the exact
//! derivative; the value changes by O(|R|^2). [`refine_dual`] takes two such
//! steps (the second one also corrects the gradient for the tiny residual
//! left by the first).
//!
//! The iteration is unconstrained: (xi, eta) may leave [-1, 1]^2, and the
//! caller accepts a point within a small tolerance outside (`outside`), so
//! that points on facet edges are not lost and the map stays smooth.

use super::dual::{dot, sub, Real, V3};
use super::surface::{facet_normal, facet_point, facet_tangents, facet_twist};

/// Result of projecting a point onto one facet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacetProjection {
    /// Natural coordinates of the closest point (may lie slightly outside).
    pub xi: [f64; 2],
    /// Closest point x_m(xi) (mm).
    pub point: [f64; 3],
    /// Outward unit normal of the facet at `xi`.
    pub normal: [f64; 3],
    /// Signed normal gap g_N = (x_s - x_m) . n_m (mm), negative = penetration.
    pub gap: f64,
    /// How far `xi` lies outside [-1, 1]^2: max(|xi| - 1, |eta| - 1, 0).
    pub outside: f64,
    /// Newton met its tolerance.
    pub converged: bool,
}

/// Largest |xi| the iteration may reach (three facet widths of extrapolation).
const XI_LIMIT: f64 = 3.0;

/// One Newton step for R(xi) = 0, any [`Real`]; full Hessian only.
pub fn newton_step<T: Real>(xm: &[V3<T>; 4], p: V3<T>, xi: [T; 2]) -> [T; 2] {
    let (r, h) = residual_and_hessian(xm, p, xi);
    let det = h[0] * h[2] - h[1] * h[1];
    let d0 = (h[2] * r[0] - h[1] * r[1]) / det;
    let d1 = (h[0] * r[1] - h[1] * r[0]) / det;
    [xi[0] + d0, xi[1] + d1]
}

/// R and the symmetric Hessian [H11, H12, H22] of f at `xi`.
fn residual_and_hessian<T: Real>(xm: &[V3<T>; 4], p: V3<T>, xi: [T; 2]) -> ([T; 2], [T; 3]) {
    let d = sub(p, facet_point(xm, xi[0], xi[1]));
    let (a1, a2) = facet_tangents(xm, xi[0], xi[1]);
    let t = facet_twist(xm);
    (
        [dot(d, a1), dot(d, a2)],
        [dot(a1, a1), dot(a1, a2) - dot(d, t), dot(a2, a2)],
    )
}

/// Closest-point projection of `p` onto the facet with nodes `xm`, in f64.
/// `start` is an initial guess; without it the best of five sample points
/// is used.
pub fn project_on_facet(
    xm: &[[f64; 3]; 4],
    p: [f64; 3],
    start: Option<[f64; 2]>,
) -> FacetProjection {
    let mut xi = start.unwrap_or_else(|| {
        let samples = [
            [0.0, 0.0],
            [-0.5, -0.5],
            [0.5, -0.5],
            [0.5, 0.5],
            [-0.5, 0.5],
        ];
        let dist2 = |s: &[f64; 2]| {
            let d = sub(p, facet_point(xm, s[0], s[1]));
            dot(d, d)
        };
        samples
            .into_iter()
            .min_by(|a, b| dist2(a).total_cmp(&dist2(b)))
            .unwrap_or([0.0, 0.0])
    });
    let mut converged = false;
    for _ in 0..30 {
        let (r, mut h) = residual_and_hessian(xm, p, xi);
        let det = h[0] * h[2] - h[1] * h[1];
        if !(h[0] > 0.0 && det > 1e-12 * h[0] * h[2]) {
            // Not a minimum direction: Gauss-Newton (a_a . a_b) instead.
            let (a1, a2) = facet_tangents(xm, xi[0], xi[1]);
            h = [dot(a1, a1), dot(a1, a2), dot(a2, a2)];
        }
        let det = h[0] * h[2] - h[1] * h[1];
        let mut d = [
            (h[2] * r[0] - h[1] * r[1]) / det,
            (h[0] * r[1] - h[1] * r[0]) / det,
        ];
        let big = d[0].abs().max(d[1].abs());
        if big > 1.0 {
            d = [d[0] / big, d[1] / big];
        }
        xi = [
            (xi[0] + d[0]).clamp(-XI_LIMIT, XI_LIMIT),
            (xi[1] + d[1]).clamp(-XI_LIMIT, XI_LIMIT),
        ];
        if big < 1e-13 {
            converged = true;
            break;
        }
    }
    let point = facet_point(xm, xi[0], xi[1]);
    let (normal, _) = facet_normal(xm, xi[0], xi[1]);
    FacetProjection {
        xi,
        point,
        normal,
        gap: dot(sub(p, point), normal),
        outside: (xi[0].abs() - 1.0).max(xi[1].abs() - 1.0).max(0.0),
        converged,
    }
}

/// Natural coordinates as dual numbers with exact derivatives, from the
/// converged f64 solution `xi` (two Newton steps, see the module docs).
pub fn refine_dual<T: Real>(xm: &[V3<T>; 4], p: V3<T>, xi: [f64; 2]) -> [T; 2] {
    let mut x = [T::cst(xi[0]), T::cst(xi[1])];
    for _ in 0..2 {
        x = newton_step(xm, p, x);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::dual::{cross, norm, Dual};

    fn warped() -> [[f64; 3]; 4] {
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.15],
            [1.1, 0.9, -0.1],
            [-0.1, 1.0, 0.2],
        ]
    }

    // Flat facet: the projection is exact to rounding, tolerance 1e-14.
    #[test]
    fn projection_is_exact_above_a_flat_facet() {
        let xm = [
            [0.0, 0.0, 0.5],
            [2.0, 0.0, 0.5],
            [2.0, 1.0, 0.5],
            [0.0, 1.0, 0.5],
        ];
        let pr = project_on_facet(&xm, [1.5, 0.25, 0.8], None);
        assert!(pr.converged);
        assert!((pr.xi[0] - 0.5).abs() < 1e-14 && (pr.xi[1] + 0.5).abs() < 1e-14);
        assert!((pr.gap - 0.3).abs() < 1e-14);
        let pen = project_on_facet(&xm, [0.2, 0.9, 0.4], None);
        assert!((pen.gap + 0.1).abs() < 1e-14 && pen.outside == 0.0);
        // A point beyond the edge projects by extrapolation.
        let out = project_on_facet(&xm, [2.02, 0.5, 0.6], None);
        assert!((out.xi[0] - 1.02).abs() < 1e-14 && (out.outside - 0.02).abs() < 1e-14);
    }

    // Warped facet: Newton converges to 1e-13 in xi; the gap vector is
    // parallel to the normal up to ~1e-13 (residual of the stationarity).
    #[test]
    fn projection_converges_on_a_warped_facet_along_the_normal() {
        let xm = warped();
        for (p, g_expected_sign) in [
            ([0.3, 0.6, 0.4], 1.0),
            ([0.8, 0.2, -0.2], -1.0),
            ([1.05, 0.5, 0.1], 1.0),
        ] {
            let pr = project_on_facet(&xm, p, None);
            assert!(pr.converged);
            let d = sub(p, pr.point);
            let c = cross(d, pr.normal);
            assert!(norm(c) < 1e-13 * norm(d).max(1.0), "{c:?}");
            assert!((pr.gap.abs() - norm(d)).abs() < 1e-13);
            assert!(pr.gap * g_expected_sign > 0.0);
        }
    }

    // Implicit-function derivatives of xi against central differences of the
    // f64 projection, h = 1e-6 (truncation ~1e-10): tolerance 1e-8.
    #[test]
    fn dual_refinement_gives_exact_derivatives_of_xi() {
        let xm0 = warped();
        let p0 = [0.4, 0.55, 0.3];
        let pr = project_on_facet(&xm0, p0, None);
        let xm: [V3<Dual<15>>; 4] =
            std::array::from_fn(|a| std::array::from_fn(|i| Dual::variable(xm0[a][i], 3 * a + i)));
        let p: V3<Dual<15>> = std::array::from_fn(|i| Dual::variable(p0[i], 12 + i));
        let xi = refine_dual(&xm, p, pr.xi);
        assert!((xi[0].v - pr.xi[0]).abs() < 1e-14);
        let h = 1e-6;
        for j in 0..15 {
            let shifted = |s: f64| {
                let (mut a, mut b) = (xm0, p0);
                if j < 12 {
                    a[j / 3][j % 3] += s;
                } else {
                    b[j - 12] += s;
                }
                project_on_facet(&a, b, Some(pr.xi)).xi
            };
            let (xp, xmn) = (shifted(h), shifted(-h));
            for k in 0..2 {
                let fd = (xp[k] - xmn[k]) / (2.0 * h);
                assert!(
                    (fd - xi[k].d[j]).abs() < 1e-8,
                    "{j} {k}: {fd} {}",
                    xi[k].d[j]
                );
            }
        }
    }
}

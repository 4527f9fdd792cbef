//! Finite-strain hexahedron kernels, total Lagrangian, 2x2x2 Gauss points.
//!
//! Two formulations of the same hyperelastic law W = W_iso(F) + U(J):
//!
//! * [`Formulation::MeanDilatation`] (Q1/P0, Simo-Taylor-Pister): the
//!   volumetric energy is evaluated once per element at the mean dilatation
//!   theta = v / V (current over reference element volume),
//!   Pi_e = sum_q w_q W_iso(F_q) + V U(theta). This is a displacement-only
//!   potential, so the residual is its gradient and the tangent its Hessian
//!   (symmetric). The constant element pressure p = U'(theta) removes
//!   volumetric locking at K/G = 100..1000, like Abaqus' C3D8H.
//! * [`Formulation::Displacement`]: plain full integration of U(J_q) at each
//!   Gauss point, which locks; kept to show the difference in tests.
//!
//! With reference gradients h_a = dN_a/dX, spatial gradients
//! g_a = F^-T h_a and w_q the reference Gauss weight times det(dX/dxi):
//!   r_a = sum_q w_q P_iso h_a + p sum_q w_q J_q g_a,
//!   K_ab = sum_q w_q H_a^T A_iso H_b + U''(theta)/V d_a d_b^T
//!          + p sum_q w_q J_q (g_a g_b^T - g_b g_a^T),  d_a = sum_q w_q J_q g_a.
//! Local dofs are ordered 3 a + i (node a, component i). Units: mm, N, MPa.

use super::hex8::{det3, gauss_2x2x2, jacobian, shape_gradients};
use crate::material::{ij, Hyperelastic, Mat3, Tangent9};

/// Element formulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Q1/P0 mean dilatation (locking-free; the default).
    #[default]
    MeanDilatation,
    /// Plain displacement hex8 with full integration (locks when K >> G).
    Displacement,
}

/// An element whose Jacobian is not positive at a Gauss point.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("element Jacobian {det:.3e} at Gauss point {gauss_point} is not positive")]
pub struct InvertedElement {
    pub gauss_point: usize,
    pub det: f64,
}

/// Reference gradients and weights at the Gauss points of one element.
struct ReferenceGeometry {
    grads: [[[f64; 3]; 8]; 8],
    weights: [f64; 8],
}

fn reference_geometry(x_ref: &[[f64; 3]; 8]) -> Result<ReferenceGeometry, InvertedElement> {
    let mut geo = ReferenceGeometry {
        grads: [[[0.0; 3]; 8]; 8],
        weights: [0.0; 8],
    };
    for (q, (xi, w)) in gauss_2x2x2().iter().enumerate() {
        let dn = shape_gradients(*xi);
        let jm = jacobian(x_ref, &dn);
        let det = det3(&jm);
        if det <= 0.0 {
            return Err(InvertedElement {
                gauss_point: q,
                det,
            });
        }
        let jinv = Mat3::from_fn(|r, c| jm[r][c]).try_inverse().unwrap();
        for a in 0..8 {
            // h_a,J = dN_a/dxi_k (dxi_k / dX_J)
            for jj in 0..3 {
                geo.grads[q][a][jj] = (0..3).map(|k| dn[a][k] * jinv[(k, jj)]).sum();
            }
        }
        geo.weights[q] = w * det;
    }
    Ok(geo)
}

fn deformation_gradient(u: &[[f64; 3]; 8], h: &[[f64; 3]; 8]) -> Mat3 {
    let mut f = Mat3::identity();
    for a in 0..8 {
        for i in 0..3 {
            for jj in 0..3 {
                f[(i, jj)] += u[a][i] * h[a][jj];
            }
        }
    }
    f
}

/// Energy, residual (internal force, 24) and optionally the tangent
/// (24 x 24, row-major) of one hexahedron with reference coordinates `x_ref`
/// and nodal displacements `u`.
pub fn hex8_internal_force<M: Hyperelastic>(
    material: &M,
    formulation: Formulation,
    x_ref: &[[f64; 3]; 8],
    u: &[[f64; 3]; 8],
    residual: &mut [f64; 24],
    mut tangent: Option<&mut [f64; 576]>,
) -> Result<f64, InvertedElement> {
    let geo = reference_geometry(x_ref)?;
    residual.fill(0.0);
    if let Some(k) = tangent.as_deref_mut() {
        k.fill(0.0);
    }
    let want_k = tangent.is_some();
    let mut energy = 0.0;
    let mut p_iso = Mat3::zeros();
    let mut a_iso = Tangent9::zeros();
    // Spatial gradients and J per Gauss point, kept for the volumetric part.
    let mut gs = [[[0.0; 3]; 8]; 8];
    let mut js = [0.0; 8];
    let (mut v_ref, mut v_cur) = (0.0, 0.0);
    for q in 0..8 {
        let h = &geo.grads[q];
        let w = geo.weights[q];
        let f = deformation_gradient(u, h);
        let j = f.determinant();
        if j <= 0.0 {
            return Err(InvertedElement {
                gauss_point: q,
                det: j,
            });
        }
        energy += w * material.isochoric(&f, &mut p_iso, want_k.then_some(&mut a_iso));
        let fit = f.try_inverse().unwrap().transpose();
        for a in 0..8 {
            for i in 0..3 {
                let mut r = 0.0;
                let mut g = 0.0;
                for jj in 0..3 {
                    r += p_iso[(i, jj)] * h[a][jj];
                    g += fit[(i, jj)] * h[a][jj];
                }
                residual[3 * a + i] += w * r;
                gs[q][a][i] = g;
            }
        }
        js[q] = j;
        v_ref += w;
        v_cur += w * j;
        if let Some(k) = tangent.as_deref_mut() {
            // C_b[(i,J)][k] = sum_L A[(i,J),(k,L)] h_b,L ; K_ab[i][k] += w sum_J h_a,J C_b[(i,J)][k]
            // The element tangent is symmetric (a potential's Hessian): only
            // the blocks a <= b are accumulated, `mirror_blocks` fills the rest.
            for b in 0..8 {
                let mut cb = [[0.0; 3]; 9];
                for (r, row) in cb.iter_mut().enumerate() {
                    for (kk, v) in row.iter_mut().enumerate() {
                        *v = (0..3).map(|l| a_iso[(r, ij(kk, l))] * h[b][l]).sum();
                    }
                }
                for a in 0..=b {
                    for i in 0..3 {
                        for kk in 0..3 {
                            let s: f64 = (0..3).map(|jj| h[a][jj] * cb[ij(i, jj)][kk]).sum();
                            k[(3 * a + i) * 24 + 3 * b + kk] += w * s;
                        }
                    }
                }
            }
        }
    }
    match formulation {
        Formulation::Displacement => {
            for q in 0..8 {
                let wj = geo.weights[q] * js[q];
                let (u_vol, p, dp) = material.volumetric(js[q]);
                energy += geo.weights[q] * u_vol;
                add_scaled(residual, p * wj, &gs[q]);
                if let Some(k) = tangent.as_deref_mut() {
                    add_dyad(k, dp * wj * js[q], &gs[q]);
                    add_pressure_stiffness(k, p * wj, &gs[q]);
                }
            }
        }
        Formulation::MeanDilatation => {
            let theta = v_cur / v_ref;
            let (u_vol, p, dp) = material.volumetric(theta);
            energy += v_ref * u_vol;
            let mut d = [[0.0; 3]; 8];
            for q in 0..8 {
                add_scaled_into(&mut d, geo.weights[q] * js[q], &gs[q]);
            }
            add_scaled(residual, p, &d);
            if let Some(k) = tangent.as_deref_mut() {
                add_dyad(k, dp / v_ref, &d);
                for q in 0..8 {
                    add_pressure_stiffness(k, p * geo.weights[q] * js[q], &gs[q]);
                }
            }
        }
    }
    if let Some(k) = tangent {
        mirror_blocks(k);
    }
    Ok(energy)
}

/// Mean dilatation theta = v / V of an element (1 in the reference state).
pub fn mean_dilatation(x_ref: &[[f64; 3]; 8], u: &[[f64; 3]; 8]) -> Result<f64, InvertedElement> {
    let geo = reference_geometry(x_ref)?;
    let (mut v_ref, mut v_cur) = (0.0, 0.0);
    for q in 0..8 {
        v_ref += geo.weights[q];
        v_cur += geo.weights[q] * deformation_gradient(u, &geo.grads[q]).determinant();
    }
    Ok(v_cur / v_ref)
}

/// Cauchy stress at the eight Gauss points (MPa), with the element's
/// volumetric measure (mean dilatation or pointwise J) for the pressure.
pub fn hex8_cauchy_stress<M: Hyperelastic>(
    material: &M,
    formulation: Formulation,
    x_ref: &[[f64; 3]; 8],
    u: &[[f64; 3]; 8],
) -> Result<[Mat3; 8], InvertedElement> {
    let geo = reference_geometry(x_ref)?;
    let theta = mean_dilatation(x_ref, u)?;
    let mut out = [Mat3::zeros(); 8];
    for q in 0..8 {
        let f = deformation_gradient(u, &geo.grads[q]);
        let vol = match formulation {
            Formulation::MeanDilatation => theta,
            Formulation::Displacement => f.determinant(),
        };
        out[q] = material.cauchy_stress(&f, vol);
    }
    Ok(out)
}

fn add_scaled(residual: &mut [f64; 24], s: f64, v: &[[f64; 3]; 8]) {
    for a in 0..8 {
        for i in 0..3 {
            residual[3 * a + i] += s * v[a][i];
        }
    }
}

fn add_scaled_into(acc: &mut [[f64; 3]; 8], s: f64, v: &[[f64; 3]; 8]) {
    for a in 0..8 {
        for i in 0..3 {
            acc[a][i] += s * v[a][i];
        }
    }
}

/// K[ai][bk] += s v_a,i v_b,k (blocks a <= b)
fn add_dyad(k: &mut [f64; 576], s: f64, v: &[[f64; 3]; 8]) {
    for a in 0..8 {
        for i in 0..3 {
            let sv = s * v[a][i];
            for b in a..8 {
                for kk in 0..3 {
                    k[(3 * a + i) * 24 + 3 * b + kk] += sv * v[b][kk];
                }
            }
        }
    }
}

/// K[ai][bk] += s (g_a,i g_b,k - g_a,k g_b,i): the second derivative of J
/// (blocks a <= b).
fn add_pressure_stiffness(k: &mut [f64; 576], s: f64, g: &[[f64; 3]; 8]) {
    for a in 0..8 {
        for i in 0..3 {
            for b in a..8 {
                for kk in 0..3 {
                    k[(3 * a + i) * 24 + 3 * b + kk] +=
                        s * (g[a][i] * g[b][kk] - g[a][kk] * g[b][i]);
                }
            }
        }
    }
}

/// Fills the blocks a > b of a symmetric element tangent from a < b:
/// K[bk][ai] = K[ai][bk].
fn mirror_blocks(k: &mut [f64; 576]) {
    for a in 0..8 {
        for b in 0..a {
            for i in 0..3 {
                for kk in 0..3 {
                    k[(3 * a + i) * 24 + 3 * b + kk] = k[(3 * b + kk) * 24 + 3 * a + i];
                }
            }
        }
    }
}

#[cfg(test)]
#[path = "solid_tests.rs"]
mod tests;

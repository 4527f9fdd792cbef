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
///
/// The volumetric part's second derivatives that are quadratic in the
/// spatial gradients (the pressure stiffness p J (g_a g_b^T - g_b g_a^T),
/// and for [`Formulation::Displacement`] the pointwise dyad U'' J^2 g_a g_b^T)
/// are added to the Gauss point's material tangent in reference form,
/// with g_a,i = Fit_iJ h_a,J:
///   A_vol[(i,J),(k,L)] = p J (Fit_iJ Fit_kL - Fit_iL Fit_kJ) + U'' J^2 Fit_iJ Fit_kL,
/// so one product H_a^T A H_b per Gauss point builds the whole block.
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
    // Pass 1: kinematics at the Gauss points (the mean dilatation needs all
    // of them before any pressure is known).
    let mut fs = [Mat3::zeros(); 8];
    let mut fits = [Mat3::zeros(); 8];
    let mut js = [0.0; 8];
    let (mut v_ref, mut v_cur) = (0.0, 0.0);
    for q in 0..8 {
        let f = deformation_gradient(u, &geo.grads[q]);
        let j = f.determinant();
        if j <= 0.0 {
            return Err(InvertedElement {
                gauss_point: q,
                det: j,
            });
        }
        fs[q] = f;
        fits[q] = f.try_inverse().unwrap().transpose();
        js[q] = j;
        v_ref += geo.weights[q];
        v_cur += geo.weights[q] * j;
    }
    let (u_mean, p_mean, dp_mean) = material.volumetric(v_cur / v_ref);
    let mut energy = match formulation {
        Formulation::MeanDilatation => v_ref * u_mean,
        Formulation::Displacement => 0.0,
    };
    let want_k = tangent.is_some();
    let mut p_iso = Mat3::zeros();
    let mut a = Tangent9::zeros();
    // d_a = sum_q w_q J_q g_a (mean dilatation: the gradient of v).
    let mut d = [[0.0; 3]; 8];
    let mut blocks = GaussPointBlocks::default();
    for q in 0..8 {
        let h = &geo.grads[q];
        let w = geo.weights[q];
        let (j, fit) = (js[q], &fits[q]);
        energy += w * material.isochoric(&fs[q], &mut p_iso, want_k.then_some(&mut a));
        // Pressure at this point and U'' J^2 of the pointwise dyad.
        let (pressure, dyad) = match formulation {
            Formulation::MeanDilatation => (p_mean, 0.0),
            Formulation::Displacement => {
                let (u_vol, p, dp) = material.volumetric(j);
                energy += w * u_vol;
                (p, dp * j * j)
            }
        };
        for a_node in 0..8 {
            for i in 0..3 {
                let mut r = 0.0;
                let mut g = 0.0;
                for jj in 0..3 {
                    r += p_iso[(i, jj)] * h[a_node][jj];
                    g += fit[(i, jj)] * h[a_node][jj];
                }
                match formulation {
                    Formulation::MeanDilatation => {
                        residual[3 * a_node + i] += w * r;
                        d[a_node][i] += w * j * g;
                    }
                    Formulation::Displacement => {
                        residual[3 * a_node + i] += w * (r + pressure * j * g);
                    }
                }
            }
        }
        if want_k {
            add_volumetric_tangent(&mut a, pressure * j, dyad, fit);
            blocks.add(w, &a, h);
        }
    }
    if let Some(k) = tangent.as_deref_mut() {
        blocks.write_upper(k);
    }
    if formulation == Formulation::MeanDilatation {
        add_scaled(residual, p_mean, &d);
        if let Some(k) = tangent.as_deref_mut() {
            add_dyad(k, dp_mean / v_ref, &d);
        }
    }
    if let Some(k) = tangent {
        mirror_blocks(k);
    }
    Ok(energy)
}

/// A[(i,J),(k,L)] += pj (Fit_iJ Fit_kL - Fit_iL Fit_kJ) + dyad Fit_iJ Fit_kL:
/// the second derivative of J times the pressure, and the pointwise
/// volumetric dyad, in reference form.
fn add_volumetric_tangent(a: &mut Tangent9, pj: f64, dyad: f64, fit: &Mat3) {
    for i in 0..3 {
        for jj in 0..3 {
            let r = ij(i, jj);
            let fij = fit[(i, jj)];
            for k in 0..3 {
                for l in 0..3 {
                    a[(r, ij(k, l))] +=
                        (pj + dyad) * fij * fit[(k, l)] - pj * fit[(i, l)] * fit[(k, jj)];
                }
            }
        }
    }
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

/// The sum over Gauss points of w H_a^T A H_b for all node pairs, laid out
/// [b][k][i][a] so that the innermost loops run over the eight nodes a
/// (one SIMD vector of f64):
///   C_b[(i,J)][k] = sum_L w A[(i,J),(k,L)] h_b,L,
///   K_ab[i][k] += sum_J h_a,J C_b[(i,J)][k].
struct GaussPointBlocks([[[[f64; 8]; 3]; 3]; 8]);

impl Default for GaussPointBlocks {
    fn default() -> Self {
        GaussPointBlocks([[[[0.0; 8]; 3]; 3]; 8])
    }
}

impl GaussPointBlocks {
    fn add(&mut self, w: f64, a: &Tangent9, h: &[[f64; 3]; 8]) {
        // h by component: hv[J][a] = h_a,J.
        let mut hv = [[0.0; 8]; 3];
        for (n, hn) in h.iter().enumerate() {
            for jj in 0..3 {
                hv[jj][n] = hn[jj];
            }
        }
        // cb[(i,J)][k][b] = C_b[(i,J)][k]
        let mut cb = [[[0.0; 8]; 3]; 9];
        for (r, row) in cb.iter_mut().enumerate() {
            for (kk, c) in row.iter_mut().enumerate() {
                for (l, hl) in hv.iter().enumerate() {
                    let s = w * a[(r, ij(kk, l))];
                    for (cn, hn) in c.iter_mut().zip(hl) {
                        *cn += s * hn;
                    }
                }
            }
        }
        // Only a <= b is kept (`write_upper`): the nodes b < 4 need the
        // lanes a < 4 alone.
        for (b, kb) in self.0.iter_mut().enumerate() {
            if b < 4 {
                accumulate::<4>(kb, &cb, &hv, b);
            } else {
                accumulate::<8>(kb, &cb, &hv, b);
            }
        }
    }

    /// Adds the blocks a <= b to the row-major element tangent (the
    /// tangent is a potential's Hessian; `mirror_blocks` fills the rest).
    fn write_upper(&self, k: &mut [f64; 576]) {
        for (b, kb) in self.0.iter().enumerate() {
            for (kk, kbk) in kb.iter().enumerate() {
                for (i, kbki) in kbk.iter().enumerate() {
                    for (a, v) in kbki.iter().enumerate().take(b + 1) {
                        k[(3 * a + i) * 24 + 3 * b + kk] += v;
                    }
                }
            }
        }
    }
}

/// K_ab[i][k] += sum_J h_a,J C_b[(i,J)][k] for the first `N` nodes a.
#[inline(always)]
fn accumulate<const N: usize>(
    kb: &mut [[[f64; 8]; 3]; 3],
    cb: &[[[f64; 8]; 3]; 9],
    hv: &[[f64; 8]; 3],
    b: usize,
) {
    for (kk, kbk) in kb.iter_mut().enumerate() {
        for (i, kbki) in kbk.iter_mut().enumerate() {
            for (jj, hj) in hv.iter().enumerate() {
                let s = cb[ij(i, jj)][kk][b];
                for (v, hn) in kbki[..N].iter_mut().zip(&hj[..N]) {
                    *v += s * hn;
                }
            }
        }
    }
}

fn add_scaled(residual: &mut [f64; 24], s: f64, v: &[[f64; 3]; 8]) {
    for a in 0..8 {
        for i in 0..3 {
            residual[3 * a + i] += s * v[a][i];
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

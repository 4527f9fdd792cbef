//! Hyperelastic materials behind one trait, split into an isochoric part
//! W_iso(F) and a volumetric part U(J), as the mean-dilatation hexahedron
//! needs (`SPEC.md` section 2).
//!
//! Conventions: F is the deformation gradient, P = dW/dF the first
//! Piola-Kirchhoff stress, A = d^2 W / dF dF stored as a 9 x 9 matrix with
//! the index pair (i, J) of F_iJ mapped to 3 i + J. Units: MPa.

mod neo_hooke;

pub use neo_hooke::NeoHooke;

use nalgebra::{Matrix3, SMatrix};

/// 3 x 3 matrix (deformation gradient, stresses).
pub type Mat3 = Matrix3<f64>;
/// Second derivative of an energy with respect to F, index (i, J) -> 3 i + J.
pub type Tangent9 = SMatrix<f64, 9, 9>;

/// A hyperelastic law W(F) = W_iso(F) + U(J).
pub trait Hyperelastic: Send + Sync {
    /// Isochoric energy density W_iso(F) (MPa = mJ/mm^3); writes P_iso into
    /// `stress` and, when asked, A_iso into `tangent`. `F` must have det > 0.
    fn isochoric(&self, f: &Mat3, stress: &mut Mat3, tangent: Option<&mut Tangent9>) -> f64;

    /// Volumetric energy U(J) with U'(J) (the pressure) and U''(J).
    fn volumetric(&self, j: f64) -> (f64, f64, f64);

    /// Small-strain shear modulus G (MPa).
    fn shear_modulus(&self) -> f64;

    /// Small-strain bulk modulus K (MPa).
    fn bulk_modulus(&self) -> f64;

    /// Cauchy stress for the deformation gradient F with the volumetric part
    /// evaluated at `theta` (the element's mean dilatation, or det F).
    fn cauchy_stress(&self, f: &Mat3, theta: f64) -> Mat3 {
        let mut p = Mat3::zeros();
        self.isochoric(f, &mut p, None);
        let j = f.determinant();
        let (_, pressure, _) = self.volumetric(theta);
        p * f.transpose() / j + Mat3::identity() * pressure
    }
}

/// Index of F_iJ in the 9-vector ordering used by [`Tangent9`].
#[inline]
pub const fn ij(i: usize, j: usize) -> usize {
    3 * i + j
}

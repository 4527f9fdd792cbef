//! Compressible neo-Hookean solid (`SPEC.md` section 2):
//!
//! W = G/2 (I1bar - 3) + K/2 (J - 1)^2,  I1bar = J^(-2/3) tr(F F^T),
//! sigma = (G/J) dev(Bbar) + K (J - 1) I,  Bbar = J^(-2/3) F F^T.
//!
//! Abaqus equivalent: C10 = G/2, D1 = 2/K. PDMS in the paper: G = 0.65 MPa,
//! K = 100 G.
//!
//! With c = J^(-2/3), I1 = F:F and F^-T the inverse transpose:
//! P_iso = G c (F - I1/3 F^-T) and
//! A_iJkL = G c [ d_ik d_JL - 2/3 (F_iJ Fit_kL + Fit_iJ F_kL)
//!                + 2/9 I1 Fit_iJ Fit_kL + 1/3 I1 Fit_iL Fit_kJ ].

use super::{ij, Hyperelastic, Mat3, Tangent9};

/// Neo-Hookean material parameters (MPa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeoHooke {
    pub shear_modulus: f64,
    pub bulk_modulus: f64,
}

impl NeoHooke {
    /// The paper's PDMS: G = 0.65 MPa, K = 100 G.
    pub const PDMS: NeoHooke = NeoHooke {
        shear_modulus: 0.65,
        bulk_modulus: 65.0,
    };

    /// From G and the ratio K/G.
    pub fn new(shear_modulus: f64, bulk_ratio: f64) -> Self {
        NeoHooke {
            shear_modulus,
            bulk_modulus: bulk_ratio * shear_modulus,
        }
    }

    /// Small-strain Young's modulus E = 9 K G / (3 K + G).
    pub fn youngs_modulus(&self) -> f64 {
        let (g, k) = (self.shear_modulus, self.bulk_modulus);
        9.0 * k * g / (3.0 * k + g)
    }

    /// Small-strain Poisson's ratio (3 K - 2 G) / (2 (3 K + G)).
    pub fn poisson_ratio(&self) -> f64 {
        let (g, k) = (self.shear_modulus, self.bulk_modulus);
        (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g))
    }
}

impl Hyperelastic for NeoHooke {
    fn isochoric(&self, f: &Mat3, stress: &mut Mat3, tangent: Option<&mut Tangent9>) -> f64 {
        let g = self.shear_modulus;
        let j = f.determinant();
        let c = j.powf(-2.0 / 3.0);
        let i1 = f.norm_squared();
        let fit = f
            .try_inverse()
            .expect("deformation gradient must be invertible")
            .transpose();
        *stress = (f - fit * (i1 / 3.0)) * (g * c);
        if let Some(a) = tangent {
            let gc = g * c;
            for i in 0..3 {
                for jj in 0..3 {
                    let r = ij(i, jj);
                    for k in 0..3 {
                        for l in 0..3 {
                            let mut v = -2.0 / 3.0
                                * (f[(i, jj)] * fit[(k, l)] + fit[(i, jj)] * f[(k, l)])
                                + 2.0 / 9.0 * i1 * fit[(i, jj)] * fit[(k, l)]
                                + 1.0 / 3.0 * i1 * fit[(i, l)] * fit[(k, jj)];
                            if i == k && jj == l {
                                v += 1.0;
                            }
                            a[(r, ij(k, l))] = gc * v;
                        }
                    }
                }
            }
        }
        0.5 * g * (c * i1 - 3.0)
    }

    fn volumetric(&self, j: f64) -> (f64, f64, f64) {
        let k = self.bulk_modulus;
        (0.5 * k * (j - 1.0).powi(2), k * (j - 1.0), k)
    }

    fn shear_modulus(&self) -> f64 {
        self.shear_modulus
    }

    fn bulk_modulus(&self) -> f64 {
        self.bulk_modulus
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_f(seed: u64, amplitude: f64) -> Mat3 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut f = Mat3::identity();
        for v in f.iter_mut() {
            *v += amplitude * (rng.random::<f64>() - 0.5);
        }
        assert!(f.determinant() > 0.2);
        f
    }

    fn energy(m: &NeoHooke, f: &Mat3) -> f64 {
        let mut p = Mat3::zeros();
        m.isochoric(f, &mut p, None) + m.volumetric(f.determinant()).0
    }

    #[test]
    fn stress_is_the_derivative_of_the_energy() {
        // Central differences with h = 1e-6 have truncation ~h^2 and roundoff
        // ~1e-16/h: 1e-7 relative is a safe bound.
        let m = NeoHooke::PDMS;
        for seed in 0..5 {
            let f = random_f(seed, 0.8);
            let mut p = Mat3::zeros();
            m.isochoric(&f, &mut p, None);
            p += f.try_inverse().unwrap().transpose()
                * (m.volumetric(f.determinant()).1 * f.determinant());
            let h = 1e-6;
            for i in 0..3 {
                for j in 0..3 {
                    let (mut fp, mut fm) = (f, f);
                    fp[(i, j)] += h;
                    fm[(i, j)] -= h;
                    let fd = (energy(&m, &fp) - energy(&m, &fm)) / (2.0 * h);
                    assert!(
                        (fd - p[(i, j)]).abs() <= 1e-7 * p.norm(),
                        "P[{i}{j}] {fd} vs {}",
                        p[(i, j)]
                    );
                }
            }
        }
    }

    #[test]
    fn isochoric_tangent_is_the_derivative_of_the_stress() {
        // Same finite-difference bound as above, relative to |A|.
        let m = NeoHooke::PDMS;
        for seed in 10..15 {
            let f = random_f(seed, 0.8);
            let mut p0 = Mat3::zeros();
            let mut a = Tangent9::zeros();
            m.isochoric(&f, &mut p0, Some(&mut a));
            let h = 1e-6;
            for k in 0..3 {
                for l in 0..3 {
                    let (mut fp, mut fm) = (f, f);
                    fp[(k, l)] += h;
                    fm[(k, l)] -= h;
                    let (mut pp, mut pm) = (Mat3::zeros(), Mat3::zeros());
                    m.isochoric(&fp, &mut pp, None);
                    m.isochoric(&fm, &mut pm, None);
                    for i in 0..3 {
                        for j in 0..3 {
                            let fd = (pp[(i, j)] - pm[(i, j)]) / (2.0 * h);
                            let an = a[(ij(i, j), ij(k, l))];
                            assert!(
                                (fd - an).abs() <= 1e-7 * a.norm(),
                                "A[{i}{j}{k}{l}] {fd} vs {an}"
                            );
                        }
                    }
                }
            }
            // Hyperelastic: the tangent has major symmetry.
            assert!((a - a.transpose()).norm() <= 1e-12 * a.norm());
        }
    }

    #[test]
    fn stress_free_and_objective() {
        // A rigid rotation leaves Cauchy stress at round-off: 1e-12 G.
        let m = NeoHooke::PDMS;
        let q = nalgebra::Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        let s = m.cauchy_stress(&q, q.determinant());
        assert!(s.norm() < 1e-12 * m.shear_modulus);
        // Small-strain limits: nu = (3K - 2G)/(2(3K + G)) ~ 0.495 at K = 100 G.
        assert!((m.poisson_ratio() - 0.49502).abs() < 1e-4);
    }
}

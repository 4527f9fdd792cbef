//! Finite-difference and invariance checks of the hexahedron kernels.

use super::*;
use crate::element::hex8::NODE_XI;
use crate::material::NeoHooke;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A randomly distorted reference element and a large random displacement.
fn distorted_element(seed: u64) -> ([[f64; 3]; 8], [[f64; 3]; 8]) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x_ref = NODE_XI.map(|c| c.map(|v| 0.5 * v + 0.15 * (rng.random::<f64>() - 0.5)));
    // Large strain: a stretch-shear of the whole element plus random nodal noise.
    let u = x_ref.map(|x| {
        [
            0.4 * x[0] + 0.3 * x[1] + 0.05 * (rng.random::<f64>() - 0.5),
            -0.2 * x[1] + 0.25 * x[2] + 0.05 * (rng.random::<f64>() - 0.5),
            0.3 * x[2] - 0.2 * x[0] + 0.05 * (rng.random::<f64>() - 0.5),
        ]
    });
    (x_ref, u)
}

fn perturbed(u: &[[f64; 3]; 8], dof: usize, h: f64) -> [[f64; 3]; 8] {
    let mut v = *u;
    v[dof / 3][dof % 3] += h;
    v
}

fn check_tangent(formulation: Formulation, bulk_ratio: f64) {
    let m = NeoHooke::new(0.65, bulk_ratio);
    for seed in 0..4 {
        let (x, u) = distorted_element(seed);
        let mut r = [0.0; 24];
        let mut k = [0.0; 576];
        hex8_internal_force(&m, formulation, &x, &u, &mut r, Some(&mut k)).unwrap();
        let h = 1e-6;
        let k_norm = k.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut err: f64 = 0.0;
        for col in 0..24 {
            let (mut rp, mut rm) = ([0.0; 24], [0.0; 24]);
            hex8_internal_force(&m, formulation, &x, &perturbed(&u, col, h), &mut rp, None)
                .unwrap();
            hex8_internal_force(&m, formulation, &x, &perturbed(&u, col, -h), &mut rm, None)
                .unwrap();
            for row in 0..24 {
                let fd = (rp[row] - rm[row]) / (2.0 * h);
                err = err.max((fd - k[row * 24 + col]).abs());
            }
        }
        // Central differences (h = 1e-6): truncation ~1e-12 relative, round-off
        // ~1e-10 relative to |K|; 1e-6 is the required bound.
        assert!(
            err <= 1e-6 * k_norm,
            "{formulation:?} K/G={bulk_ratio}: {err:e} vs |K| {k_norm:e}"
        );
        // The potential is smooth: the tangent is symmetric.
        let asym = (0..24)
            .flat_map(|i| (0..24).map(move |j| (i, j)))
            .map(|(i, j)| (k[i * 24 + j] - k[j * 24 + i]).abs())
            .fold(0.0, f64::max);
        assert!(asym <= 1e-10 * k_norm);
    }
}

#[test]
fn mean_dilatation_tangent_matches_finite_differences_at_large_strain() {
    check_tangent(Formulation::MeanDilatation, 100.0);
    check_tangent(Formulation::MeanDilatation, 1000.0);
}

#[test]
fn displacement_tangent_matches_finite_differences_at_large_strain() {
    check_tangent(Formulation::Displacement, 100.0);
}

#[test]
fn residual_is_the_gradient_of_the_energy() {
    let m = NeoHooke::PDMS;
    for formulation in [Formulation::MeanDilatation, Formulation::Displacement] {
        let (x, u) = distorted_element(7);
        let mut r = [0.0; 24];
        hex8_internal_force(&m, formulation, &x, &u, &mut r, None).unwrap();
        let r_norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        let h = 1e-6;
        let mut scratch = [0.0; 24];
        for dof in 0..24 {
            let ep = hex8_internal_force(
                &m,
                formulation,
                &x,
                &perturbed(&u, dof, h),
                &mut scratch,
                None,
            )
            .unwrap();
            let em = hex8_internal_force(
                &m,
                formulation,
                &x,
                &perturbed(&u, dof, -h),
                &mut scratch,
                None,
            )
            .unwrap();
            let fd = (ep - em) / (2.0 * h);
            // Energy differences lose ~1e-16 |Pi| / h: 1e-7 relative to |r|.
            assert!(
                (fd - r[dof]).abs() <= 1e-7 * r_norm,
                "{formulation:?} dof {dof}: {fd} vs {}",
                r[dof]
            );
        }
    }
}

#[test]
fn rigid_rotation_by_90_degrees_is_stress_free() {
    // Rotation by 90 degrees about an oblique axis, no stretch: stresses below
    // 1e-9 G (the required bound); internal forces vanish too.
    let m = NeoHooke::PDMS;
    let (x, _) = distorted_element(3);
    let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(1.0, 2.0, -0.5));
    let rot = nalgebra::Rotation3::from_axis_angle(&axis, std::f64::consts::FRAC_PI_2);
    let u = x.map(|p| {
        let v = nalgebra::Vector3::from(p);
        let y = rot * v - v;
        [y[0], y[1], y[2]]
    });
    for formulation in [Formulation::MeanDilatation, Formulation::Displacement] {
        let s = hex8_cauchy_stress(&m, formulation, &x, &u).unwrap();
        let smax = s.iter().map(|m| m.amax()).fold(0.0, f64::max);
        assert!(smax < 1e-9 * m.shear_modulus, "{formulation:?}: {smax:e}");
        let mut r = [0.0; 24];
        hex8_internal_force(&m, formulation, &x, &u, &mut r, None).unwrap();
        assert!(r.iter().all(|v| v.abs() < 1e-12));
    }
}

#[test]
fn inverted_element_is_reported() {
    let m = NeoHooke::PDMS;
    let (x, _) = distorted_element(1);
    // Flip the element through itself: u = -2 x along z.
    let u = x.map(|p| [0.0, 0.0, -2.0 * p[2]]);
    let mut r = [0.0; 24];
    let e = hex8_internal_force(&m, Formulation::MeanDilatation, &x, &u, &mut r, None);
    assert!(matches!(e, Err(InvertedElement { det, .. }) if det < 0.0));
}

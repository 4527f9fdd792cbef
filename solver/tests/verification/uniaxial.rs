//! Uniaxial stretch of a free block to lambda = 1.5 (SPEC 7): lateral stretch
//! from zero lateral stress, then the axial Cauchy stress from SPEC 2.

use super::common::{solve, tight};
use spp_solver::element::solid::{hex8_cauchy_stress, Formulation};
use spp_solver::material::NeoHooke;
use spp_solver::mesh::block;
use spp_solver::nonlinear::IncrementSettings;
use spp_solver::problem::{prescribe, Prescribed, Problem};

/// Analytic uniaxial response of the compressible neo-Hookean law:
/// returns (lateral stretch, axial Cauchy stress).
pub fn uniaxial_reference(m: &NeoHooke, stretch: f64) -> (f64, f64) {
    let (g, k) = (m.shear_modulus, m.bulk_modulus);
    // sigma_t(lt) = (G/J) J^(-2/3) (lt^2 - l^2)/3 + K (J - 1), J = l lt^2;
    // monotone in lt: bisection.
    let sigma = |lt: f64, axial: bool| {
        let j = stretch * lt * lt;
        let c = j.powf(-2.0 / 3.0) * g / j;
        let dev = if axial {
            2.0 / 3.0 * (stretch * stretch - lt * lt)
        } else {
            (lt * lt - stretch * stretch) / 3.0
        };
        c * dev + k * (j - 1.0)
    };
    let (mut lo, mut hi) = (0.1, 1.5);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if sigma(mid, false) > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    let lt = 0.5 * (lo + hi);
    (lt, sigma(lt, true))
}

#[test]
fn uniaxial_stretch_to_1_5_matches_the_analytic_stress() {
    for formulation in [Formulation::MeanDilatation, Formulation::Displacement] {
        let m = NeoHooke::PDMS;
        let mesh = block([0.0; 3], [1.0, 1.0, 2.0], [2, 2, 3]);
        // Symmetry planes x = 0, y = 0, z = 0; the top face pulled to z = 3.
        let mut bc: Vec<Prescribed> = prescribe(&mesh.node_sets["xmin"], 0, 0.0).collect();
        bc.extend(prescribe(&mesh.node_sets["ymin"], 1, 0.0));
        bc.extend(prescribe(&mesh.node_sets["zmin"], 2, 0.0));
        bc.extend(prescribe(&mesh.node_sets["zmax"], 2, 1.0));
        let mut p = Problem::new(mesh, m, formulation, bc, &[]);
        solve(&mut p, tight(), IncrementSettings::default());
        let (lt, s_axial) = uniaxial_reference(&m, 1.5);
        let u = p.displacement().to_vec();
        let mut worst: f64 = 0.0;
        for conn in &p.mesh.elements {
            let x = conn.map(|n| p.mesh.nodes[n]);
            let ue = conn.map(|n| [u[3 * n], u[3 * n + 1], u[3 * n + 2]]);
            for s in hex8_cauchy_stress(&m, formulation, &x, &ue).unwrap() {
                worst = worst.max((s[(2, 2)] - s_axial).abs() / s_axial);
                for (i, j) in [(0, 0), (1, 1), (0, 1), (0, 2), (1, 2)] {
                    worst = worst.max(s[(i, j)].abs() / s_axial);
                }
            }
        }
        // Required: 1e-6 relative (homogeneous field, Newton to 1e-11).
        assert!(
            worst < 1e-6,
            "{formulation:?}: relative stress error {worst:e}"
        );
        // The lateral stretch shows in the corner node at (1, 1, 2).
        let corner = p
            .mesh
            .nodes
            .iter()
            .position(|x| *x == [1.0, 1.0, 2.0])
            .unwrap();
        assert!((1.0 + u[3 * corner] - lt).abs() < 1e-8);
        eprintln!("uniaxial {formulation:?}: sigma_zz = {s_axial:.6} MPa, lt = {lt:.8}, worst rel. error {worst:.2e}");
    }
}

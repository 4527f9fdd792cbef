//! No volumetric locking: a slender clamped cylinder under a small tip shear
//! force against Timoshenko's beam (SPEC 7), for the mean-dilatation hex8 at
//! K/G = 100 and 1000, and the plain displacement hex8 on the same mesh.

use super::common::solve;
use spp_solver::element::solid::Formulation;
use spp_solver::material::NeoHooke;
use spp_solver::mesh::{cylinder, face_normal_and_area, Mesh};
use spp_solver::nonlinear::{IncrementSettings, NewtonSettings};
use spp_solver::problem::{prescribe, Problem};

const RADIUS: f64 = 1.0;
const LENGTH: f64 = 12.0;

/// Lumped nodal areas of a face set (area / 4 to each corner).
pub fn nodal_areas(mesh: &Mesh, set: &str) -> Vec<(usize, f64)> {
    let mut w = std::collections::BTreeMap::new();
    for f in &mesh.face_sets[set] {
        let (_, area) = face_normal_and_area(f, &mesh.nodes);
        for &n in &f.nodes {
            *w.entry(n).or_insert(0.0) += 0.25 * area;
        }
    }
    w.into_iter().collect()
}

/// Area A and second moment I_yy = int x^2 dA of the meshed cross-section
/// (the polygon the O-grid makes of the circle), from the base faces with a
/// 2x2 Gauss rule (exact for these flat bilinear quads).
fn section_properties(mesh: &Mesh) -> (f64, f64) {
    let (mut a, mut i) = (0.0, 0.0);
    let g = 1.0 / 3.0_f64.sqrt();
    for f in &mesh.face_sets["base"] {
        let x = f.nodes.map(|n| mesh.nodes[n]);
        for (s, t) in [(-g, -g), (g, -g), (g, g), (-g, g)] {
            let n = [
                (1.0 - s) * (1.0 - t),
                (1.0 + s) * (1.0 - t),
                (1.0 + s) * (1.0 + t),
                (1.0 - s) * (1.0 + t),
            ]
            .map(|v| 0.25 * v);
            let d = |c: usize, ds: bool| -> f64 {
                let dn = if ds {
                    [-(1.0 - t), 1.0 - t, 1.0 + t, -(1.0 + t)]
                } else {
                    [-(1.0 - s), -(1.0 + s), 1.0 + s, 1.0 - s]
                };
                (0..4).map(|k| 0.25 * dn[k] * x[k][c]).sum()
            };
            let jac = (d(0, true) * d(1, false) - d(1, true) * d(0, false)).abs();
            let xq: f64 = (0..4).map(|k| n[k] * x[k][0]).sum();
            a += jac;
            i += jac * xq * xq;
        }
    }
    (a, i)
}

/// Timoshenko tip deflection F L^3 / (3 E I) + F L / (kappa G A), with the
/// meshed section's A and I so that only the element's behaviour is tested.
fn timoshenko(m: &NeoHooke, force: f64, (a, i): (f64, f64)) -> f64 {
    let (e, nu, g) = (m.youngs_modulus(), m.poisson_ratio(), m.shear_modulus);
    let kappa = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu);
    force * LENGTH.powi(3) / (3.0 * e * i) + force * LENGTH / (kappa * g * a)
}

/// Area-averaged tip deflection in x under a tip shear force in x.
fn tip_deflection(formulation: Formulation, bulk_ratio: f64) -> (f64, f64) {
    let m = NeoHooke::new(0.65, bulk_ratio);
    // 16 elements around, 48 along (0.25 mm): coarse enough that the plain
    // hex8 locks visibly at K/G = 100, fine enough that the mean-dilatation
    // hex8's own bending (shear-locking) error stays near 3.5%.
    let mesh = cylinder(RADIUS, LENGTH, 4, 2, 48);
    // Small force: deflection ~1e-4 L, so the finite-strain answer is linear.
    let force = 1e-4 * 3.0 * m.youngs_modulus() * std::f64::consts::PI / 4.0 * RADIUS.powi(4)
        / LENGTH.powi(2);
    let section = section_properties(&mesh);
    let tip = nodal_areas(&mesh, "tip");
    let tip_area: f64 = tip.iter().map(|(_, a)| a).sum();
    let loads: Vec<(usize, f64)> = tip
        .iter()
        .map(|&(n, a)| (3 * n, force * a / tip_area))
        .collect();
    let mut bc: Vec<_> = (0..3)
        .flat_map(|c| prescribe(&mesh.node_sets["base"], c, 0.0))
        .collect();
    bc.sort_by_key(|p| p.dof);
    let mut p = Problem::new(mesh, m, formulation, bc, &loads);
    // The problem is linear at this load: 1e-7 of the force is ample for 5%.
    let newton = NewtonSettings {
        force_tolerance: 1e-7,
        ..NewtonSettings::default()
    };
    solve(
        &mut p,
        newton,
        IncrementSettings {
            initial_step: 1.0,
            ..Default::default()
        },
    );
    let u = p.displacement();
    let delta = tip.iter().map(|&(n, a)| u[3 * n] * a).sum::<f64>() / tip_area;
    (delta, timoshenko(&m, force, section))
}

#[test]
fn mean_dilatation_hex8_does_not_lock_where_the_displacement_hex8_does() {
    for bulk_ratio in [100.0, 1000.0] {
        let (md, reference) = tip_deflection(Formulation::MeanDilatation, bulk_ratio);
        let (plain, _) = tip_deflection(Formulation::Displacement, bulk_ratio);
        let md_err = (md - reference) / reference;
        let plain_stiffening = reference / plain - 1.0;
        eprintln!(
            "K/G = {bulk_ratio}: Timoshenko {reference:.5e} mm, mean dilatation {md:.5e} ({:+.2}%), \
             plain hex8 {plain:.5e} ({:.1}% too stiff)",
            100.0 * md_err,
            100.0 * plain_stiffening
        );
        // Required: within 5% of Timoshenko ...
        assert!(
            md_err.abs() < 0.05,
            "mean dilatation off by {:.2}%",
            100.0 * md_err
        );
        // ... on a mesh where the plain displacement hex8 is > 20% too stiff.
        assert!(
            plain_stiffening > 0.20,
            "plain hex8 only {:.1}% too stiff",
            100.0 * plain_stiffening
        );
    }
}

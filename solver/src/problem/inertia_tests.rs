//! Backward-Euler inertia with mass-proportional damping: the dissipated
//! energy of a known motion, and the tangent against finite differences.

use crate::element::solid::Formulation;
use crate::material::NeoHooke;
use crate::mesh::block;
use crate::nonlinear::IncrementalSystem;
use crate::problem::{prescribe, Problem};

const DENSITY: f64 = 1e-3;
const ALPHA: f64 = 50.0;
/// Seconds per unit load factor.
const T: f64 = 2.0;

/// A unit cube of 2 x 2 x 2 elements whose every node is driven 0.3 mm in y
/// (a rigid translation at 0.15 mm/s): with the damping reference at rest
/// the relative speed is w = 0.15 and the damping force alpha m w acts from
/// the first increment on; its trapezoidal work over the 8 increments is
/// alpha m w^2 T less half of the first increment's share (the force
/// starts from zero at rest): 15/16 of it. With the reference moving
/// along, nothing. Kinetic energy m w^2 / 2, and backward Euler's own
/// dissipation (the inertial work not stored) that of the start, m w^2 / 2.
#[test]
fn damping_dissipates_alpha_m_w2_t_for_a_drift_against_the_reference() {
    for (reference_moves, expected) in [(false, 15.0 / 16.0), (true, 0.0)] {
        let mesh = block([0.0; 3], [1.0; 3], [2, 2, 2]);
        let all: Vec<usize> = (0..mesh.n_nodes()).collect();
        let mut bc: Vec<_> = prescribe(&all, 1, 0.3).collect();
        bc.extend(prescribe(&all, 0, 0.0));
        bc.extend(prescribe(&all, 2, 0.0));
        bc.sort_by_key(|p| p.dof);
        let mut reference = vec![0.0; mesh.n_dofs()];
        if reference_moves {
            all.iter().for_each(|&n| reference[3 * n + 1] = 0.3);
        }
        let mut p = Problem::new(mesh, NeoHooke::PDMS, Formulation::MeanDilatation, bc, &[])
            .with_inertia(DENSITY, T)
            .with_damping(ALPHA, reference);
        let mut r = vec![];
        for i in 1..=8 {
            let lambda = i as f64 / 8.0;
            p.evaluate(lambda, &[], &mut r, None).unwrap();
            p.commit(lambda, &[]);
        }
        let (m, w) = (DENSITY * 1.0, 0.3 / T);
        let exact = expected * ALPHA * m * w * w * T;
        let got = p.inertia.as_ref().unwrap().damping_energy;
        assert!(
            (got - exact).abs() <= 1e-12 * (ALPHA * m * w * w * T),
            "{got} vs {exact}"
        );
        // Kinetic energy of the steady translation: m w^2 / 2.
        let ke = p.inertia.as_ref().unwrap().kinetic_energy;
        assert!((ke - 0.5 * m * w * w).abs() < 1e-14, "{ke}");
        let numerical = p.inertia.as_ref().unwrap().integrator_energy;
        assert!((numerical - 0.5 * m * w * w).abs() < 1e-14, "{numerical}");
    }
}

/// Bottom face fixed, top face pulled in z, the rest free: after one
/// committed increment (so v_n != 0), the tangent of the inertia + damping
/// + solid residual matches central differences to 1e-6 relative.
#[test]
fn inertia_and_damping_tangent_matches_finite_differences() {
    let mesh = block([0.0; 3], [1.0; 3], [1, 1, 2]);
    let bottom = mesh.node_sets["zmin"].clone();
    let top = mesh.node_sets["zmax"].clone();
    let mut bc: Vec<_> = (0..3).flat_map(|c| prescribe(&bottom, c, 0.0)).collect();
    bc.extend(prescribe(&top, 2, 0.2));
    bc.sort_by_key(|p| p.dof);
    let reference = vec![0.05; mesh.n_dofs()];
    let mut p = Problem::new(mesh, NeoHooke::PDMS, Formulation::MeanDilatation, bc, &[])
        .with_inertia(DENSITY, T)
        .with_damping(ALPHA, reference);
    let n = p.n_free();
    let u1: Vec<f64> = (0..n).map(|i| 0.01 * ((i as f64) * 0.7).sin()).collect();
    let mut r = vec![0.0; n];
    p.evaluate(0.3, &u1, &mut r, None).unwrap();
    p.commit(0.3, &u1);
    let u2: Vec<f64> = u1
        .iter()
        .enumerate()
        .map(|(i, v)| v + 0.004 * ((i as f64) * 1.3).cos())
        .collect();
    let mut k = p.new_tangent();
    p.evaluate(0.5, &u2, &mut r, Some(&mut k)).unwrap();
    let h = 1e-6;
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let mut up = u2.clone();
        let mut um = u2.clone();
        up[j] += h;
        um[j] -= h;
        p.evaluate(0.5, &up, &mut rp, None).unwrap();
        p.evaluate(0.5, &um, &mut rm, None).unwrap();
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            let kij = k.pattern.position(i, j).map_or(0.0, |q| k.values[q]);
            worst = worst.max((fd - kij).abs());
            scale = scale.max(kij.abs());
        }
    }
    assert!(
        worst <= 1e-6 * scale,
        "max |K - FD| {worst:.3e} of {scale:.3e}"
    );
}

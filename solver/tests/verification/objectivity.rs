//! Objectivity of frictional contact: the block-on-flat press and slide of
//! the Coulomb test (a 0.6 x 0.6 x 0.3 mm block pressed 0.01 mm into a flat,
//! then slid 0.1 mm, into full slip), with the whole problem (both meshes
//! and the prescribed displacements) turned by 0, 30 and 90 degrees about
//! the x axis, so that the sliding surface stands at 30 degrees or upright.
//! A law written in the current configuration (normal from the deformed
//! master, tangential gap projected on its plane, anchors in the master's
//! natural coordinates) gives the same CN, CS, contact area and slip in
//! every orientation; a frame-bound one (a fixed normal, say) does not.
//!
//! Tolerance 1e-6 relative: Newton stops at 1e-10 of the force scale, and
//! the rotated runs differ only in rounding (and in the search grid's
//! cells, which change no projection).

use super::common::{accept_all, coulomb, solve_lu, two_blocks, two_half_passes};
use spp_solver::element::solid::Formulation;
use spp_solver::material::NeoHooke;
use spp_solver::nonlinear::{Control, IncrementReport, IncrementSettings, NewtonSettings};
use spp_solver::problem::{prescribe, ContactSet, Prescribed, Problem};

/// Per slide increment: (load factor, CN, CS, area, slip).
type Rows = Vec<[f64; 5]>;

fn rotate(angle: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = angle.to_radians().sin_cos();
    [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]]
}

/// The three components of `displacement` (in the unrotated frame) on every
/// node of `nodes`, turned by `angle`.
fn prescribe_vector(nodes: &[usize], angle: f64, displacement: [f64; 3]) -> Vec<Prescribed> {
    let d = rotate(angle, displacement);
    (0..3).flat_map(|c| prescribe(nodes, c, d[c])).collect()
}

fn press_and_slide(angle: f64) -> Rows {
    let mut mesh = two_blocks(
        ([-0.5, -0.45, -0.3], [1.0, 1.5, 0.3], [8, 12, 3]),
        ([-0.3, -0.3, 0.0], [0.6, 0.6, 0.3], [5, 5, 2]),
    );
    mesh.nodes.iter_mut().for_each(|x| *x = rotate(angle, *x));
    let m = NeoHooke::PDMS;
    let (base, top) = (
        mesh.node_sets["zmin0"].clone(),
        mesh.node_sets["zmax1"].clone(),
    );
    let mut bc: Vec<Prescribed> = (0..3).flat_map(|c| prescribe(&base, c, 0.0)).collect();
    bc.extend(prescribe_vector(&top, angle, [0.0, 0.0, -0.01]));
    bc.sort_by_key(|p| p.dof);
    let eps = 50.0 * m.youngs_modulus() / 0.12;
    let contact = ContactSet::new(
        coulomb(eps, eps, 0.4),
        two_half_passes(&mesh, "zmax0", "zmin1"),
    );
    let mut p = Problem::new(mesh, m, Formulation::MeanDilatation, bc, &[]).with_contact(contact);
    let n = p.dofs().n_free();
    let newton = NewtonSettings {
        force_tolerance: 1e-10,
        energy_tolerance: 1.0,
        max_iterations: 30,
        absolute_force_tolerance: 1e-12,
        ..NewtonSettings::default()
    };
    // Fixed steps, so that every orientation stops at the same loads.
    let fixed = |step: f64| IncrementSettings {
        initial_step: step,
        max_step: step,
        growth: 1.0,
        ..Default::default()
    };
    let u = solve_lu(&mut p, vec![0.0; n], newton, fixed(0.5), &mut accept_all).u;
    p.begin_stage(&prescribe_vector(&top, angle, [0.0, 0.1, 0.0]));
    let mut rows = Rows::new();
    let mut slip = 0.0;
    let mut observe = |p: &Problem<NeoHooke>, _: &[f64], r: &IncrementReport| {
        let c = p.contact.as_ref().unwrap();
        let res = c.resultants_on(1);
        // Slip of this increment: the weighted mean of the points' slip
        // increments (relative motion against the master since the last
        // commit), summed over the increments.
        let (mut w, mut s) = (0.0, 0.0);
        for ps in &c.pairs {
            for pt in &ps.assembly.points {
                if pt.output.pressure > 0.0 {
                    let d = pt.output.slip_increment;
                    w += pt.output.weight;
                    s += pt.output.weight * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                }
            }
        }
        slip += s / w;
        rows.push([
            r.load_factor,
            res.contact_normal_force(),
            res.contact_shear_force(),
            res.area,
            slip,
        ]);
        Control::Continue
    };
    solve_lu(&mut p, u, newton, fixed(0.1), &mut observe);
    rows
}

#[test]
fn friction_is_the_same_on_a_surface_turned_by_30_and_90_degrees() {
    let reference = press_and_slide(0.0);
    let last = reference.last().unwrap();
    eprintln!(
        "objectivity: {} slide increments, at the end CN {:.6e} N, CS/CN {:.5}, area {:.4e} mm^2, slip {:.4e} mm",
        reference.len(),
        last[1],
        last[2] / last[1],
        last[3],
        last[4]
    );
    assert!(
        (last[2] / last[1] - 0.4).abs() < 0.002,
        "the slide ends in full slip"
    );
    for angle in [30.0, 90.0] {
        let rows = press_and_slide(angle);
        assert_eq!(rows.len(), reference.len(), "{angle} degrees");
        // Differences relative to each quantity's largest value over the slide.
        let scale: Vec<f64> = (0..5)
            .map(|k| reference.iter().map(|r| r[k].abs()).fold(0.0, f64::max))
            .collect();
        let mut worst: f64 = 0.0;
        for (a, b) in reference.iter().zip(&rows) {
            assert_eq!(a[0], b[0], "the same loads");
            for k in 1..5 {
                worst = worst.max((a[k] - b[k]).abs() / scale[k]);
            }
        }
        eprintln!(
            "objectivity: turned by {angle} degrees, largest relative difference {worst:.2e}"
        );
        assert!(worst < 1e-6, "{angle} degrees: {worst:.3e}");
    }
}

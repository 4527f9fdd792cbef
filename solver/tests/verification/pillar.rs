//! One SPP body: the bottom pillar on its substrate, its tip pushed 1 mm
//! sideways; global equilibrium of the reactions.

use super::common::solve;
use spp_solver::element::solid::Formulation;
use spp_solver::material::NeoHooke;
use spp_solver::mesh::{cylinder_on_block, SppGeometry};
use spp_solver::nonlinear::{IncrementSettings, NewtonSettings};
use spp_solver::problem::{prescribe, Problem};

#[test]
fn bottom_body_tip_pushed_sideways_balances_its_base_reaction() {
    let geom = SppGeometry {
        mesh_size: 0.6,
        ..SppGeometry::default()
    };
    let mesh = cylinder_on_block(&geom).unwrap();
    let base = mesh.node_sets["bottom_fixed"].clone();
    let tip = mesh.node_sets["pillar0_tip"].clone();
    let mut bc: Vec<_> = (0..3).flat_map(|c| prescribe(&base, c, 0.0)).collect();
    bc.extend(prescribe(&tip, 1, 1.0));
    bc.sort_by_key(|p| p.dof);
    let mut p = Problem::new(mesh, NeoHooke::PDMS, Formulation::MeanDilatation, bc, &[]);
    let newton = NewtonSettings {
        force_tolerance: 1e-11,
        ..NewtonSettings::default()
    };
    let sol = solve(
        &mut p,
        newton,
        IncrementSettings {
            initial_step: 0.5,
            ..Default::default()
        },
    );
    let tip_force = p.resultant(&tip);
    let base_force = p.resultant(&base);
    eprintln!(
        "tip force {tip_force:?} N, base reaction {base_force:?} N, {} increments",
        sol.increments.len()
    );
    assert!(tip_force[1] > 0.0, "pushing +y needs a +y force");
    for i in 0..3 {
        // Required: the base reaction balances the tip force to 1e-8.
        let imbalance = (tip_force[i] + base_force[i]).abs() / tip_force[1].abs();
        assert!(imbalance < 1e-8, "component {i}: imbalance {imbalance:e}");
    }
}

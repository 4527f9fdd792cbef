//! From [`SppParams`] to a [`Problem`]: the two-body mesh, the material, the
//! boundary conditions of SPEC 1 (bottom face fixed; top face driven in y
//! with u_x = u_z = 0) and the contact pairs of SPEC 3 (the two pillars'
//! lateral and tip surfaces against each other, two half passes with
//! segment integration; optionally each tip against the opposite substrate,
//! with Gauss points).

use super::params::SppParams;
use crate::contact::law::InterfaceLaw;
use crate::contact::search::SearchParams;
use crate::contact::surface::ContactSurface;
use crate::contact::{ContactPair, ContactParams, Integration};
use crate::element::solid::Formulation;
use crate::material::NeoHooke;
use crate::mesh::{spp_mesh, Face, Mesh, MeshError};
use crate::problem::{prescribe, ContactSet, Problem};

fn faces(mesh: &Mesh, names: &[&str]) -> Vec<Face> {
    names
        .iter()
        .flat_map(|n| mesh.face_sets[*n].iter().copied())
        .collect()
}

/// The contact law of a run.
pub fn interface_law(params: &SppParams) -> InterfaceLaw {
    let eps = params.penalty_factor * params.youngs_modulus() / params.geometry.mesh_size;
    InterfaceLaw {
        penalty_normal: eps,
        penalty_tangential: eps,
        friction_coefficient: params.friction_coefficient,
        shear_strength: params.shear_strength,
        adhesion: params.adhesion,
    }
}

/// Builds the problem; the load factor lambda drives u = lambda u_max.
pub fn spp_problem(params: &SppParams) -> Result<Problem<NeoHooke>, MeshError> {
    let mesh = spp_mesh(&params.geometry)?;
    let fixed = mesh.node_sets["bottom_fixed"].clone();
    let driven = mesh.node_sets["top_driven"].clone();
    let u_max = params.u_max();
    let mut bc: Vec<_> = (0..3).flat_map(|c| prescribe(&fixed, c, 0.0)).collect();
    bc.extend(prescribe(&driven, 0, 0.0));
    bc.extend(prescribe(&driven, 1, u_max));
    bc.extend(prescribe(&driven, 2, 0.0));
    bc.sort_by_key(|p| p.dof);

    let pillar0 = ContactSurface::from_faces(&faces(&mesh, &["pillar0_lateral", "pillar0_tip"]));
    let pillar1 = ContactSurface::from_faces(&faces(&mesh, &["pillar1_lateral", "pillar1_tip"]));
    // Pillar against pillar: segment integration (passes the patch test).
    // The tip-substrate pairs keep Gauss points: at l_z = 1 the tips rest on
    // nodally matched substrate faces from the start, where the segment
    // clip's kinks stall Newton (contact::segments).
    let mut pairs = vec![
        ContactPair::new(pillar0.clone(), pillar1.clone(), 0.5, 0, 1)
            .with_integration(Integration::Segments),
        ContactPair::new(pillar1, pillar0, 0.5, 1, 0).with_integration(Integration::Segments),
    ];
    if params.tip_contact {
        let tip0 = ContactSurface::from_faces(&faces(&mesh, &["pillar0_tip"]));
        let tip1 = ContactSurface::from_faces(&faces(&mesh, &["pillar1_tip"]));
        let sub0 = ContactSurface::from_faces(&faces(&mesh, &["substrate0_inner"]));
        let sub1 = ContactSurface::from_faces(&faces(&mesh, &["substrate1_inner"]));
        pairs.push(ContactPair::new(tip0, sub1, 1.0, 0, 1));
        pairs.push(ContactPair::new(tip1, sub0, 1.0, 1, 0));
    }
    let contact = ContactSet::new(
        ContactParams {
            law: interface_law(params),
            search: SearchParams::default(),
        },
        pairs,
    );
    let material = NeoHooke::new(params.shear_modulus, params.bulk_ratio);
    let time_per_load_factor = u_max / params.speed;
    // Damping acts on velocities relative to each body's support: the top
    // body's interior moves with the driver (+y), the bottom's rests.
    let mut reference = vec![0.0; mesh.n_dofs()];
    for (conn, &body) in mesh.elements.iter().zip(&mesh.element_body) {
        if body == 1 {
            conn.iter().for_each(|&n| reference[3 * n + 1] = u_max);
        }
    }
    Ok(
        Problem::new(mesh, material, Formulation::MeanDilatation, bc, &[])
            .with_contact(contact)
            .with_inertia(params.density, time_per_load_factor)
            .with_damping(params.damping, reference),
    )
}

//! Tests of the SPP mesh: volume, connectivity, orientation, sizes, errors.

use super::*;
use crate::mesh::quality::{
    aspect_ratio, centroid, edge_length_range, face_normal_and_area, quality,
};
use crate::mesh::weld::{count_coincident, model_size};
use std::collections::HashSet;
use std::f64::consts::PI;

fn geometry(s: f64, lx: f64, hc: f64) -> SppGeometry {
    SppGeometry {
        mesh_size: s,
        lateral_overlap: lx,
        height_of_contact: hc,
        ..SppGeometry::default()
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Elements of `body` whose centroid z satisfies `pred`.
fn elements_where(mesh: &Mesh, body: u8, pred: impl Fn(f64) -> bool) -> Vec<usize> {
    (0..mesh.n_elements())
        .filter(|&e| mesh.element_body[e] == body && pred(mesh.element_centroid(e)[2]))
        .collect()
}

#[test]
fn mesh_spp_pillar_volume_within_one_percent() {
    let g = SppGeometry::default();
    let mesh = spp_mesh(&g).unwrap();
    let exact = PI * g.radius.powi(2) * g.pillar_height;
    let top = g.top_substrate_z();
    for (body, pillar) in [
        (0, elements_where(&mesh, 0, |z| z > 0.0)),
        (1, elements_where(&mesh, 1, |z| z < top)),
    ] {
        let v: f64 = pillar.iter().map(|&e| mesh.element_volume(e)).sum();
        let err = (v - exact) / exact;
        println!(
            "body {body}: pillar volume {v:.5} mm^3, exact {exact:.5}, error {:.3}%",
            100.0 * err
        );
        // 1%: the circle is a 4n-gon (n = 8 at s = 0.3), chord error 1 - sin(x)/x = 0.64%.
        assert!(err.abs() < 0.01);
    }
    // Substrate blocks are exact boxes (1e-9 relative: rounding in the Gauss sums).
    let block: f64 = elements_where(&mesh, 0, |z| z < 0.0)
        .iter()
        .map(|&e| mesh.element_volume(e))
        .sum();
    assert!(
        (block / (15.0 * 15.0 * 9.0) - 1.0).abs() < 1e-9,
        "block {block}"
    );
}

#[test]
fn mesh_spp_no_duplicate_nodes_and_shared_junctions() {
    for s in [0.5, 0.3] {
        let g = geometry(s, 0.5, 2.8);
        let mesh = spp_mesh(&g).unwrap();
        // Weld tolerance 1e-9 x model size: far below any element (>= 0.1 mm).
        let tol = 1e-9 * model_size(&mesh.nodes);
        assert_eq!(count_coincident(&mesh.nodes, tol), 0);
        let used: HashSet<usize> = mesh.elements.iter().flatten().copied().collect();
        assert_eq!(
            used.len(),
            mesh.n_nodes(),
            "every node belongs to an element"
        );
        let top = g.top_substrate_z();
        for (body, zj, pillar_side) in [(0u8, 0.0, 1.0), (1u8, top, -1.0)] {
            let substrate: HashSet<usize> =
                elements_where(&mesh, body, |z| (z - zj) * pillar_side < 0.0)
                    .iter()
                    .flat_map(|&e| mesh.elements[e])
                    .collect();
            let pillar = elements_where(&mesh, body, |z| (z - zj) * pillar_side > 0.0);
            let junction: Vec<usize> = pillar
                .iter()
                .flat_map(|&e| mesh.elements[e])
                .filter(|&a| (mesh.nodes[a][2] - zj).abs() < tol)
                .collect();
            assert!(!junction.is_empty());
            assert!(
                junction.iter().all(|a| substrate.contains(a)),
                "body {body} junction not shared"
            );
        }
    }
}

#[test]
fn mesh_spp_jacobians_positive_over_the_sweep() {
    for s in [0.5, 0.3] {
        for lx in [1.0, 0.5] {
            for hc in [4.8, 0.8] {
                let mesh = spp_mesh(&geometry(s, lx, hc)).unwrap();
                let q = quality(&mesh);
                println!("s {s} lx {lx} hc {hc}: {q:?}");
                // Positive at every Gauss point; scaled Jacobian 0.3 is the usual acceptance floor.
                assert_eq!(q.n_inverted, 0);
                assert!(q.min_gauss_jacobian > 0.0);
                assert!(q.min_scaled_jacobian > 0.3);
            }
        }
    }
}

#[test]
fn mesh_spp_face_normals_outward_radial_and_axial() {
    let g = geometry(0.3, 0.5, 2.8);
    let mesh = spp_mesh(&g).unwrap();
    let (dx, y0, top) = (g.lateral_offset(), g.initial_offset(), g.top_substrate_z());
    let axial = [
        ("bottom_fixed", -1.0, -9.0),
        ("top_driven", 1.0, top + 9.0),
        ("substrate0_inner", 1.0, 0.0),
        ("substrate1_inner", -1.0, top),
        ("pillar0_tip", 1.0, g.pillar_height),
        ("pillar1_tip", -1.0, g.pillar_height - g.height_of_contact),
    ];
    for (name, faces) in &mesh.face_sets {
        assert!(!faces.is_empty(), "{name} empty");
        assert_eq!(mesh.node_sets[name], mesh.face_set_nodes(name));
        for f in faces {
            let (n, area) = face_normal_and_area(f, &mesh.nodes);
            let fc = centroid(&f.nodes.map(|a| mesh.nodes[a]));
            let ec = mesh.element_centroid(f.element);
            assert!(
                area > 0.0 && dot(n, [fc[0] - ec[0], fc[1] - ec[1], fc[2] - ec[2]]) > 0.0,
                "{name}"
            );
            if let Some((_, nz, z)) = axial.iter().find(|a| a.0 == name) {
                // Planar faces: normal and height exact up to rounding (1e-12).
                assert!(
                    (n[2] - nz).abs() < 1e-12 && (fc[2] - z).abs() < 1e-12,
                    "{name}"
                );
            }
        }
    }
    for (name, cx, cy) in [
        ("pillar0_lateral", -0.5 * dx, 0.0),
        ("pillar1_lateral", 0.5 * dx, y0),
    ] {
        for f in &mesh.face_sets[name] {
            let (n, _) = face_normal_and_area(f, &mesh.nodes);
            let fc = centroid(&f.nodes.map(|a| mesh.nodes[a]));
            let r = [fc[0] - cx, fc[1] - cy, 0.0];
            let radial = dot(n, r) / dot(r, r).sqrt();
            // A chord facet's normal is radial at its mid-angle, where its centroid is (1e-9: rounding).
            assert!(radial > 1.0 - 1e-9, "{name}: n.r = {radial}");
        }
    }
    // Tip + inner face = the 15 x 15 block face (1e-9: rounding).
    let total = mesh.face_set_area("pillar0_tip") + mesh.face_set_area("substrate0_inner");
    assert!((total - 225.0).abs() < 1e-9);
}

#[test]
fn mesh_spp_element_sizes_near_edges_and_in_pillars() {
    for s in [0.5, 0.3] {
        let g = geometry(s, 1.0, 2.8);
        let mesh = spp_mesh(&g).unwrap();
        // In-plane edges on the block's sides; layers in depth up to
        // DEPTH_ELEMENT_FACTOR h_max.
        let on_side =
            |p: [f64; 3]| (p[0].abs() - 7.5).abs() < 1e-9 || (p[1].abs() - 7.5).abs() < 1e-9;
        let (mut edge_max, mut depth_max) = (0.0f64, 0.0f64);
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for e in elements_where(&mesh, 0, |z| z < 0.0) {
            let x = mesh.element_coordinates(e);
            let span = |c: usize| {
                let v = x.iter().map(|p| p[c]);
                v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
            };
            depth_max = depth_max.max(span(2));
            if x.iter().any(|&p| on_side(p)) {
                edge_max = edge_max.max(span(0).min(span(1)));
            }
        }
        for e in elements_where(&mesh, 0, |z| z > 0.0) {
            let (a, b) = edge_length_range(&mesh.element_coordinates(e));
            lo = lo.min(a);
            hi = hi.max(b);
        }
        println!(
            "s {s}: largest in-plane edge at the block sides {edge_max:.4}, deepest layer \
             {depth_max:.4}, pillar edges {lo:.4} .. {hi:.4}"
        );
        // 1e-9: the grading caps sizes at h_max exactly, up to rounding.
        assert!(edge_max <= g.max_substrate_element + 1e-9);
        assert!(depth_max <= DEPTH_ELEMENT_FACTOR * g.max_substrate_element + 1e-9);
        assert!(depth_max > g.max_substrate_element, "layers grow in depth");
        // Factor 2 of s: O-grid core cells are 4b/(pi R) = 0.64 of the arc spacing.
        assert!(lo > 0.5 * s && hi < 2.0 * s);
    }
}

#[test]
fn mesh_spp_validation_errors_fire() {
    let ok = SppGeometry::default();
    let err = |g: SppGeometry| spp_mesh(&g).unwrap_err();
    let e = err(SppGeometry {
        height_of_contact: 0.0,
        ..ok
    });
    assert!(matches!(e, MeshError::NoContact { .. }) && e.to_string().contains("never touch"));
    let e = err(SppGeometry {
        lateral_overlap: -0.25,
        ..ok
    });
    assert!(matches!(e, MeshError::NoContact { lateral_overlap, .. } if lateral_overlap == -0.25));
    let e = err(SppGeometry {
        height_of_contact: 5.0,
        ..ok
    });
    assert!(matches!(e, MeshError::PillarsPierceSubstrates { .. }));
    assert!(matches!(
        err(SppGeometry {
            lateral_overlap: 1.2,
            ..ok
        }),
        MeshError::LateralOverlapTooLarge { .. }
    ));
    assert!(matches!(
        err(SppGeometry {
            mesh_size: 0.0,
            ..ok
        }),
        MeshError::NonPositiveMeshSize { .. }
    ));
    assert!(matches!(
        err(SppGeometry {
            mesh_size: 2.0,
            ..ok
        }),
        MeshError::MeshSizeTooLarge { .. }
    ));
    assert!(matches!(
        err(SppGeometry {
            substrate_width: 5.0,
            ..ok
        }),
        MeshError::SubstrateTooSmall { .. }
    ));
    assert!(matches!(
        err(SppGeometry { radius: -1.0, ..ok }),
        MeshError::InvalidDimension { name: "radius", .. }
    ));
    assert!(matches!(
        err(SppGeometry {
            initial_offset_y: Some(-1.0),
            ..ok
        }),
        MeshError::InitialOverlap { .. }
    ));
    // l_z = 1 (tips reach the opposite substrate) is valid.
    assert!(spp_mesh(&SppGeometry {
        height_of_contact: 4.8,
        ..ok
    })
    .is_ok());
}

#[test]
fn mesh_spp_counts_by_mesh_size() {
    let mut last = 0;
    for s in [0.5, 0.4, 0.3, 0.2] {
        let g = geometry(s, 1.0, 2.8);
        let d = g.validate().unwrap();
        let mesh = spp_mesh(&g).unwrap();
        println!(
            "s {s}: n_core {} n_ring {} a {} layers {}: {} nodes, {} elements, {} dofs",
            d.n_core,
            d.n_ring,
            d.square_half,
            d.n_pillar_layers,
            mesh.n_nodes(),
            mesh.n_elements(),
            mesh.n_dofs()
        );
        assert!(mesh.n_nodes() > last);
        last = mesh.n_nodes();
        // The top body is a mirror image: same volume up to rounding (1e-12 relative).
        assert!((mesh.volume_of_body(0) / mesh.volume_of_body(1) - 1.0).abs() < 1e-12);
        let worst = (0..mesh.n_elements())
            .map(|e| (aspect_ratio(&mesh.element_coordinates(e)), e))
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
        println!(
            "  worst aspect ratio {:.3} at {:?}",
            worst.0,
            mesh.element_centroid(worst.1)
        );
    }
}

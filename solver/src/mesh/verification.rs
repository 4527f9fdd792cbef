//! Meshes for verification problems (`SPEC.md` section 7). Units: mm.
//!
//! - [`block`]: a structured box, sets `xmin`, `xmax`, `ymin`, `ymax`,
//!   `zmin`, `zmax` (uniaxial stretch, patch tests).
//! - [`cylinder`]: an O-grid cylinder along z, z in [0, length], the same
//!   disc as the SPP pillars; sets `base`, `tip`, `lateral` (Timoshenko beam).
//! - [`cylinder_on_block`]: one SPP body alone, axis at x = y = 0, the
//!   sets of body 0 of [`spp_mesh`](super::spp_mesh).
//! - [`crossed_cylinders`]: two cylinder segments at right angles for the
//!   Hertz test (equivalent to a sphere of radius R on a flat). Body 0 has its
//!   axis along x at z = -R, so its top line touches z = 0 at the origin; it
//!   spans theta in [-alpha, alpha] about the top (y = R sin theta), x in
//!   [-w/2, w/2], and reaches down from the curved surface to the flat base
//!   z = -d (vertical lines of nodes, so the base is one plane that can be
//!   clamped or driven rigidly). Body 1 is body 0 turned 90 degrees about z
//!   (axis along y) and mirrored z -> gap - z: the map (x, y, z) ->
//!   (y, x, gap - z), its lowest point at z = gap. Sets `contact0`,
//!   `contact1` (curved surfaces), `base0`, `base1` (flat faces z = -d and
//!   z = gap + d). Grading is geometric, finest at the contact point.
//!   [`Symmetry`] keeps half (x >= 0) or a quarter (x >= 0, y >= 0) of both
//!   bodies; because the map swaps x and y, the kept parts of the two bodies
//!   face each other, so symmetry rollers on x = 0 (and y = 0) close the
//!   model.

use super::body::{extrude, face};
use super::grading::{one_sided_graded, symmetric_graded, uniform};
use super::section::disc_section;
use super::spp::{spp_body, MeshError, SppGeometry};
use super::Mesh;

/// A structured box from `origin` with edge lengths `size`, `divisions`
/// elements per direction. Face and node sets `xmin` ... `zmax`.
///
/// # Panics
/// If a size is not positive or a division count is zero.
pub fn block(origin: [f64; 3], size: [f64; 3], divisions: [usize; 3]) -> Mesh {
    assert!(size.iter().all(|&l| l > 0.0) && divisions.iter().all(|&n| n > 0));
    let [nx, ny, nz] = divisions;
    let id = |i: usize, j: usize, k: usize| (k * (ny + 1) + j) * (nx + 1) + i;
    let mut mesh = Mesh::default();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                let f = [
                    i as f64 / nx as f64,
                    j as f64 / ny as f64,
                    k as f64 / nz as f64,
                ];
                mesh.nodes
                    .push([0, 1, 2].map(|d| origin[d] + size[d] * f[d]));
            }
        }
    }
    let mut sets: [Vec<usize>; 6] = Default::default();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let e = mesh.elements.len();
                mesh.elements.push([
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ]);
                let on = [
                    i == 0,
                    i == nx - 1,
                    j == 0,
                    j == ny - 1,
                    k == 0,
                    k == nz - 1,
                ];
                for (s, &b) in on.iter().enumerate() {
                    if b {
                        sets[s].push(e);
                    }
                }
            }
        }
    }
    mesh.element_body = vec![0; mesh.elements.len()];
    // Local faces: xi- = 5, xi+ = 3, eta- = 2, eta+ = 4, zeta- = 0, zeta+ = 1.
    let names = [
        ("xmin", 5),
        ("xmax", 3),
        ("ymin", 2),
        ("ymax", 4),
        ("zmin", 0),
        ("zmax", 1),
    ];
    for (s, (name, local)) in names.iter().enumerate() {
        let faces = sets[s].iter().map(|&e| face(&mesh, e, *local)).collect();
        mesh.face_sets.insert(name.to_string(), faces);
    }
    mesh.node_sets_from_face_sets();
    mesh
}

/// An O-grid cylinder of `radius` along z from 0 to `length`: core
/// `n_core` x `n_core`, ring `n_ring` radial divisions (4 `n_core` elements
/// around), `n_axial` uniform layers. Sets `base`, `tip`, `lateral`.
///
/// # Panics
/// If a dimension is not positive or a count is zero (n_core needs >= 2).
pub fn cylinder(radius: f64, length: f64, n_core: usize, n_ring: usize, n_axial: usize) -> Mesh {
    assert!(radius > 0.0 && length > 0.0 && n_core >= 2 && n_ring >= 1 && n_axial >= 1);
    let sec = disc_section(radius, n_core, n_ring);
    let mut mesh = extrude(&sec, &[0.0], &uniform(length, n_axial));
    mesh.rename_face_sets(&[("base", "base"), ("tip", "tip"), ("lateral", "lateral")]);
    mesh.node_sets_from_face_sets();
    mesh
}

/// One SPP body (pillar on its substrate block) with its axis at x = y = 0;
/// only the body dimensions and mesh sizes of `geom` are used. Sets
/// `bottom_fixed`, `substrate0_inner`, `pillar0_tip`, `pillar0_lateral`.
pub fn cylinder_on_block(geom: &SppGeometry) -> Result<Mesh, MeshError> {
    spp_body(geom)
}

/// Which part of the crossed cylinders is meshed (global coordinates).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Symmetry {
    /// Both segments whole.
    #[default]
    Full,
    /// x >= 0 of both bodies (symmetry plane x = 0: normal load, or a
    /// tangential load along y).
    Half,
    /// x >= 0 and y >= 0 of both bodies (planes x = 0 and y = 0: normal
    /// load only).
    Quarter,
}

/// Shape and divisions of each segment of [`crossed_cylinders`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderSegment {
    /// alpha: the segment spans theta in [-alpha, alpha] about the top (rad).
    pub half_angle: f64,
    /// w: extent along the cylinder axis, [-w/2, w/2] (mm).
    pub axial_length: f64,
    /// d: depth of the flat base below the contact point (mm);
    /// must exceed the sag R (1 - cos alpha).
    pub depth: f64,
    /// Elements around (over 2 alpha), along the axis (over w), and through
    /// the depth; a half or quarter model keeps half of the first two.
    pub n_theta: usize,
    pub n_axial: usize,
    pub n_depth: usize,
    /// Size ratio of neighbouring elements, away from the contact point.
    pub grading: f64,
    /// Part of the pair that is meshed.
    pub symmetry: Symmetry,
}

impl Default for CylinderSegment {
    /// For R = 1.5: a 1.44 x 1.5 mm footprint, 0.75 mm deep, elements of
    /// about 0.055 mm at the contact point (Hertz radius ~0.1-0.3 mm).
    fn default() -> Self {
        CylinderSegment {
            half_angle: 0.5,
            axial_length: 1.5,
            depth: 0.75,
            n_theta: 16,
            n_axial: 16,
            n_depth: 8,
            grading: 1.15,
            symmetry: Symmetry::Full,
        }
    }
}

/// Body 0's segment; `half_axial` keeps x >= 0, `half_around` keeps
/// theta >= 0 (y >= 0).
fn segment(radius: f64, seg: &CylinderSegment, half_axial: bool, half_around: bool) -> Mesh {
    let (r, a) = (radius, seg.half_angle);
    assert!(r > 0.0 && a > 0.0 && a < std::f64::consts::FRAC_PI_2);
    assert!(seg.depth > r * (1.0 - a.cos()), "depth must exceed the sag");
    let fractions = |n: usize, half: bool| {
        let f = symmetric_graded(n, seg.grading);
        if half {
            f.into_iter().filter(|&v| v >= 0.0).collect()
        } else {
            f
        }
    };
    let xs = fractions(seg.n_axial, half_axial);
    let ts = fractions(seg.n_theta, half_around);
    // mu = 0 on the curved surface (finest), 1 on the base; levels base -> surface.
    let mu: Vec<f64> = one_sided_graded(seg.n_depth, seg.grading)
        .into_iter()
        .rev()
        .collect();
    let (nx, nt) = (xs.len(), ts.len());
    let mut mesh = Mesh::default();
    for &m in &mu {
        for &t in &ts {
            for &x in &xs {
                let th = a * t;
                let z_surface = -r + r * th.cos();
                let z = z_surface + m * (-seg.depth - z_surface);
                mesh.nodes
                    .push([0.5 * seg.axial_length * x, r * th.sin(), z]);
            }
        }
    }
    let id = |i: usize, j: usize, k: usize| (k * nt + j) * nx + i;
    let (mut base, mut contact) = (Vec::new(), Vec::new());
    for k in 0..mu.len() - 1 {
        for j in 0..nt - 1 {
            for i in 0..nx - 1 {
                let e = mesh.elements.len();
                mesh.elements.push([
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ]);
                if k == 0 {
                    base.push(e);
                }
                if k == mu.len() - 2 {
                    contact.push(e);
                }
            }
        }
    }
    mesh.element_body = vec![0; mesh.elements.len()];
    let faces = |list: &[usize], l: u8| list.iter().map(|&e| face(&mesh, e, l)).collect();
    let (b, c) = (faces(&base, 0), faces(&contact, 1));
    mesh.face_sets.insert("base0".into(), b);
    mesh.face_sets.insert("contact0".into(), c);
    mesh
}

/// Two crossed cylinder segments of `radius`, the top one lifted to `gap`
/// above the bottom one (see the module docs). Node sets as the face sets.
pub fn crossed_cylinders(radius: f64, gap: f64, seg: &CylinderSegment) -> Mesh {
    // Body 1's template half around becomes its global x >= 0 under the
    // swap of x and y.
    let (half_x, half_y) = match seg.symmetry {
        Symmetry::Full => (false, false),
        Symmetry::Half => (true, false),
        Symmetry::Quarter => (true, true),
    };
    let mut bottom = segment(radius, seg, half_x, half_y);
    let mut top = segment(radius, seg, half_y, half_x);
    // A swap of two axes and a mirror: orientation is preserved.
    top.transform(|p| [p[1], p[0], gap - p[2]], false);
    top.element_body.iter_mut().for_each(|b| *b = 1);
    top.face_sets = std::mem::take(&mut top.face_sets)
        .into_iter()
        .map(|(k, v)| (k.replace('0', "1"), v))
        .collect();
    bottom.append(top);
    bottom.node_sets_from_face_sets();
    bottom
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::quality::{centroid, face_normal_and_area, quality};
    use crate::mesh::weld::{count_coincident, model_size};
    use std::f64::consts::PI;

    /// Every face of every set has its normal pointing from the element
    /// centroid to the face centroid; returns the unit normals.
    fn outward_normals(mesh: &Mesh, name: &str) -> Vec<[f64; 3]> {
        mesh.face_sets[name]
            .iter()
            .map(|f| {
                let (n, _) = face_normal_and_area(f, &mesh.nodes);
                let fc = centroid(&f.nodes.map(|a| mesh.nodes[a]));
                let ec = mesh.element_centroid(f.element);
                let d: f64 = (0..3).map(|k| n[k] * (fc[k] - ec[k])).sum();
                assert!(d > 0.0, "{name}: inward normal");
                n
            })
            .collect()
    }

    #[test]
    fn mesh_block_volume_sets_and_normals() {
        let m = block([1.0, -2.0, 0.5], [2.0, 3.0, 4.0], [2, 3, 4]);
        assert_eq!((m.n_nodes(), m.n_elements()), (60, 24));
        // A box: volume and quality exact up to rounding (1e-12).
        assert!((m.volume_of_body(0) - 24.0).abs() < 1e-12);
        let q = quality(&m);
        assert!(q.n_inverted == 0 && (q.min_scaled_jacobian - 1.0).abs() < 1e-12);
        let expect = [
            ("xmin", [-1.0, 0.0, 0.0], 12.0),
            ("xmax", [1.0, 0.0, 0.0], 12.0),
            ("ymin", [0.0, -1.0, 0.0], 8.0),
            ("ymax", [0.0, 1.0, 0.0], 8.0),
            ("zmin", [0.0, 0.0, -1.0], 6.0),
            ("zmax", [0.0, 0.0, 1.0], 6.0),
        ];
        for (name, normal, area) in expect {
            for n in outward_normals(&m, name) {
                assert!((0..3).all(|k| (n[k] - normal[k]).abs() < 1e-12), "{name}");
            }
            assert!((m.face_set_area(name) - area).abs() < 1e-12, "{name}");
        }
        assert_eq!(m.node_sets["zmax"].len(), 12);
    }

    #[test]
    fn mesh_cylinder_volume_quality_and_sets() {
        let (r, l) = (1.5, 4.8);
        let m = cylinder(r, l, 8, 2, 16);
        let q = quality(&m);
        println!(
            "cylinder: {} nodes, {} elements, {q:?}",
            m.n_nodes(),
            m.n_elements()
        );
        // Scaled Jacobian floor 0.3 (acceptance); positive at every Gauss point.
        assert!(q.n_inverted == 0 && q.min_gauss_jacobian > 0.0 && q.min_scaled_jacobian > 0.3);
        // Exact volume of the extruded 32-gon (1e-10: rounding).
        let polygon = 16.0 * r * r * (2.0 * PI / 32.0).sin();
        assert!((m.volume_of_body(0) - polygon * l).abs() < 1e-10);
        assert_eq!(count_coincident(&m.nodes, 1e-9 * model_size(&m.nodes)), 0);
        // Planar end faces: normals exact up to rounding (1e-12).
        assert!(outward_normals(&m, "base")
            .iter()
            .all(|n| (n[2] + 1.0).abs() < 1e-12));
        assert!(outward_normals(&m, "tip")
            .iter()
            .all(|n| (n[2] - 1.0).abs() < 1e-12));
        assert_eq!(m.face_sets["lateral"].len(), 32 * 16);
        for f in &m.face_sets["lateral"] {
            let (n, _) = face_normal_and_area(f, &m.nodes);
            let c = centroid(&f.nodes.map(|a| m.nodes[a]));
            let rad = (n[0] * c[0] + n[1] * c[1]) / c[0].hypot(c[1]);
            // Chord facets: normal radial at the centroid (1e-9: rounding).
            assert!(rad > 1.0 - 1e-9);
        }
    }

    #[test]
    fn mesh_cylinder_on_block_has_body_zero_sets() {
        let g = SppGeometry {
            mesh_size: 0.5,
            ..SppGeometry::default()
        };
        let m = cylinder_on_block(&g).unwrap();
        for name in [
            "bottom_fixed",
            "substrate0_inner",
            "pillar0_tip",
            "pillar0_lateral",
        ] {
            assert!(!m.face_sets[name].is_empty() && !m.node_sets[name].is_empty());
            outward_normals(&m, name);
        }
        let q = quality(&m);
        assert!(q.n_inverted == 0 && q.min_scaled_jacobian > 0.3);
        // Tip face z = L (exact, 1e-12).
        assert!(m.node_sets["pillar0_tip"]
            .iter()
            .all(|&a| (m.nodes[a][2] - 4.8).abs() < 1e-12));
    }

    #[test]
    fn mesh_crossed_cylinders_geometry_quality_and_sets() {
        let (r, gap) = (1.5, 0.01);
        let seg = CylinderSegment::default();
        let m = crossed_cylinders(r, gap, &seg);
        let q = quality(&m);
        println!(
            "crossed cylinders: {} nodes, {} elements, {q:?}",
            m.n_nodes(),
            m.n_elements()
        );
        assert!(q.n_inverted == 0 && q.min_gauss_jacobian > 0.0 && q.min_scaled_jacobian > 0.3);
        // Highest point of body 0 and lowest of body 1 (exact up to rounding, 1e-12).
        let z = |set: &str| {
            m.node_sets[set]
                .iter()
                .map(|&a| m.nodes[a][2])
                .collect::<Vec<_>>()
        };
        let top0 = z("contact0").into_iter().fold(f64::MIN, f64::max);
        let low1 = z("contact1").into_iter().fold(f64::MAX, f64::min);
        assert!(top0.abs() < 1e-12 && (low1 - gap).abs() < 1e-12);
        assert!(z("base0").iter().all(|v| (v + seg.depth).abs() < 1e-12));
        assert!(z("base1")
            .iter()
            .all(|v| (v - gap - seg.depth).abs() < 1e-12));
        // Contact normals: radial from each axis (body 0 axis along x at z = -R,
        // body 1 along y at z = gap + R); chord facets, so 1e-3.
        for (name, axis_z, drop) in [("contact0", -r, 0), ("contact1", gap + r, 1)] {
            for (f, n) in m.face_sets[name].iter().zip(outward_normals(&m, name)) {
                let c = centroid(&f.nodes.map(|a| m.nodes[a]));
                let mut d = [c[0], c[1], c[2] - axis_z];
                d[drop] = 0.0;
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let rad = (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / len;
                assert!(rad > 1.0 - 1e-3, "{name}: {rad}");
            }
        }
        assert!(outward_normals(&m, "base0")
            .iter()
            .all(|n| (n[2] + 1.0).abs() < 1e-12));
        assert!(outward_normals(&m, "base1")
            .iter()
            .all(|n| (n[2] - 1.0).abs() < 1e-12));
        // Finest element at the contact point: about 0.055 mm, graded 1.15.
        let e0 = (0..m.n_elements())
            .filter(|&e| m.element_body[e] == 0)
            .min_by(|&a, &b| m.element_volume(a).total_cmp(&m.element_volume(b)))
            .unwrap();
        let c = m.element_centroid(e0);
        assert!(
            c[0].abs() < 0.06 && c[1].abs() < 0.06 && c[2] > -0.06,
            "finest at {c:?}"
        );
    }

    #[test]
    fn mesh_crossed_cylinders_half_and_quarter_keep_the_facing_parts() {
        let (r, gap) = (1.5, 0.01);
        let full = crossed_cylinders(r, gap, &CylinderSegment::default());
        for (symmetry, parts) in [(Symmetry::Half, 2.0), (Symmetry::Quarter, 4.0)] {
            let seg = CylinderSegment {
                symmetry,
                ..CylinderSegment::default()
            };
            let m = crossed_cylinders(r, gap, &seg);
            let q = quality(&m);
            assert!(
                q.n_inverted == 0 && q.min_scaled_jacobian > 0.3,
                "{symmetry:?}"
            );
            // Mirror halves of a symmetric grading: volumes exact up to rounding (1e-12).
            for b in 0..2 {
                let v = m.volume_of_body(b) * parts;
                assert!(
                    (v - full.volume_of_body(b)).abs() < 1e-12,
                    "{symmetry:?} body {b}"
                );
            }
            // Both bodies on the kept side, and each reaches the symmetry planes.
            let quarter = symmetry == Symmetry::Quarter;
            assert!(m
                .nodes
                .iter()
                .all(|p| p[0] >= 0.0 && (!quarter || p[1] >= 0.0)));
            for name in ["contact0", "contact1"] {
                let nodes = &m.node_sets[name];
                assert!(nodes.iter().any(|&a| m.nodes[a][0] == 0.0));
                assert!(!quarter || nodes.iter().any(|&a| m.nodes[a][1] == 0.0));
                // The contact point (origin, and z = gap above) is a node.
                let z0 = if name == "contact0" { 0.0 } else { gap };
                assert!(nodes.iter().any(|&a| {
                    let p = m.nodes[a];
                    p[0] == 0.0 && p[1].abs() < 1e-15 && (p[2] - z0).abs() < 1e-15
                }));
                outward_normals(&m, name);
            }
            assert!(outward_normals(&m, "base1")
                .iter()
                .all(|n| (n[2] - 1.0).abs() < 1e-12));
        }
    }
}

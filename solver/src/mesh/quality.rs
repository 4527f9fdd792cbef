//! Element quality and geometric queries on a [`Mesh`].
//!
//! - Scaled Jacobian at a corner: det[e1, e2, e3] of the three unit edge
//!   vectors leaving the corner in the (xi, eta, zeta) order; 1 for a cube,
//!   <= 0 for an inverted corner. The element value is the minimum over its
//!   8 corners, the mesh value the minimum over elements.
//! - Aspect ratio: longest over shortest of the 12 edges of an element.
//! - Gauss Jacobian: det(dx/dxi) at the 2x2x2 Gauss points.
//! - Face area vector of a bilinear quad: (x2 - x0) x (x3 - x1) / 2, exact.
//!
//! Lengths in mm, areas in mm^2, volumes in mm^3.

use super::{Face, Mesh};
use crate::element::hex8::{det3, gauss_2x2x2, jacobian, shape_gradients};

/// Corner neighbours (along xi, eta, zeta, signs folded in) of each node.
const CORNER_EDGES: [[usize; 3]; 8] = [
    [1, 3, 4],
    [2, 0, 5],
    [3, 1, 6],
    [0, 2, 7],
    [7, 5, 0],
    [4, 6, 1],
    [5, 7, 2],
    [6, 4, 3],
];

/// The 12 edges of a hex8.
pub const HEX_EDGES: [[usize; 2]; 12] = [
    [0, 1],
    [1, 2],
    [2, 3],
    [3, 0],
    [4, 5],
    [5, 6],
    [6, 7],
    [7, 4],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// Summary of the quality of all elements of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshQuality {
    /// Minimum over elements and corners of the scaled Jacobian.
    pub min_scaled_jacobian: f64,
    /// Largest longest/shortest edge ratio of an element.
    pub max_aspect_ratio: f64,
    /// Smallest Jacobian determinant at a 2x2x2 Gauss point (mm^3).
    pub min_gauss_jacobian: f64,
    /// Elements with a non-positive Jacobian at some Gauss point.
    pub n_inverted: usize,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Minimum scaled Jacobian over the 8 corners of the element with nodes `x`.
pub fn scaled_jacobian(x: &[[f64; 3]; 8]) -> f64 {
    let mut min = f64::INFINITY;
    for (a, nb) in CORNER_EDGES.iter().enumerate() {
        let e = nb.map(|b| {
            let d = sub(x[b], x[a]);
            let l = norm(d);
            [d[0] / l, d[1] / l, d[2] / l]
        });
        let m = [
            [e[0][0], e[1][0], e[2][0]],
            [e[0][1], e[1][1], e[2][1]],
            [e[0][2], e[1][2], e[2][2]],
        ];
        min = min.min(det3(&m));
    }
    min
}

/// Longest over shortest edge.
pub fn aspect_ratio(x: &[[f64; 3]; 8]) -> f64 {
    let (lo, hi) = edge_length_range(x);
    hi / lo
}

/// Shortest and longest edge of an element (mm).
pub fn edge_length_range(x: &[[f64; 3]; 8]) -> (f64, f64) {
    HEX_EDGES
        .iter()
        .map(|e| norm(sub(x[e[1]], x[e[0]])))
        .fold((f64::INFINITY, 0.0), |(lo, hi), l| (lo.min(l), hi.max(l)))
}

/// Jacobian determinants at the 2x2x2 Gauss points.
pub fn gauss_jacobians(x: &[[f64; 3]; 8]) -> [f64; 8] {
    gauss_2x2x2().map(|(xi, _)| det3(&jacobian(x, &shape_gradients(xi))))
}

/// Quality summary of every element of `mesh`.
pub fn quality(mesh: &Mesh) -> MeshQuality {
    let mut q = MeshQuality {
        min_scaled_jacobian: f64::INFINITY,
        max_aspect_ratio: 0.0,
        min_gauss_jacobian: f64::INFINITY,
        n_inverted: 0,
    };
    for e in 0..mesh.n_elements() {
        let x = mesh.element_coordinates(e);
        q.min_scaled_jacobian = q.min_scaled_jacobian.min(scaled_jacobian(&x));
        q.max_aspect_ratio = q.max_aspect_ratio.max(aspect_ratio(&x));
        let gmin = gauss_jacobians(&x)
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        q.min_gauss_jacobian = q.min_gauss_jacobian.min(gmin);
        if gmin <= 0.0 {
            q.n_inverted += 1;
        }
    }
    q
}

/// Unit outward normal (right-hand rule on the face node order) and area of
/// a bilinear quad face with node coordinates from `nodes`.
pub fn face_normal_and_area(face: &Face, nodes: &[[f64; 3]]) -> ([f64; 3], f64) {
    let x = face.nodes.map(|a| nodes[a]);
    let c = cross(sub(x[2], x[0]), sub(x[3], x[1]));
    let twice = norm(c);
    ([c[0] / twice, c[1] / twice, c[2] / twice], 0.5 * twice)
}

impl Mesh {
    /// Coordinates of the 8 nodes of element `e`.
    pub fn element_coordinates(&self, e: usize) -> [[f64; 3]; 8] {
        self.elements[e].map(|a| self.nodes[a])
    }

    /// Mean of the 8 node coordinates of element `e`.
    pub fn element_centroid(&self, e: usize) -> [f64; 3] {
        centroid(&self.elements[e].map(|a| self.nodes[a]))
    }

    /// Volume of element `e` by the 2x2x2 Gauss rule (exact for a trilinear map).
    pub fn element_volume(&self, e: usize) -> f64 {
        gauss_jacobians(&self.element_coordinates(e)).iter().sum()
    }

    /// Volume of all elements of body `body` (mm^3).
    pub fn volume_of_body(&self, body: u8) -> f64 {
        (0..self.n_elements())
            .filter(|&e| self.element_body[e] == body)
            .map(|e| self.element_volume(e))
            .sum()
    }

    /// Sorted unique nodes of the faces of face set `name` (empty if unknown).
    pub fn face_set_nodes(&self, name: &str) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .face_sets
            .get(name)
            .map(|fs| fs.iter().flat_map(|f| f.nodes).collect())
            .unwrap_or_default();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Total area of face set `name` (mm^2).
    pub fn face_set_area(&self, name: &str) -> f64 {
        self.face_sets
            .get(name)
            .map(|fs| {
                fs.iter()
                    .map(|f| face_normal_and_area(f, &self.nodes).1)
                    .sum()
            })
            .unwrap_or(0.0)
    }
}

/// Mean of a few points.
pub fn centroid<const N: usize>(x: &[[f64; 3]; N]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for p in x {
        for d in 0..3 {
            c[d] += p[d] / N as f64;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::hex8::NODE_XI;

    #[test]
    fn mesh_quality_of_a_cube_a_box_and_an_inverted_brick() {
        let cube = NODE_XI.map(|c| [c[0], c[1], c[2]]);
        // Exact values for a cube (1e-14: rounding only).
        assert!((scaled_jacobian(&cube) - 1.0).abs() < 1e-14);
        assert!((aspect_ratio(&cube) - 1.0).abs() < 1e-14);
        let bx = NODE_XI.map(|c| [3.0 * c[0], c[1], c[2]]);
        assert!((aspect_ratio(&bx) - 3.0).abs() < 1e-14);
        assert!(gauss_jacobians(&bx)
            .iter()
            .all(|&j| (j - 3.0).abs() < 1e-13));
        let mut bad = cube;
        bad[6] = [-0.9, -0.9, -0.9];
        assert!(scaled_jacobian(&bad) < 0.0);
        let mesh = Mesh {
            nodes: [cube, bad].concat(),
            elements: vec![[0, 1, 2, 3, 4, 5, 6, 7], [8, 9, 10, 11, 12, 13, 14, 15]],
            element_body: vec![0, 1],
            ..Mesh::default()
        };
        let q = quality(&mesh);
        assert_eq!(q.n_inverted, 1);
        assert!((mesh.volume_of_body(0) - 8.0).abs() < 1e-13);
        let f = Face {
            element: 0,
            local: 1,
            nodes: [4, 5, 6, 7],
        };
        let (n, a) = face_normal_and_area(&f, &mesh.nodes);
        assert!((n[2] - 1.0).abs() < 1e-15 && (a - 4.0).abs() < 1e-14);
    }
}

//! Contact surfaces: bilinear quadrilateral facets at current positions and
//! the slave integration points.
//!
//! A facet with nodes x_a (a = 0..3, ordered counter-clockwise seen from
//! outside, [`crate::mesh::Face`]) is the bilinear map
//!
//!   x(xi, eta) = sum_a N_a(xi, eta) x_a,  N_a = (1 + xi_a xi)(1 + eta_a eta) / 4,
//!
//! with (xi_a, eta_a) = (-1,-1), (1,-1), (1,1), (-1,1). Tangents are
//! a_1 = dx/dxi, a_2 = dx/deta, the twist a_12 = d2x/dxi deta is constant and
//! d2x/dxi2 = d2x/deta2 = 0. The node order makes a_1 x a_2 point OUT of the
//! owning body; the unit normal is n = a_1 x a_2 / |a_1 x a_2| and the area
//! element is dA = |a_1 x a_2| dxi deta (mm^2), evaluated in the CURRENT
//! configuration.
//!
//! Slave integration points are the n x n Gauss-Legendre points of every
//! facet (default n = 2); a point's weight is w_gauss * |a_1 x a_2| at the
//! current positions, times the pair weight (1/2 in a two-half-pass pair).

use super::dual::{cross, norm, scale, Real, V3};
use crate::mesh::Face;

/// Natural coordinates of the four facet nodes.
pub const FACET_NODE_XI: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

/// A surface made of bilinear quadrilateral facets (global node numbers).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactSurface {
    /// Facet nodes, counter-clockwise seen from outside the body.
    pub faces: Vec<[usize; 4]>,
}

impl ContactSurface {
    /// The surface of a face set.
    pub fn from_faces(faces: &[Face]) -> Self {
        Self {
            faces: faces.iter().map(|f| f.nodes).collect(),
        }
    }
    pub fn n_facets(&self) -> usize {
        self.faces.len()
    }
    /// Current coordinates of the nodes of facet `f`.
    pub fn facet_coords(&self, f: usize, x: &[[f64; 3]]) -> [[f64; 3]; 4] {
        self.faces[f].map(|a| x[a])
    }
    /// Number of slave integration points with an `order` x `order` rule.
    pub fn n_points(&self, order: usize) -> usize {
        self.faces.len() * order * order
    }
    /// The slave integration point `p` of an `order` x `order` rule: facet,
    /// natural coordinates and Gauss weight (on [-1, 1]^2). Point p lies on
    /// facet p / order^2.
    pub fn integration_point(&self, p: usize, order: usize) -> (usize, [f64; 2], f64) {
        let per = order * order;
        let (g, w) = gauss_legendre(order);
        let q = p % per;
        let (i, j) = (q % order, q / order);
        (p / per, [g[i], g[j]], w[i] * w[j])
    }
}

/// Gauss-Legendre points and weights on [-1, 1], orders 1 to 4.
pub fn gauss_legendre(order: usize) -> ([f64; 4], [f64; 4]) {
    match order {
        1 => ([0.0; 4], [2.0, 0.0, 0.0, 0.0]),
        2 => {
            let g = 1.0 / 3.0_f64.sqrt();
            ([-g, g, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0])
        }
        3 => {
            let g = 0.6_f64.sqrt();
            ([-g, 0.0, g, 0.0], [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0, 0.0])
        }
        4 => {
            let a = (3.0 / 7.0 - 2.0 / 7.0 * 1.2_f64.sqrt()).sqrt();
            let b = (3.0 / 7.0 + 2.0 / 7.0 * 1.2_f64.sqrt()).sqrt();
            let wa = (18.0 + 30.0_f64.sqrt()) / 36.0;
            let wb = (18.0 - 30.0_f64.sqrt()) / 36.0;
            ([-b, -a, a, b], [wb, wa, wa, wb])
        }
        _ => panic!("Gauss order {order} not supported (1..=4)"),
    }
}

/// Bilinear shape functions N_a at (xi, eta).
pub fn facet_shape<T: Real>(xi: T, eta: T) -> [T; 4] {
    FACET_NODE_XI.map(|c| (xi * c[0] + 1.0) * (eta * c[1] + 1.0) * 0.25)
}

/// Position x(xi, eta) on a facet.
pub fn facet_point<T: Real>(x: &[V3<T>; 4], xi: T, eta: T) -> V3<T> {
    let n = facet_shape(xi, eta);
    let mut p = scale(n[0], x[0]);
    for a in 1..4 {
        for i in 0..3 {
            p[i] = p[i] + n[a] * x[a][i];
        }
    }
    p
}

/// Tangents (a_1, a_2) = (dx/dxi, dx/deta) at (xi, eta).
pub fn facet_tangents<T: Real>(x: &[V3<T>; 4], xi: T, eta: T) -> (V3<T>, V3<T>) {
    let z = T::cst(0.0);
    let (mut a1, mut a2) = ([z; 3], [z; 3]);
    for (a, c) in FACET_NODE_XI.iter().enumerate() {
        let dn_dxi = (eta * c[1] + 1.0) * (0.25 * c[0]);
        let dn_deta = (xi * c[0] + 1.0) * (0.25 * c[1]);
        for i in 0..3 {
            a1[i] = a1[i] + dn_dxi * x[a][i];
            a2[i] = a2[i] + dn_deta * x[a][i];
        }
    }
    (a1, a2)
}

/// The constant twist vector a_12 = d2x / dxi deta.
pub fn facet_twist<T: Real>(x: &[V3<T>; 4]) -> V3<T> {
    let mut t = [T::cst(0.0); 3];
    for (a, c) in FACET_NODE_XI.iter().enumerate() {
        for i in 0..3 {
            t[i] = t[i] + x[a][i] * (0.25 * c[0] * c[1]);
        }
    }
    t
}

/// Outward unit normal and area element |a_1 x a_2| at (xi, eta).
pub fn facet_normal<T: Real>(x: &[V3<T>; 4], xi: T, eta: T) -> (V3<T>, T) {
    let (a1, a2) = facet_tangents(x, xi, eta);
    let c = cross(a1, a2);
    let j = norm(c);
    (scale(T::cst(1.0) / j, c), j)
}

/// A length scale of a facet: the longer diagonal (mm).
pub fn facet_size(x: &[[f64; 3]; 4]) -> f64 {
    let d = |a: [f64; 3], b: [f64; 3]| norm(super::dual::sub(a, b));
    d(x[0], x[2]).max(d(x[1], x[3]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn warped() -> [[f64; 3]; 4] {
        [
            [0.0, 0.0, 0.0],
            [2.0, 0.1, 0.2],
            [2.2, 1.5, -0.1],
            [-0.1, 1.2, 0.3],
        ]
    }

    // Polynomial identities: exact up to rounding, tolerance 1e-14.
    #[test]
    fn facet_interpolates_nodes_and_tangents_match_differences() {
        let x = warped();
        for (a, c) in FACET_NODE_XI.iter().enumerate() {
            let p = facet_point(&x, c[0], c[1]);
            for i in 0..3 {
                assert!((p[i] - x[a][i]).abs() < 1e-14);
            }
        }
        // The bilinear map is linear in xi at fixed eta: a one-sided
        // difference over the whole interval is exact.
        let (a1, a2) = facet_tangents(&x, 0.3, -0.4);
        let d1 = super::super::dual::sub(facet_point(&x, 1.0, -0.4), facet_point(&x, -1.0, -0.4));
        let d2 = super::super::dual::sub(facet_point(&x, 0.3, 1.0), facet_point(&x, 0.3, -1.0));
        let tw = facet_twist(&x);
        let (b1, _) = facet_tangents(&x, 0.3, 0.6);
        for i in 0..3 {
            assert!((a1[i] - 0.5 * d1[i]).abs() < 1e-14);
            assert!((a2[i] - 0.5 * d2[i]).abs() < 1e-14);
            assert!((b1[i] - a1[i] - tw[i]).abs() < 1e-14);
        }
    }

    // The Gauss rules integrate 1 exactly and the 2 x 2 rule integrates the
    // (bilinear) area element of a flat quad exactly: tolerance 1e-13.
    #[test]
    fn integration_points_sum_to_the_area_with_an_outward_normal() {
        let x = [
            [0.0, 0.0, 1.0],
            [2.0, 0.0, 1.0],
            [1.5, 1.0, 1.0],
            [0.5, 1.0, 1.0],
        ];
        let s = ContactSurface {
            faces: vec![[0, 1, 2, 3]],
        };
        for order in 1..=4 {
            let area: f64 = (0..s.n_points(order))
                .map(|p| {
                    let (f, xi, w) = s.integration_point(p, order);
                    let (n, j) = facet_normal(&s.facet_coords(f, &x), xi[0], xi[1]);
                    assert!((n[2] - 1.0).abs() < 1e-14);
                    w * j
                })
                .sum();
            assert!((area - 1.5).abs() < 1e-13, "order {order}: {area}");
        }
    }
}

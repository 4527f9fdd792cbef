//! Hexahedral meshes of the single-pillar-pair (SPP) geometry and of the small
//! verification problems, with named node and face sets.
//!
//! Submodules:
//! - [`spp`]: [`SppGeometry`] (paper dimensions) and [`spp_mesh`], the
//!   two-body pillar-on-substrate mesh, with [`MeshError`] for invalid input;
//! - [`verification`]: [`block`], [`cylinder`], [`cylinder_on_block`],
//!   [`crossed_cylinders`] for verification problems;
//! - [`quality`](mod@quality): [`MeshQuality`], [`quality()`], and face
//!   and volume queries on [`Mesh`];
//! - `section`, `body`, `grading`, `weld` (crate-private): the 2-D O-grid
//!   cross-sections, their extrusion and placement, 1-D gradings, and the
//!   spatial hash that merges coincident nodes.
//!
//! Units: mm. Axes: x = lateral offset, y = sliding direction, z = vertical
//! (`SPEC.md` section 1).
//!
//! Element node order is the usual trilinear-brick order (VTK_HEXAHEDRON,
//! Abaqus C3D8): with natural coordinates (xi, eta, zeta) node 0 is
//! (-1,-1,-1), 1 (+1,-1,-1), 2 (+1,+1,-1), 3 (-1,+1,-1), 4..7 the same at
//! zeta = +1. Every element has a positive Jacobian in that order.

use std::collections::BTreeMap;

mod body;
mod grading;
pub mod quality;
mod section;
pub mod spp;
pub mod verification;
mod weld;

pub use quality::{face_normal_and_area, quality, MeshQuality};
pub use spp::{spp_mesh, MeshError, SppDiscretisation, SppGeometry};
pub use verification::{
    block, crossed_cylinders, cylinder, cylinder_on_block, CylinderSegment, Symmetry,
};
pub use weld::count_coincident;

/// Local faces of a hex8, node order counter-clockwise seen from outside, so
/// that the right-hand rule gives the outward normal. Face k corresponds to
/// Abaqus surface S(k+1): zeta-, zeta+, eta-, xi+, eta+, xi-.
pub const HEX_FACES: [[usize; 4]; 6] = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [1, 2, 6, 5],
    [2, 3, 7, 6],
    [3, 0, 4, 7],
];

/// One quadrilateral face of a hexahedron.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Face {
    /// Element index.
    pub element: usize,
    /// Local face number, an index into [`HEX_FACES`].
    pub local: u8,
    /// Global node numbers, ordered so that the right-hand rule gives the
    /// outward normal of the body.
    pub nodes: [usize; 4],
}

/// A mesh of 8-node hexahedra, possibly of several bodies.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Reference coordinates of the nodes (mm).
    pub nodes: Vec<[f64; 3]>,
    /// Element connectivity, see the module docs for the node order.
    pub elements: Vec<[usize; 8]>,
    /// Body id of each element (SPP: 0 = bottom body, 1 = top body).
    pub element_body: Vec<u8>,
    /// Named node sets, node numbers sorted and unique.
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Named face sets.
    pub face_sets: BTreeMap<String, Vec<Face>>,
}

impl Mesh {
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }
    /// Three displacement degrees of freedom per node.
    pub fn n_dofs(&self) -> usize {
        3 * self.nodes.len()
    }
}

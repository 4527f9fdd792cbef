//! Finite elements: the trilinear hexahedron and its quadrature.

pub mod hex8;
pub mod solid;

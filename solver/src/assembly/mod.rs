//! Global assembly: the dof map with prescribed dofs eliminated, the sparse
//! pattern built once per mesh, element colouring, and a parallel element
//! loop that scatters into preallocated storage without allocating.
//!
//! Unknowns are nodal displacements (mm), three per node, dof = 3 node + i.
//! The internal force vector is assembled over ALL dofs (so reactions at
//! prescribed dofs are available); the tangent over free dofs only.

mod coloring;
mod dofs;
mod global;

pub use coloring::color_elements;
pub use dofs::DofMap;
pub use global::{AssemblyError, SolidAssembler};

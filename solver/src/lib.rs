//! `spp-solver`: finite-strain contact finite elements for the single pillar
//! pair (SPP) of the soft-matter tribology paper. Pure computation: no async,
//! no files, no database. See `ARCHITECTURE.md` at the repository root.

pub mod assembly;
pub mod contact;
pub mod element;
pub mod linalg;
pub mod material;
pub mod mesh;
pub mod nonlinear;
pub mod problem;
pub mod spp;

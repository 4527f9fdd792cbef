//! `spp-solver`: finite-strain contact finite elements for the single pillar
//! pair (SPP) of the soft-matter tribology paper. Pure computation: no async,
//! no files, no database. See `ARCHITECTURE.md` at the repository root.

// Index loops mirror the index notation of the formulas (r_ai, K_aibk, ...);
// iterator chains over several arrays at once would hide it.
#![allow(clippy::needless_range_loop)]

pub mod assembly;
pub mod contact;
pub mod element;
pub mod linalg;
pub mod material;
pub mod mesh;
pub mod nonlinear;
pub mod problem;
pub mod spp;

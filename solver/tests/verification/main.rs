//! Verification of the solver core against the analytic references of
//! `SPEC.md` section 7. One test binary, one module per reference.

mod adhesion;
mod common;
mod contact_tangent;
mod convex;
mod coulomb;
mod hertz;
mod locking;
mod mindlin;
mod newton;
mod objectivity;
mod patch;
mod pillar;
mod rim;
mod shear_strength;
mod tip_contact;
mod uniaxial;

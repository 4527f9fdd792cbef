//! Contact (WIP).
pub mod dual;
pub mod kernel;
pub mod law;
pub mod projection;
pub mod search;
pub mod surface;

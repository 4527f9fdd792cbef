//! Contact (WIP).
pub mod dual;
pub mod projection;
pub mod search;
pub mod surface;

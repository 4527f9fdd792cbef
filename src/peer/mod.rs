//! Side by side with a peer code: the SPP job as an Abaqus/CalculiX input
//! deck ([`inp`]), CalculiX's printed reaction totals read back ([`dat`]),
//! the comparison of the two force histories ([`compare`]), and the
//! element check on spp's locking verification problem ([`cantilever`]).
//!
//! Units as everywhere in spp: mm, N, MPa, s (mass in t, density in t/mm^3).
//! See `docs/peers.md` for the element and contact choices and the figures.

pub mod cantilever;
pub mod compare;
pub mod dat;
pub mod inp;

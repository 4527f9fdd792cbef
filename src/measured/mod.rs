//! Measured data (SPEC 8): tribometer files ([`file`]) and the preparation
//! of force curves for comparison with simulations ([`curve`]: the paper's
//! origin alignment, resampling onto a common grid, masking of stick-slip
//! jumps).

pub mod curve;
pub mod file;

pub use curve::{prepare, PreparedCurve, RiseFit};
pub use file::{read_folder, Configuration, MeasuredError, MeasuredRun};

//! Parameters of one SPP run: the names and units of `spp simulate` and of
//! the service's sweep specs (SPEC sections 1, 2, 4).

use crate::contact::law::Adhesion;
use crate::mesh::SppGeometry;

/// PDMS density (t/mm^3), SPEC 2.
pub const PDMS_DENSITY: f64 = 9.7e-10;

/// Everything that defines one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SppParams {
    pub geometry: SppGeometry,
    /// Shear modulus G (MPa).
    pub shear_modulus: f64,
    /// K / G.
    pub bulk_ratio: f64,
    /// Coulomb friction coefficient mu.
    pub friction_coefficient: f64,
    /// Largest driver displacement (mm); `None`: 2 |y0| + 2 L, far past
    /// separation (the run stops by itself after separation).
    pub u_max: Option<f64>,
    /// Driving speed v (mm/s).
    pub speed: f64,
    /// Density (t/mm^3) for the implicit dynamics through the snap.
    pub density: f64,
    /// Mass-proportional damping alpha (1/s) of the motion relative to each
    /// body's support: damps the snap's ringing; its dissipated energy is
    /// reported (negligible while the pillars move quasi-statically). The
    /// default 1e4 is about critical (2 omega_1) for the first bending mode
    /// of an L = 4.8 pillar (818 Hz); on the coarse run it changes B and the
    /// forces at u = 8, 9, 10 mm by < 1e-4 relative (BENCHMARKS.md).
    pub damping: f64,
    /// Normal and tangential penalties as multiples of E / s (MPa/mm).
    pub penalty_factor: f64,
    /// Stop this far (mm of driver displacement) after separation.
    pub separation_margin: f64,
    /// Largest driver-displacement increment (mm).
    pub max_increment: f64,
    /// Tip-substrate contact (SPEC 6), off by default.
    pub tip_contact: bool,
    /// Adhesion (SPEC 6), off by default.
    pub adhesion: Option<Adhesion>,
    /// Interfacial shear strength tau0 (MPa), 0 by default.
    pub shear_strength: f64,
    /// Threads for assembly and factorization.
    pub threads: usize,
    /// How the Newton systems are solved.
    pub linear_solver: LinearSolverChoice,
}

/// Linear solver of the Newton systems.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LinearSolverChoice {
    /// A fresh sparse LU at every Newton iteration.
    Lu,
    /// GMRES preconditioned by a reused LU (faer's, with row exchanges) of
    /// an earlier tangent.
    LaggedLu,
    /// GMRES preconditioned by a reused LU without row exchanges on the
    /// symmetric structure ([`crate::linalg::SymmetricLu`]) of an earlier
    /// tangent.
    #[default]
    LaggedSymmetricLu,
    /// GMRES preconditioned by a reused Cholesky factorization of the
    /// symmetric part of an earlier tangent.
    LaggedCholesky,
}

/// The default largest increment of driver travel (mm); BENCHMARKS.md has
/// what halving it changes.
pub const MAX_INCREMENT: f64 = 0.2;

impl Default for SppParams {
    fn default() -> Self {
        SppParams {
            geometry: SppGeometry::default(),
            shear_modulus: 0.65,
            bulk_ratio: 100.0,
            friction_coefficient: 0.4,
            u_max: None,
            speed: 0.2,
            density: PDMS_DENSITY,
            damping: 1e4,
            penalty_factor: 20.0,
            separation_margin: 0.5,
            max_increment: MAX_INCREMENT,
            tip_contact: false,
            adhesion: None,
            shear_strength: 0.0,
            threads: 1,
            linear_solver: LinearSolverChoice::default(),
        }
    }
}

impl SppParams {
    /// The driver's travel (mm).
    pub fn u_max(&self) -> f64 {
        self.u_max.unwrap_or(
            2.0 * self.geometry.initial_offset().abs() + 2.0 * self.geometry.pillar_height,
        )
    }

    /// Small-strain Young's modulus (MPa).
    pub fn youngs_modulus(&self) -> f64 {
        let (g, k) = (self.shear_modulus, self.bulk_ratio * self.shear_modulus);
        9.0 * k * g / (3.0 * k + g)
    }
}

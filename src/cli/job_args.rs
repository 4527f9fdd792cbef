//! The job-parameter flags shared by `spp simulate` and `spp export-inp`:
//! the sweep-spec names of [`JobParams`] with dashes, same units (mm, MPa,
//! mm/s, J/m^2).

use crate::params::JobParams;
use clap::Args;

/// The flags are the sweep-spec parameters with dashes (see `JobParams`).
#[derive(Args, Clone, Debug)]
pub struct JobArgs {
    /// Lateral overlap l_x = 1 - dx/(2R), in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub lx: f64,
    /// Height of contact H_c (mm), in (0, L].
    #[arg(long, default_value_t = 2.8)]
    pub hc: f64,
    /// Coulomb friction coefficient.
    #[arg(long, default_value_t = 0.4)]
    pub mu: f64,
    /// Shear modulus G (MPa).
    #[arg(long, default_value_t = 0.65)]
    pub shear_modulus: f64,
    /// Bulk modulus over shear modulus, K/G.
    #[arg(long, default_value_t = 100.0)]
    pub bulk_ratio: f64,
    /// Element size s in and near the pillars (mm).
    #[arg(long, default_value_t = 0.5)]
    pub mesh_size: f64,
    /// Largest substrate element, reached at the block edges (mm).
    #[arg(long, default_value_t = 1.0)]
    pub substrate_element: f64,
    /// Pillar height L (mm).
    #[arg(long, default_value_t = 4.8)]
    pub pillar_height: f64,
    /// Largest driver displacement (mm); default 2|y0| + 2L (the run stops by itself after separation).
    #[arg(long)]
    pub u_max: Option<f64>,
    /// Driving speed (mm/s).
    #[arg(long, default_value_t = 0.2)]
    pub speed: f64,
    /// Work of adhesion W (J/m^2); enables adhesion.
    #[arg(long)]
    pub adhesion_work: Option<f64>,
    /// Range of adhesion delta (mm).
    #[arg(long, default_value_t = 0.05)]
    pub adhesion_range: f64,
    /// Interfacial shear strength tau0 (MPa).
    #[arg(long, default_value_t = 0.0)]
    pub shear_strength: f64,
    /// Contact between each pillar tip and the opposite substrate.
    #[arg(long)]
    pub tip_contact: bool,
    /// Finish at the onset of the snap (the quasi-static part only).
    #[arg(long)]
    pub stop_at_snap: bool,
    /// Largest increment of driver travel (mm); halve it to check that a
    /// result does not depend on the increments.
    #[arg(long, default_value_t = spp_solver::spp::MAX_INCREMENT)]
    pub max_increment: f64,
}

impl JobArgs {
    pub fn params(&self) -> JobParams {
        JobParams {
            lx: self.lx,
            hc: self.hc,
            mu: self.mu,
            shear_modulus: self.shear_modulus,
            bulk_ratio: self.bulk_ratio,
            mesh_size: self.mesh_size,
            substrate_element: self.substrate_element,
            pillar_height: self.pillar_height,
            u_max: self.u_max,
            speed: self.speed,
            adhesion_work: self.adhesion_work,
            adhesion_range: self.adhesion_range,
            shear_strength: self.shear_strength,
            tip_contact: self.tip_contact,
            stop_at_snap: self.stop_at_snap,
            max_increment: self.max_increment,
        }
    }
}

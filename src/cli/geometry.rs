//! Geometry options shared by the subcommands (names as in `spp simulate`).

use clap::Args;
use spp_solver::mesh::SppGeometry;

/// The SPP configuration: SPEC section 1, lengths in mm.
#[derive(Args, Clone, Debug)]
pub struct GeometryArgs {
    /// Lateral overlap l_x = 1 - dx/(2R), in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub lx: f64,
    /// Height of contact H_c (mm), in (0, L].
    #[arg(long, default_value_t = 2.8)]
    pub hc: f64,
    /// Element size s in and near the pillars (mm).
    #[arg(long, default_value_t = 0.3)]
    pub mesh_size: f64,
    /// Pillar height L (mm); the paper also used 6.0.
    #[arg(long, default_value_t = 4.8)]
    pub pillar_height: f64,
    /// Pillar radius R (mm).
    #[arg(long, default_value_t = 1.5)]
    pub radius: f64,
    /// Largest substrate element, reached at the block edges (mm).
    #[arg(long, default_value_t = 1.0)]
    pub substrate_element: f64,
}

impl GeometryArgs {
    pub fn geometry(&self) -> SppGeometry {
        SppGeometry {
            radius: self.radius,
            pillar_height: self.pillar_height,
            height_of_contact: self.hc,
            lateral_overlap: self.lx,
            mesh_size: self.mesh_size,
            max_substrate_element: self.substrate_element,
            ..SppGeometry::default()
        }
    }
}

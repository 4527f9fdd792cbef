//! What one SPP run records per increment and per contact point: the
//! contract between the solver and the result file (`docs/results.md`).
//!
//! Units: mm, N, MPa (= N/mm^2), s. Axes: x lateral, y shear (sliding),
//! z normal.

/// State of a contact point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum PointState {
    Open = 0,
    Stick = 1,
    Slip = 2,
}

/// One contact integration point, on either pillar's surface (each pillar's
/// surface is the slave of one contact pass). Its force on its pillar is
/// `weight * traction`, so the resultants on the lower pillar are
/// `CN-vector = sum s weight normal_traction normal` and
/// `CS-vector = sum s weight (traction - normal_traction normal)`, with
/// s = +1 for points on the lower pillar and -1 for those on the upper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPointRecord {
    /// The pillar whose surface the point is on: 0 lower, 1 upper.
    pub pillar: u8,
    /// The slave-facet node nearest to the point (a mesh node number).
    pub node: u32,
    /// Current position (mm).
    pub position: [f64; 3],
    /// Area the point stands for (mm^2): its share of the pass weight,
    /// Gauss weight and current area element.
    pub weight: f64,
    /// Compressive contact pressure (MPa), >= 0.
    pub pressure: f64,
    /// Net normal traction t_N (MPa): the pressure less the adhesive
    /// traction (negative where adhesion pulls).
    pub normal_traction: f64,
    /// Outward unit normal of the opposite surface at the point.
    pub normal: [f64; 3],
    /// Traction vector on the point's pillar (MPa), t_N normal + t_T.
    pub traction: [f64; 3],
    /// Slip increment of this increment (mm), the opposite surface relative
    /// to the point's pillar.
    pub slip: [f64; 3],
    pub state: PointState,
}

/// Everything recorded at the end of one converged increment.
#[derive(Clone, Debug, PartialEq)]
pub struct IncrementRecord {
    /// Time (s) = u / driving speed.
    pub time: f64,
    /// Driver displacement u (mm) of the top face in y.
    pub u: f64,
    /// u measured from first contact (mm); NaN before contact.
    pub u_contact: f64,
    /// Reaction on the driven face (N): the force the driver applies to the
    /// top body, [x, y, z].
    pub reaction: [f64; 3],
    /// CN: magnitude of the resultant normal contact force on the lower pillar (N).
    pub contact_normal_force: f64,
    /// CS: magnitude of the resultant tangential contact force on the lower pillar (N).
    pub contact_shear_force: f64,
    /// Contact area (mm^2).
    pub contact_area: f64,
    /// Number of contact points in contact (stick or slip).
    pub n_contact: u32,
    /// Fraction of contact points that stick.
    pub stick_fraction: f64,
    /// Newton iterations of this increment.
    pub newton_iterations: u32,
    /// Kinetic energy (N mm) at the end of the increment: ~0 while the run is
    /// quasi-static, large only through a snap.
    pub kinetic_energy: f64,
    /// Work of the bodies against the snap damping since the start (N mm):
    /// what it dissipates and its small work on the supports' motion.
    pub damping_energy: f64,
    /// Work the driver has done on the top face since the start (N mm):
    /// the trapezoidal integral of F_s du. The energy balance of the run is
    /// driver_work = strain_energy + contact_energy + kinetic_energy +
    /// friction_energy + damping_energy + integrator_energy, up to the
    /// discretization in time.
    pub driver_work: f64,
    /// Elastic energy stored in both bodies (N mm).
    pub strain_energy: f64,
    /// Energy stored in the interfaces (N mm): the normal and tangential
    /// penalty springs and the adhesive potential (negative where adhesion
    /// holds).
    pub contact_energy: f64,
    /// Energy dissipated by friction since the start (N mm).
    pub friction_energy: f64,
    /// Energy dissipated by the time integrator itself (backward Euler's
    /// numerical damping) since the start (N mm).
    pub integrator_energy: f64,
    /// Largest penetration left by the penalty over the contact points (mm).
    pub max_penetration: f64,
    /// The contact patch of this increment.
    pub patch: Vec<ContactPointRecord>,
}

impl IncrementRecord {
    /// The driver's work not found in the stored or dissipated energies
    /// (N mm): the balance's error, from the time discretization and the
    /// snap's impacts (docs/results.md, "Energy balance").
    pub fn unaccounted_energy(&self) -> f64 {
        self.driver_work
            - self.strain_energy
            - self.contact_energy
            - self.kinetic_energy
            - self.friction_energy
            - self.damping_energy
            - self.integrator_energy
    }
    /// CS/CN, NaN without contact force.
    pub fn cs_over_cn(&self) -> f64 {
        if self.contact_normal_force > 0.0 {
            self.contact_shear_force / self.contact_normal_force
        } else {
            f64::NAN
        }
    }
    /// Shear force F_s = reaction y (N): positive while the driver pushes the
    /// top pillar against the bottom one.
    pub fn shear_force(&self) -> f64 {
        self.reaction[1]
    }
    /// Normal force F_n = -reaction z (N): positive (compressive) when the
    /// pillars push the substrates apart, negative (tensile) when they pull.
    pub fn normal_force(&self) -> f64 {
        -self.reaction[2]
    }
    /// Lateral force = reaction x (N).
    pub fn lateral_force(&self) -> f64 {
        self.reaction[0]
    }
}

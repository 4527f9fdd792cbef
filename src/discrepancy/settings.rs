//! The workflow's settings: the parameter nodes the simulations run on, the
//! refinement of the baseline, and the evidence a verdict needs.

/// The workflow's settings (defaults documented on each field).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Reference shear modulus of the calibration runs (MPa): 0.65.
    pub reference_shear_modulus: f64,
    /// mu nodes: 0.3, 0.5, 0.7 (quadratic interpolation; the paper's own
    /// fits needed 0.4 to 0.6).
    pub mu_nodes: Vec<f64>,
    /// Work of adhesion nodes at G_ref (J/m^2), 0 first: 0, 0.75, 1.5.
    /// Larger W makes the coarse runs unstable early (measured: W = 2 at
    /// l_x = 1, H_c = 2.8 stalls in a dynamic event at u = 1.47 mm).
    pub adhesion_nodes: Vec<f64>,
    /// Range of adhesion of the candidate (mm), not fitted:
    /// [`super::model::ADHESION_RANGE`].
    pub adhesion_range: f64,
    /// tau0 nodes at G_ref (MPa), 0 first: 0, 0.004, 0.008.
    pub shear_strength_nodes: Vec<f64>,
    /// Tip-substrate contact changes nothing at or below this l_z: 0.9.
    pub tip_lz: f64,
    /// Baseline refinement: at most this many mu nodes added at the
    /// optimum (3), until the interpolated and simulated gaps there agree
    /// within `refine_tolerance` (0.1, relative).
    pub refinements: usize,
    pub refine_tolerance: f64,
    /// ... and while the optimum lies at least this far from every node
    /// (0.01): a refinement closer to a node moves mu by less than that
    /// (measured on the null data: 0.4025, then 0.4050, four runs for
    /// 0.0025 in mu).
    pub refine_spacing: f64,
    /// Runs of the final model at its joint optimum, each followed by a
    /// refit on the surface corrected by its error there (see
    /// `workflow::reported_fits`): at most 2, fewer once the values move
    /// by less than a quarter of their intervals' half-widths.
    pub parameter_refinements: usize,
    /// Candidate grids use the mu nodes at least this far apart (0.05):
    /// the baseline's refinement can put a node next to another (0.5 and
    /// 0.505 measured on the adhesion data), and a local quadratic through
    /// two nearly coincident nodes turns their small differences into
    /// large swings between them.
    pub candidate_node_spacing: f64,
    /// Delta BIC needed for a verdict: 10 ("very strong" on Kass and
    /// Raftery's scale).
    pub evidence_bic: f64,
    /// Relative gap reduction needed for a verdict: 0.2.
    pub min_gap_reduction: f64,
    /// No verdict while the baseline's gap is within this factor of the
    /// gap the measurement noise alone leaves (`noise_gap`): 2. A baseline
    /// that fits to the noise has nothing left for an effect to explain,
    /// and with residuals correlated along each curve the BIC overstates
    /// small improvements (measured on noise-only data: a tau0 of
    /// 0.002 MPa took the gap from 0.0134 to 0.0102, Delta BIC 93, where
    /// the noise alone leaves 0.0065).
    pub noise_factor: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            reference_shear_modulus: 0.65,
            mu_nodes: vec![0.3, 0.5, 0.7],
            adhesion_nodes: vec![0.0, 0.75, 1.5],
            adhesion_range: super::model::ADHESION_RANGE,
            shear_strength_nodes: vec![0.0, 0.004, 0.008],
            tip_lz: 0.9,
            refinements: 3,
            refine_tolerance: 0.1,
            refine_spacing: 0.01,
            parameter_refinements: 2,
            candidate_node_spacing: 0.05,
            evidence_bic: 10.0,
            min_gap_reduction: 0.2,
            noise_factor: 2.0,
        }
    }
}

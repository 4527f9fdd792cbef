//! The quasi-static SPP run (SPEC 4): displacement control of the top face,
//! automatic increments (cut back on failure, grown on easy convergence),
//! implicit dynamics with physical density so the snap at the shear-force
//! peak is passed with small time steps, and a stop a margin after the
//! pillars separate (or at u_max).

use super::params::{LinearSolverChoice, SppParams};
use super::record::{ContactPointRecord, IncrementRecord, PointState};
use super::setup::spp_problem;
use crate::contact::law::ContactState;
use crate::contact::resultants;
use crate::linalg::{
    LaggedKrylov, LaggedSettings, LinearSolver, SparseCholesky, SparseLu, SymmetricLu,
};
use crate::material::NeoHooke;
use crate::mesh::MeshError;
use crate::nonlinear::{
    solve_incrementally, Control, IncrementReport, IncrementSettings, NewtonSettings, SolveError,
};
use crate::problem::Problem;

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum SppError {
    #[error("invalid configuration: {0}")]
    Mesh(#[from] MeshError),
    #[error("solver: {0}")]
    Solve(#[from] SolveError),
    #[error("thread pool: {0}")]
    Threads(String),
}

/// Summary of a finished run (the figures `spp simulate` prints).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SppSummary {
    pub peak_shear_force: f64,
    pub u_at_peak_shear: f64,
    pub peak_normal_force: f64,
    pub u_at_peak_normal: f64,
    pub increments: usize,
    pub newton_iterations: usize,
    /// Newton iterations of failed attempts (cut back), not counted in
    /// `newton_iterations`: together they are the run's Newton work.
    pub failed_newton_iterations: usize,
    pub separated: bool,
    pub final_u: f64,
    /// Largest penetration left by the penalty over the run (mm).
    pub max_penetration: f64,
    /// Largest kinetic energy at an increment end (N mm): the size of the
    /// dynamic effects, compared with the elastic work.
    pub max_kinetic_energy: f64,
    /// Work against the snap damping (N mm) and the work the driver did on
    /// the top face (N mm, the integral of reaction . du).
    pub damping_energy: f64,
    pub driver_work: f64,
    /// Energy dissipated by friction and by the time integrator (N mm), and
    /// the driver's work unaccounted for at the end (see
    /// [`IncrementRecord::unaccounted_energy`]).
    pub friction_energy: f64,
    pub integrator_energy: f64,
    pub unaccounted_energy: f64,
    /// Symbolic factorizations caused by new contact couplings.
    pub pattern_rebuilds: usize,
    /// Numeric factorizations (lagged solver; Newton iterations with LU).
    pub factorizations: usize,
    /// GMRES iterations in all (lagged solver).
    pub gmres_iterations: usize,
    /// Symbolic LU analyses (one per new pattern factored) and those of
    /// them that computed a new column ordering (LU solvers).
    pub lu_analyses: usize,
    pub lu_orderings: usize,
    /// Pivots the preconditioner without row exchanges floored (its factors
    /// are then those of a nearby matrix; GMRES still solves the true one).
    pub floored_pivots: usize,
    /// Mesh size of the run: nodes and free dofs (equations).
    pub nodes: usize,
    pub free_dofs: usize,
}

/// A finished run: one record per increment and the summary.
#[derive(Clone, Debug, Default)]
pub struct SppRun {
    pub records: Vec<IncrementRecord>,
    pub summary: SppSummary,
}

/// The record of the increment that just converged.
fn record(
    problem: &Problem<NeoHooke>,
    params: &SppParams,
    report: &IncrementReport,
    first_contact: Option<f64>,
) -> IncrementRecord {
    let u = report.load_factor * params.u_max();
    let driven = &problem.mesh.node_sets["top_driven"];
    let reaction = problem.resultant(driven);
    let contact = problem.contact.as_ref().expect("SPP problems have contact");
    // Pillar-pillar pairs are the first two; CN, CS on the lower pillar.
    let res = contact.pairs[..2]
        .iter()
        .map(|ps| resultants(&ps.pair, &ps.assembly, 0))
        .fold(
            Default::default(),
            |a: crate::contact::ContactResultants, b| a + b,
        );
    let x = problem.current_positions();
    let mut patch = Vec::new();
    for ps in &contact.pairs[..2] {
        for (p, pt) in ps.assembly.points.iter().enumerate() {
            let o = &pt.output;
            let state = match o.state {
                // An open point can still carry adhesive traction.
                ContactState::Open if o.traction == [0.0; 3] => continue,
                ContactState::Open => PointState::Open,
                ContactState::Stick => PointState::Stick,
                ContactState::Slip => PointState::Slip,
            };
            let (f, _, _) = ps.pair.slave.integration_point(p, ps.pair.gauss_order);
            let nodes = ps.pair.slave.faces[f];
            let nearest = *nodes
                .iter()
                .min_by(|&&a, &&b| {
                    dist2(x[a], o.slave_point).total_cmp(&dist2(x[b], o.slave_point))
                })
                .unwrap();
            patch.push(ContactPointRecord {
                pillar: ps.pair.slave_body,
                node: nearest as u32,
                position: o.slave_point,
                weight: o.weight,
                pressure: o.pressure,
                normal_traction: o.normal_traction,
                normal: o.normal,
                traction: o.traction,
                // The opposite surface's slip relative to the point's pillar
                // is minus the slave point's relative to the master.
                slip: o.slip_increment.map(|v| -v),
                state,
            });
        }
    }
    IncrementRecord {
        time: u / params.speed,
        u,
        u_contact: first_contact.map_or(f64::NAN, |u0| u - u0),
        reaction,
        contact_normal_force: res.contact_normal_force(),
        contact_shear_force: res.contact_shear_force(),
        contact_area: res.area,
        n_contact: res.active_points as u32,
        stick_fraction: res.stick_fraction(),
        newton_iterations: report.iterations as u32,
        kinetic_energy: problem.inertia.as_ref().map_or(0.0, |i| i.kinetic_energy),
        damping_energy: problem.inertia.as_ref().map_or(0.0, |i| i.damping_energy),
        // Accumulated by the run's observer, which sees the previous record.
        driver_work: 0.0,
        strain_energy: problem.strain_energy(),
        contact_energy: contact.stored_energy(),
        friction_energy: contact.friction_energy,
        integrator_energy: problem
            .inertia
            .as_ref()
            .map_or(0.0, |i| i.integrator_energy),
        max_penetration: contact.max_penetration(),
        patch,
    }
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum()
}

/// Runs one SPP configuration. `on_increment` sees each record with the
/// problem (for the displacement field) and may cancel.
pub fn run_spp(
    params: &SppParams,
    mut on_increment: impl FnMut(&IncrementRecord, &Problem<NeoHooke>, &IncrementReport) -> Control
        + Send,
) -> Result<SppRun, SppError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(params.threads.max(1))
        .build()
        .map_err(|e| SppError::Threads(e.to_string()))?;
    pool.install(|| run_in_pool(params, &mut on_increment))
}

/// The body (0 bottom, 1 top) of every equation: the two bodies couple
/// only through contact, which the preconditioner's ordering exploits.
fn body_of_equations(problem: &Problem<NeoHooke>) -> Vec<u8> {
    let mesh = &problem.mesh;
    let mut body = vec![0u8; problem.dofs().n_free()];
    for (element, &b) in mesh.elements.iter().zip(&mesh.element_body) {
        for &node in element {
            for c in 0..3 {
                if let Some(eq) = problem.dofs().equation(3 * node + c) {
                    body[eq] = b;
                }
            }
        }
    }
    body
}

/// The linear solver of the Newton systems that `LinearSolverChoice`
/// names. The lagged ones reuse one factorization over many iterations:
/// GMRES on the current (unsymmetric) tangent, preconditioned by an LU in
/// single precision (half the memory traffic of f64 factors; GMRES still
/// converges in f64) or by a Cholesky factorization of its symmetric part.
enum NewtonLinearSolver {
    /// A fresh f64 LU every iteration.
    Lu(SparseLu),
    LaggedLu(LaggedKrylov<SparseLu<f32>>),
    LaggedSymmetricLu(LaggedKrylov<SymmetricLu>),
    LaggedCholesky(LaggedKrylov<SparseCholesky>),
}

/// The lagged LU preconditioners' settings.
fn lagged_lu_settings() -> LaggedSettings {
    LaggedSettings {
        symmetric_part: false,
        // Factor afresh after a solve that took more than 12 GMRES
        // iterations: a factorization costs about 30 of them here.
        refactor_above: 12,
        // A solve that has not converged on old factors after 40 GMRES
        // iterations gets fresh ones (120 let the snap's failing attempts
        // grind on).
        lagged_iterations: 40,
        ..LaggedSettings::default()
    }
}

impl NewtonLinearSolver {
    fn new(params: &SppParams, problem: &Problem<NeoHooke>) -> NewtonLinearSolver {
        let t = params.threads;
        match params.linear_solver {
            LinearSolverChoice::Lu => NewtonLinearSolver::Lu(SparseLu::new(t)),
            LinearSolverChoice::LaggedLu => NewtonLinearSolver::LaggedLu(LaggedKrylov::new(
                SparseLu::single_precision(t),
                lagged_lu_settings(),
            )),
            LinearSolverChoice::LaggedSymmetricLu => {
                NewtonLinearSolver::LaggedSymmetricLu(LaggedKrylov::new(
                    SymmetricLu::with_parts(t, body_of_equations(problem)),
                    lagged_lu_settings(),
                ))
            }
            LinearSolverChoice::LaggedCholesky => NewtonLinearSolver::LaggedCholesky(
                LaggedKrylov::new(SparseCholesky::new(t), LaggedSettings::default()),
            ),
        }
    }

    fn as_dyn(&mut self) -> &mut dyn LinearSolver {
        match self {
            NewtonLinearSolver::Lu(s) => s,
            NewtonLinearSolver::LaggedLu(s) => s,
            NewtonLinearSolver::LaggedSymmetricLu(s) => s,
            NewtonLinearSolver::LaggedCholesky(s) => s,
        }
    }

    /// Its counters into the summary: factorizations (one per Newton
    /// iteration for the fresh LU), GMRES iterations, LU analyses and
    /// orderings, floored pivots.
    fn count_into(&self, s: &mut SppSummary) {
        let (stats, lu_stats, floored) = match self {
            NewtonLinearSolver::Lu(lu) => (None, lu.stats, 0),
            NewtonLinearSolver::LaggedLu(l) => (Some(l.stats), l.inner().stats, 0),
            NewtonLinearSolver::LaggedSymmetricLu(l) => {
                (Some(l.stats), l.inner().stats, l.inner().floored_pivots)
            }
            NewtonLinearSolver::LaggedCholesky(l) => (Some(l.stats), Default::default(), 0),
        };
        s.factorizations = stats.map_or(s.newton_iterations, |s| s.factorizations);
        s.gmres_iterations = stats.map_or(0, |s| s.gmres_iterations);
        s.lu_analyses = lu_stats.analyses;
        s.lu_orderings = lu_stats.orderings;
        s.floored_pivots = floored;
    }
}

/// Newton's settings in the SPP runs.
fn newton_settings(params: &SppParams) -> NewtonSettings {
    NewtonSettings {
        // Against forces of 0.1-1 N; 1e-6 and 1e-5 made the snap need more,
        // smaller increments, slower overall.
        force_tolerance: 1e-7,
        // About the square of the force tolerance: |du . r| falls with the
        // square of the residual.
        energy_tolerance: 1e-14,
        // A tenth of the force bound: 1e-8 N against forces of 0.1-1 N; the
        // softest mode (pillar bending, ~0.2 N/mm) then moves by < 1e-7 mm.
        energy_waiver: 0.1,
        // A solve still unconverged after 16 is cut back (the stagnation
        // test usually ends a hopeless one sooner).
        max_iterations: 16,
        // Forces are of order G R^2; once the pillars have parted the
        // reactions vanish and a relative test alone would chase round-off.
        absolute_force_tolerance: 1e-9
            * params.shear_modulus
            * params.geometry.radius
            * params.geometry.radius,
        // GMRES to 1e-3 relative: at s = 0.5, 1e-4 costs more
        // factorizations and GMRES iterations for about the same Newton
        // iterations, 1e-2 28% more Newton iterations (BENCHMARKS.md).
        linear_tolerance: 1e-3,
        // From the fifth iteration a residual that has not halved over four
        // gives up: a contact point cycling, or no solution at this step.
        stagnation_iterations: 5,
        ..NewtonSettings::default()
    }
}

/// The increment control of the SPP runs (steps are fractions of u_max).
fn increment_settings(params: &SppParams) -> IncrementSettings {
    let u_max = params.u_max();
    IncrementSettings {
        // Start at half the largest increment.
        initial_step: (0.5 * params.max_increment / u_max).min(1.0),
        // The largest increment, `max_increment` mm of travel.
        max_step: (params.max_increment / u_max).min(1.0),
        // The snap is passed with steps down to about 1e-6 mm of travel;
        // 1e-9 of u_max leaves room below that before giving up.
        min_step: 1e-9,
        // Grow after an increment of at most 6 iterations: 8 saved
        // iterations at s = 0.5 but cost time at s = 0.3.
        easy_iterations: 6,
        // 2 was slower; 1.5 recovers from a cut back within a few increments.
        growth: 1.5,
        // 0.5 led to more failed attempts.
        cutback: 0.25,
        // A safeguard far above any run's increments (a few hundred).
        max_increments: 20_000,
        // Active-set passes after the first solve of an increment.
        active_set_passes: 6,
        // A predictor that led Newton more than 3 iterations before it
        // failed was not the problem: the step is too long, cut it back.
        retry_below_iterations: 3,
        // A failed re-solve after an active-set change keeps the state that
        // converged before it (the change waits for the next increment).
        keep_state_on_failed_pass: true,
        // Measured on the coarse mesh (s = 0.75) at l_x = 1, H_c = 2.8,
        // mu = 0.4: an increment of 0.2 mm accepted with 16 points still
        // switching facets put the run on a spurious branch (normal force
        // 26% low at u = 2 mm, 0.228 vs 0.307 N with 0.05 mm increments);
        // with this limit it follows the small-increment path within 0.3%.
        pending_step_limit: 0.25 * params.max_increment / u_max,
    }
}

/// What the run's observer keeps between increments: the records, the
/// summary, and where contact began and was last seen.
struct RunProgress<'a> {
    params: &'a SppParams,
    run: SppRun,
    first_contact: Option<f64>,
    last_contact_u: Option<f64>,
}

impl RunProgress<'_> {
    /// Records the increment that just converged and updates the summary;
    /// true once the pillars have separated by the margin.
    fn record(
        &mut self,
        p: &Problem<NeoHooke>,
        report: &IncrementReport,
    ) -> (IncrementRecord, bool) {
        let mut rec = record(p, self.params, report, self.first_contact);
        if rec.n_contact > 0 {
            if self.first_contact.is_none() {
                self.first_contact = Some(rec.u);
                rec.u_contact = 0.0;
            }
            self.last_contact_u = Some(rec.u);
        }
        let s = &mut self.run.summary;
        let contact = p.contact.as_ref().unwrap();
        s.max_penetration = s.max_penetration.max(contact.max_penetration());
        s.max_kinetic_energy = s
            .max_kinetic_energy
            .max(p.inertia.as_ref().map_or(0.0, |i| i.kinetic_energy));
        s.pattern_rebuilds = contact.pattern_rebuilds;
        s.nodes = p.mesh.nodes.len();
        s.free_dofs = p.dofs().n_free();
        if let Some(prev) = self.run.records.last() {
            s.driver_work += 0.5 * (rec.shear_force() + prev.shear_force()) * (rec.u - prev.u);
        }
        rec.driver_work = s.driver_work;
        s.damping_energy = rec.damping_energy;
        s.friction_energy = rec.friction_energy;
        s.integrator_energy = rec.integrator_energy;
        s.unaccounted_energy = rec.unaccounted_energy();
        s.increments += 1;
        s.newton_iterations += report.iterations;
        s.failed_newton_iterations += report.failed_iterations;
        s.final_u = rec.u;
        if rec.shear_force() > s.peak_shear_force {
            s.peak_shear_force = rec.shear_force();
            s.u_at_peak_shear = rec.u;
        }
        if rec.normal_force() > s.peak_normal_force {
            s.peak_normal_force = rec.normal_force();
            s.u_at_peak_normal = rec.u;
        }
        let separated = rec.n_contact == 0
            && self
                .last_contact_u
                .is_some_and(|u0| rec.u - u0 >= self.params.separation_margin);
        (rec, separated)
    }
}

fn run_in_pool(
    params: &SppParams,
    on_increment: &mut (dyn FnMut(&IncrementRecord, &Problem<NeoHooke>, &IncrementReport) -> Control
              + Send),
) -> Result<SppRun, SppError> {
    let mut problem = spp_problem(params)?;
    let n = problem.dofs().n_free();
    let mut linear = NewtonLinearSolver::new(params, &problem);
    let mut progress = RunProgress {
        params,
        run: SppRun::default(),
        first_contact: None,
        last_contact_u: None,
    };
    let mut observer = |p: &Problem<NeoHooke>, _u: &[f64], report: &IncrementReport| {
        let (rec, separated) = progress.record(p, report);
        let verdict = on_increment(&rec, p, report);
        progress.run.records.push(rec);
        if separated {
            progress.run.summary.separated = true;
            return Control::Finish;
        }
        verdict
    };
    solve_incrementally(
        &mut problem,
        linear.as_dyn(),
        vec![0.0; n],
        &newton_settings(params),
        &increment_settings(params),
        &mut observer,
    )?;
    let mut run = progress.run;
    linear.count_into(&mut run.summary);
    Ok(run)
}

//! A discretized problem: a hyperelastic solid with prescribed displacements
//! and nodal loads proportional to the load factor lambda, optional contact
//! pairs, and optional inertia (implicit dynamics) that carries the solution
//! through instabilities such as the snap of two pillars. It is the
//! [`IncrementalSystem`] the Newton driver solves.
//!
//! Residual over free dofs: r = f_int(u) + f_contact(u) + M a(u) - lambda f_ext,
//! with backward-Euler kinematics a = (u - u_n - dt v_n) / dt^2 and
//! dt = (lambda - lambda_n) * time_per_load_factor. Backward Euler damps the
//! high frequencies strongly, which is what a quasi-static run wants: at the
//! slow driving time scale the inertial forces vanish (they are reported),
//! and at a snap the increments shrink until inertia stabilises the step.
//! Reactions at prescribed dofs: f_int + f_contact + M a - lambda f_ext (N).

mod contact_set;
#[cfg(test)]
mod inertia_tests;
mod stage;

pub use contact_set::{ContactSet, PairState};

use crate::assembly::{AssemblyError, DofMap, SolidAssembler};
use crate::element::solid::Formulation;
use crate::linalg::CscMatrix;
use crate::material::Hyperelastic;
use crate::mesh::Mesh;
use crate::nonlinear::{EvaluationError, IncrementalSystem};

/// A displacement prescribed on one dof: value (mm) at lambda = 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prescribed {
    pub dof: usize,
    pub value: f64,
}

/// Prescribes `value` on component `component` of every node in `nodes`.
pub fn prescribe(
    nodes: &[usize],
    component: usize,
    value: f64,
) -> impl Iterator<Item = Prescribed> + '_ {
    nodes.iter().map(move |&n| Prescribed {
        dof: 3 * n + component,
        value,
    })
}

/// Lumped mass and the dynamic history of backward Euler.
pub struct Inertia {
    /// Lumped mass per dof (t), rho V / 8 per node of each element.
    pub mass: Vec<f64>,
    /// Seconds per unit of load factor.
    pub time_per_load_factor: f64,
    u_n: Vec<f64>,
    v_n: Vec<f64>,
    lambda_n: f64,
    /// Kinetic energy (N mm) at the last commit.
    pub kinetic_energy: f64,
    /// Mass-proportional (Rayleigh) damping alpha (1/s): the force
    /// alpha m (v - v_ref) per dof, against the velocity relative to the
    /// body's support (`reference` per unit load factor).
    pub damping: f64,
    reference: Vec<f64>,
    /// Work the bodies have done against the damping forces up to the last
    /// commit (N mm): the energy the damping dissipates (alpha m w^2 per
    /// unit time, w the velocity relative to the support) plus its work on
    /// the support's motion (alpha m w . v_ref, negative while the top
    /// pillar lags the driver: in the SPP the sum is -5e-5 N mm at the snap's
    /// onset, 1e-5 of the driver's work).
    pub damping_energy: f64,
    /// Work of the inertial forces up to the last commit not stored as
    /// kinetic energy (N mm): backward Euler's numerical damping. Works
    /// here are trapezoidal, (f_n + f_{n+1}) / 2 . du, as the driver's is,
    /// so that the balance of a run errs only by the rule's O(du^3) per
    /// increment.
    pub integrator_energy: f64,
    /// Inertial and damping forces per dof at the last commit (N).
    inertial_force_n: Vec<f64>,
    damping_force_n: Vec<f64>,
    inertial_work: f64,
}

impl Inertia {
    /// Velocity of each dof relative to its support's, backward Euler.
    fn relative_velocity(&self, d: usize, u: f64, dt: f64) -> f64 {
        let v_ref = self
            .reference
            .get(d)
            .map_or(0.0, |r| r / self.time_per_load_factor);
        (u - self.u_n[d]) / dt - v_ref
    }

    /// Moves the dynamic history to the converged state `full` at `lambda`
    /// and accumulates the kinetic energy and the works of this increment.
    fn commit(&mut self, lambda: f64, full: &[f64]) {
        let dt = (lambda - self.lambda_n) * self.time_per_load_factor;
        let (mut ke, mut inertial, mut damping) = (0.0, 0.0, 0.0);
        for (d, &u) in full.iter().enumerate() {
            let (mut v, mut f_inertial, mut f_damping) = (0.0, 0.0, 0.0);
            if dt > 0.0 {
                v = (u - self.u_n[d]) / dt;
                f_inertial = self.mass[d] * (v - self.v_n[d]) / dt;
                f_damping = self.damping * self.mass[d] * self.relative_velocity(d, u, dt);
            }
            let du = u - self.u_n[d];
            inertial += 0.5 * (self.inertial_force_n[d] + f_inertial) * du;
            damping += 0.5 * (self.damping_force_n[d] + f_damping) * du;
            self.inertial_force_n[d] = f_inertial;
            self.damping_force_n[d] = f_damping;
            self.v_n[d] = v;
            ke += 0.5 * self.mass[d] * v * v;
        }
        self.inertial_work += inertial;
        self.damping_energy += damping;
        self.kinetic_energy = ke;
        self.integrator_energy = self.inertial_work - ke;
        self.u_n.copy_from_slice(full);
        self.lambda_n = lambda;
    }
}

/// Solid, contact and inertia of one simulation.
pub struct Problem<M> {
    pub mesh: Mesh,
    pub material: M,
    pub formulation: Formulation,
    pub assembler: SolidAssembler,
    pub contact: Option<ContactSet>,
    pub inertia: Option<Inertia>,
    prescribed: Vec<Prescribed>,
    /// Value of each prescribed dof at lambda = 0 of the current loading
    /// stage (zero in the first stage; see [`Problem::begin_stage`]).
    prescribed_base: Vec<f64>,
    /// External nodal forces at lambda = 1, full length (N).
    f_ext: Vec<f64>,
    /// State of the last evaluation: full displacements, internal forces
    /// (solid + contact + inertia), lambda.
    u_full: Vec<f64>,
    f_int: Vec<f64>,
    lambda: f64,
    /// Elastic energy of the solid at the last evaluation (N mm).
    strain_energy: f64,
    force_scale: f64,
    round_off: f64,
    /// Solid tangent on the solid pattern, when contact needs a union pattern.
    solid_tangent: Option<CscMatrix>,
}

impl<M: Hyperelastic> Problem<M> {
    /// `prescribed` dofs are eliminated; `loads` are (dof, force at lambda = 1).
    pub fn new(
        mesh: Mesh,
        material: M,
        formulation: Formulation,
        prescribed: Vec<Prescribed>,
        loads: &[(usize, f64)],
    ) -> Self {
        let n_dofs = mesh.n_dofs();
        let dofs = DofMap::new(mesh.n_nodes(), prescribed.iter().map(|p| p.dof));
        let assembler = SolidAssembler::new(&mesh, dofs);
        let mut f_ext = vec![0.0; n_dofs];
        for &(d, f) in loads {
            f_ext[d] += f;
        }
        let prescribed_base = vec![0.0; prescribed.len()];
        Problem {
            mesh,
            material,
            formulation,
            assembler,
            contact: None,
            inertia: None,
            prescribed,
            prescribed_base,
            f_ext,
            u_full: vec![0.0; n_dofs],
            f_int: vec![0.0; n_dofs],
            lambda: 0.0,
            strain_energy: 0.0,
            force_scale: 0.0,
            round_off: 0.0,
            solid_tangent: None,
        }
    }

    /// Adds contact pairs.
    pub fn with_contact(mut self, contact: ContactSet) -> Self {
        self.solid_tangent = Some(CscMatrix::zeros(self.assembler.pattern.clone()));
        self.contact = Some(contact);
        self
    }

    /// Adds inertia with `density` (t/mm^3) and the time scale of lambda.
    pub fn with_inertia(mut self, density: f64, time_per_load_factor: f64) -> Self {
        let mut mass = vec![0.0; self.mesh.n_dofs()];
        for (e, conn) in self.mesh.elements.iter().enumerate() {
            let m = density * self.mesh.element_volume(e) / 8.0;
            for &n in conn {
                for i in 0..3 {
                    mass[3 * n + i] += m;
                }
            }
        }
        let n = mass.len();
        self.inertia = Some(Inertia {
            mass,
            time_per_load_factor,
            u_n: vec![0.0; n],
            v_n: vec![0.0; n],
            lambda_n: 0.0,
            kinetic_energy: 0.0,
            damping: 0.0,
            reference: Vec::new(),
            damping_energy: 0.0,
            integrator_energy: 0.0,
            inertial_force_n: vec![0.0; n],
            damping_force_n: vec![0.0; n],
            inertial_work: 0.0,
        });
        self
    }

    /// Adds mass-proportional damping `alpha` (1/s) to the inertia, acting
    /// on the velocity relative to `reference` (full length: each dof's
    /// displacement per unit load factor if its body moved with its support;
    /// for the SPP, the driver's for the top body and zero for the bottom).
    pub fn with_damping(mut self, alpha: f64, reference: Vec<f64>) -> Self {
        let inertia = self
            .inertia
            .as_mut()
            .expect("with_inertia before with_damping");
        assert_eq!(reference.len(), inertia.mass.len());
        inertia.damping = alpha;
        inertia.reference = reference;
        self
    }

    pub fn dofs(&self) -> &DofMap {
        &self.assembler.dofs
    }

    /// Full displacement vector for free displacements `u` at `lambda`.
    pub fn full_displacement(&self, lambda: f64, u: &[f64], full: &mut [f64]) {
        full.fill(0.0);
        for (d, v) in full.iter_mut().enumerate() {
            if let Some(e) = self.assembler.dofs.equation(d) {
                *v = u[e];
            }
        }
        for (p, base) in self.prescribed.iter().zip(&self.prescribed_base) {
            full[p.dof] = base + lambda * p.value;
        }
    }

    /// Full displacements at the last evaluation.
    pub fn displacement(&self) -> &[f64] {
        &self.u_full
    }

    /// Current nodal positions X + u at the last evaluation.
    pub fn current_positions(&self) -> Vec<[f64; 3]> {
        current_positions(&self.mesh, &self.u_full)
    }

    /// Elastic energy stored in the solid at the last evaluation (N mm).
    pub fn strain_energy(&self) -> f64 {
        self.strain_energy
    }

    /// Load factor of the last evaluation.
    pub fn load_factor(&self) -> f64 {
        self.lambda
    }

    /// Sum of f_int - lambda f_ext over the given nodes (N). Over prescribed
    /// nodes this is the reaction: the force the supports apply to the body
    /// (equilibrium f_int = f_ext + reaction); over free nodes it vanishes at
    /// convergence.
    pub fn resultant(&self, nodes: &[usize]) -> [f64; 3] {
        let mut s = [0.0; 3];
        for &n in nodes {
            for (i, si) in s.iter_mut().enumerate() {
                *si += self.f_int[3 * n + i] - self.lambda * self.f_ext[3 * n + i];
            }
        }
        s
    }
}

fn current_positions(mesh: &Mesh, u: &[f64]) -> Vec<[f64; 3]> {
    mesh.nodes
        .iter()
        .enumerate()
        .map(|(n, x)| [x[0] + u[3 * n], x[1] + u[3 * n + 1], x[2] + u[3 * n + 2]])
        .collect()
}

impl From<AssemblyError> for EvaluationError {
    fn from(e: AssemblyError) -> Self {
        match e {
            AssemblyError::InvertedElement { element, source } => {
                EvaluationError::InvertedElement {
                    element,
                    det: source.det,
                }
            }
        }
    }
}

impl<M: Hyperelastic> IncrementalSystem for Problem<M> {
    fn n_free(&self) -> usize {
        self.assembler.dofs.n_free()
    }

    fn evaluate(
        &mut self,
        lambda: f64,
        u: &[f64],
        residual: &mut [f64],
        tangent: Option<&mut CscMatrix>,
    ) -> Result<(), EvaluationError> {
        let mut full = std::mem::take(&mut self.u_full);
        self.full_displacement(lambda, u, &mut full);
        self.u_full = full;
        let mut tangent = tangent;
        // With contact the solid goes to its own pattern and is merged into
        // the union pattern below; without, straight into the tangent.
        let solid_target = match (&mut self.solid_tangent, tangent.is_some()) {
            (Some(k), true) => Some(k),
            (Some(_), false) => None,
            (None, _) => tangent.as_deref_mut(),
        };
        let (strain_energy, round_off) = self.assembler.assemble(
            &self.mesh,
            &self.material,
            self.formulation,
            &self.u_full,
            &mut self.f_int,
            solid_target,
        )?;
        self.lambda = lambda;
        self.strain_energy = strain_energy;
        if let Some(contact) = &mut self.contact {
            let x = current_positions(&self.mesh, &self.u_full);
            contact.add_forces(&x, &mut self.f_int);
            if let (Some(t), Some(solid)) = (tangent.as_deref_mut(), &self.solid_tangent) {
                contact.assemble_tangent(&self.assembler.dofs, solid, t);
            }
        }
        let dofs = &self.assembler.dofs;
        if let Some(inertia) = &self.inertia {
            let dt = (lambda - inertia.lambda_n) * inertia.time_per_load_factor;
            if dt > 0.0 {
                let alpha = inertia.damping;
                for d in 0..self.f_int.len() {
                    let a = (self.u_full[d] - inertia.u_n[d] - dt * inertia.v_n[d]) / (dt * dt);
                    let mut f = inertia.mass[d] * a;
                    if alpha > 0.0 {
                        f += alpha
                            * inertia.mass[d]
                            * inertia.relative_velocity(d, self.u_full[d], dt);
                    }
                    self.f_int[d] += f;
                    if let (Some(t), Some(e)) = (tangent.as_deref_mut(), dofs.equation(d)) {
                        let k = t.pattern.position(e, e).expect("diagonal in pattern");
                        t.values[k] += inertia.mass[d] * (1.0 / (dt * dt) + alpha / dt);
                    }
                }
            }
        }
        let (mut load2, mut react2) = (0.0, 0.0);
        for d in 0..self.f_int.len() {
            let fe = lambda * self.f_ext[d];
            match dofs.equation(d) {
                Some(e) => {
                    residual[e] = self.f_int[d] - fe;
                    load2 += fe * fe;
                }
                None => react2 += (self.f_int[d] - fe).powi(2),
            }
        }
        self.force_scale = load2.sqrt().max(react2.sqrt());
        self.round_off = round_off;
        Ok(())
    }

    fn new_tangent(&self) -> CscMatrix {
        CscMatrix::zeros(self.assembler.pattern.clone())
    }

    fn force_scale(&self) -> f64 {
        self.force_scale
    }

    fn round_off_force(&self) -> f64 {
        self.round_off
    }

    fn update_active_set(&mut self, lambda: f64, u: &[f64]) -> usize {
        if self.contact.is_none() {
            return 0;
        }
        let mut full = vec![0.0; self.mesh.n_dofs()];
        self.full_displacement(lambda, u, &mut full);
        let x = current_positions(&self.mesh, &full);
        self.contact.as_mut().map_or(0, |c| c.update_active_set(&x))
    }

    fn revert_active_set(&mut self) {
        if let Some(contact) = &mut self.contact {
            contact.revert_active_set();
        }
    }

    fn rollback(&mut self) {
        if let Some(contact) = &mut self.contact {
            contact.rollback();
        }
    }

    fn commit(&mut self, lambda: f64, u: &[f64]) {
        let mut full = vec![0.0; self.mesh.n_dofs()];
        self.full_displacement(lambda, u, &mut full);
        if let Some(contact) = &mut self.contact {
            contact.commit(&current_positions(&self.mesh, &full));
        }
        if let Some(inertia) = &mut self.inertia {
            inertia.commit(lambda, &full);
        }
    }
}

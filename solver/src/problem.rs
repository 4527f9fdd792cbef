//! A hyperelastic solid with prescribed displacements and nodal loads, both
//! proportional to the load factor lambda: the [`IncrementalSystem`] that the
//! Newton driver solves when there is no contact.
//!
//! Residual over free dofs: r = f_int(u) - lambda f_ext. Reactions at
//! prescribed dofs: f_int - lambda f_ext there (N).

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
pub fn prescribe(nodes: &[usize], component: usize, value: f64) -> impl Iterator<Item = Prescribed> + '_ {
    nodes.iter().map(move |&n| Prescribed {
        dof: 3 * n + component,
        value,
    })
}

/// Solid problem without contact.
pub struct SolidProblem<M> {
    pub mesh: Mesh,
    pub material: M,
    pub formulation: Formulation,
    pub assembler: SolidAssembler,
    prescribed: Vec<Prescribed>,
    /// External nodal forces at lambda = 1, full length (N).
    f_ext: Vec<f64>,
    /// State of the last evaluation: full displacements, internal forces, lambda.
    u_full: Vec<f64>,
    f_int: Vec<f64>,
    lambda: f64,
    force_scale: f64,
    round_off: f64,
}

impl<M: Hyperelastic> SolidProblem<M> {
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
        SolidProblem {
            mesh,
            material,
            formulation,
            assembler,
            prescribed,
            f_ext,
            u_full: vec![0.0; n_dofs],
            f_int: vec![0.0; n_dofs],
            lambda: 0.0,
            force_scale: 0.0,
            round_off: 0.0,
        }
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
        for p in &self.prescribed {
            full[p.dof] = lambda * p.value;
        }
    }

    /// Full displacements at the last evaluation.
    pub fn displacement(&self) -> &[f64] {
        &self.u_full
    }

    /// Internal forces (N) at the last evaluation, all dofs.
    pub fn internal_force(&self) -> &[f64] {
        &self.f_int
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

    /// Total external load vector at lambda = 1 summed per component (N).
    pub fn total_load(&self) -> [f64; 3] {
        let mut s = [0.0; 3];
        for (d, f) in self.f_ext.iter().enumerate() {
            s[d % 3] += f;
        }
        s
    }
}

impl From<AssemblyError> for EvaluationError {
    fn from(e: AssemblyError) -> Self {
        match e {
            AssemblyError::InvertedElement { element, source } => EvaluationError::InvertedElement {
                element,
                det: source.det,
            },
        }
    }
}

impl<M: Hyperelastic> IncrementalSystem for SolidProblem<M> {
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
        let (_, round_off) = self.assembler.assemble(
            &self.mesh,
            &self.material,
            self.formulation,
            &self.u_full,
            &mut self.f_int,
            tangent,
        )?;
        self.lambda = lambda;
        let dofs = &self.assembler.dofs;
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
}

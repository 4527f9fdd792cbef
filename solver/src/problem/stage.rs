//! Loading stages: a path made of straight segments in the prescribed
//! displacements, for example press (u_z), then slide (u_y) with u_z held.
//!
//! Within a stage, prescribed dof d takes u_d = base_d + lambda * value_d for
//! lambda in [0, 1]. [`Problem::begin_stage`] sets base_d to the value the
//! dof has at the end of the previous stage and replaces the increments
//! value_d; the contact histories (anchors, multipliers) carry over, so a
//! stage is simply the continuation of the loading history. Each stage is
//! one call of the increment driver, started from the previous stage's
//! free displacements.

use super::{Prescribed, Problem};
use crate::material::Hyperelastic;

impl<M: Hyperelastic> Problem<M> {
    /// Starts a new loading stage from the state of the last evaluation (call
    /// it after a converged solve: the driver's last evaluation is the
    /// converged, committed state). `increments` gives the displacement
    /// (mm) that listed prescribed dofs add over the new stage; prescribed
    /// dofs not listed hold their values.
    ///
    /// # Panics
    /// If a listed dof is not prescribed, or the problem has nodal loads
    /// (loads are not staged: they stay lambda f_ext).
    pub fn begin_stage(&mut self, increments: &[Prescribed]) {
        assert!(
            self.f_ext.iter().all(|&f| f == 0.0),
            "loading stages support prescribed displacements only"
        );
        let lambda = self.lambda;
        for (p, base) in self.prescribed.iter_mut().zip(&mut self.prescribed_base) {
            *base += lambda * p.value;
            p.value = 0.0;
        }
        for inc in increments {
            let p = self
                .prescribed
                .iter_mut()
                .find(|p| p.dof == inc.dof)
                .unwrap_or_else(|| panic!("dof {} is not prescribed", inc.dof));
            p.value = inc.value;
        }
        self.lambda = 0.0;
        if let Some(inertia) = &mut self.inertia {
            inertia.lambda_n = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::element::solid::Formulation;
    use crate::material::NeoHooke;
    use crate::mesh::block;
    use crate::nonlinear::IncrementalSystem;
    use crate::problem::{prescribe, Problem};

    // Two stages on a unit cube: stage 1 moves the top face by 0.1 in z,
    // stage 2 by 0.2 in y with z held; the prescribed values follow the
    // path exactly (the formula is exact arithmetic on these values: 1e-15).
    #[test]
    fn stages_continue_from_the_previous_prescribed_values() {
        let mesh = block([0.0; 3], [1.0; 3], [1, 1, 1]);
        let top = mesh.node_sets["zmax"].clone();
        let mut bc: Vec<_> = prescribe(&top, 2, 0.1).collect();
        bc.extend(prescribe(&top, 1, 0.0));
        let mut p = Problem::new(mesh, NeoHooke::PDMS, Formulation::MeanDilatation, bc, &[]);
        let n = p.n_free();
        let mut r = vec![0.0; n];
        p.evaluate(1.0, &vec![0.0; n], &mut r, None).unwrap();
        p.begin_stage(&prescribe(&top, 1, 0.2).collect::<Vec<_>>());
        p.evaluate(0.5, &vec![0.0; n], &mut r, None).unwrap();
        for &a in &top {
            assert!((p.displacement()[3 * a + 2] - 0.1).abs() < 1e-15);
            assert!((p.displacement()[3 * a + 1] - 0.1).abs() < 1e-15);
        }
    }
}

//! Degree-of-freedom numbering with prescribed dofs eliminated.

/// Maps each dof (3 node + i) to its equation number, or to none when the
/// dof is prescribed.
#[derive(Clone, Debug)]
pub struct DofMap {
    equation: Vec<u32>,
    n_free: usize,
}

const PRESCRIBED: u32 = u32::MAX;

impl DofMap {
    /// Numbers the free dofs of `n_nodes` nodes in dof order, skipping the
    /// `prescribed` ones.
    pub fn new(n_nodes: usize, prescribed: impl IntoIterator<Item = usize>) -> Self {
        let mut equation = vec![0u32; 3 * n_nodes];
        for d in prescribed {
            equation[d] = PRESCRIBED;
        }
        let mut n_free = 0usize;
        for e in equation.iter_mut() {
            if *e != PRESCRIBED {
                *e = n_free as u32;
                n_free += 1;
            }
        }
        DofMap { equation, n_free }
    }

    pub fn n_dofs(&self) -> usize {
        self.equation.len()
    }

    pub fn n_free(&self) -> usize {
        self.n_free
    }

    /// Equation number of a dof, `None` when prescribed.
    #[inline]
    pub fn equation(&self, dof: usize) -> Option<usize> {
        let e = self.equation[dof];
        (e != PRESCRIBED).then_some(e as usize)
    }

    /// Copies free entries of a full-length vector into an equation vector.
    pub fn gather(&self, full: &[f64], free: &mut [f64]) {
        for (d, &e) in self.equation.iter().enumerate() {
            if e != PRESCRIBED {
                free[e as usize] = full[d];
            }
        }
    }

    /// Prescribed dofs, ascending.
    pub fn prescribed(&self) -> impl Iterator<Item = usize> + '_ {
        self.equation
            .iter()
            .enumerate()
            .filter(|(_, &e)| e == PRESCRIBED)
            .map(|(d, _)| d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_skips_prescribed_dofs() {
        let m = DofMap::new(2, [1, 4]);
        assert_eq!(m.n_free(), 4);
        assert_eq!(m.equation(0), Some(0));
        assert_eq!(m.equation(1), None);
        assert_eq!(m.equation(2), Some(1));
        assert_eq!(m.equation(5), Some(3));
        assert_eq!(m.prescribed().collect::<Vec<_>>(), vec![1, 4]);
        let mut free = vec![0.0; 4];
        m.gather(&[1., 2., 3., 4., 5., 6.], &mut free);
        assert_eq!(free, vec![1., 3., 4., 6.]);
    }
}

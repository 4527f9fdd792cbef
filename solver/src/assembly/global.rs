//! The parallel element loop of the solid: internal forces over all dofs,
//! tangent over free dofs, into a pattern and scatter map built once.

use super::{color_elements, DofMap};
use crate::element::solid::{hex8_internal_force, Formulation, InvertedElement};
use crate::linalg::{CscMatrix, CscPattern};
use crate::material::Hyperelastic;
use crate::mesh::Mesh;
use rayon::prelude::*;
use std::sync::Arc;

/// Assembly failure, carrying the element that failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum AssemblyError {
    #[error("element {element} is inverted: {source}")]
    InvertedElement {
        element: usize,
        #[source]
        source: InvertedElement,
    },
}

const NONE: u32 = u32::MAX;

/// Pattern, scatter map and colouring of one mesh's solid elements.
pub struct SolidAssembler {
    pub dofs: DofMap,
    pub pattern: Arc<CscPattern>,
    /// For each element, the value index of each local (row, col) entry of
    /// its 24 x 24 matrix, or NONE where a dof is prescribed.
    positions: Vec<[u32; 576]>,
    colors: Vec<Vec<usize>>,
    /// Reference volume^(2/3) of each element (mm^2): times the bulk modulus,
    /// the force that a unit volumetric strain error makes.
    area_scale: Vec<f64>,
}

/// Builds the free-dof pattern coupling every pair of nodes that share one of
/// the `groups` (elements, contact segments, ...).
pub fn pattern_of_node_groups<'a>(
    n_nodes: usize,
    dofs: &DofMap,
    groups: impl Iterator<Item = &'a [usize]> + Clone,
) -> CscPattern {
    // node -> groups incidence (CSR)
    let mut count = vec![0usize; n_nodes + 1];
    for g in groups.clone() {
        for &n in g {
            count[n + 1] += 1;
        }
    }
    for i in 0..n_nodes {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut incid = vec![0usize; count[n_nodes]];
    let groups_vec: Vec<&[usize]> = groups.collect();
    for (gi, g) in groups_vec.iter().enumerate() {
        for &n in g.iter() {
            incid[fill[n]] = gi;
            fill[n] += 1;
        }
    }
    let neighbours: Vec<Vec<usize>> = (0..n_nodes)
        .into_par_iter()
        .map(|n| {
            let mut nb: Vec<usize> = incid[count[n]..count[n + 1]]
                .iter()
                .flat_map(|&gi| groups_vec[gi].iter().copied())
                .collect();
            nb.sort_unstable();
            nb.dedup();
            nb
        })
        .collect();
    let mut columns = vec![Vec::new(); dofs.n_free()];
    for (n, nb) in neighbours.iter().enumerate() {
        for i in 0..3 {
            let Some(col) = dofs.equation(3 * n + i) else {
                continue;
            };
            let rows = &mut columns[col];
            rows.reserve(3 * nb.len());
            for &m in nb {
                for k in 0..3 {
                    if let Some(r) = dofs.equation(3 * m + k) {
                        rows.push(r);
                    }
                }
            }
        }
    }
    CscPattern::from_columns(columns)
}

/// Raw pointer that may be shared across threads; every use is justified
/// by the colouring (elements of one colour touch disjoint entries).
#[derive(Clone, Copy)]
struct SharedMut(*mut f64);
unsafe impl Send for SharedMut {}
unsafe impl Sync for SharedMut {}

impl SolidAssembler {
    pub fn new(mesh: &Mesh, dofs: DofMap) -> Self {
        let n_nodes = mesh.n_nodes();
        let pattern = Arc::new(pattern_of_node_groups(
            n_nodes,
            &dofs,
            mesh.elements.iter().map(|e| e.as_slice()),
        ));
        let positions = mesh
            .elements
            .par_iter()
            .map(|conn| {
                let mut pos = [NONE; 576];
                for a in 0..8 {
                    for i in 0..3 {
                        let Some(r) = dofs.equation(3 * conn[a] + i) else {
                            continue;
                        };
                        for b in 0..8 {
                            for k in 0..3 {
                                if let Some(c) = dofs.equation(3 * conn[b] + k) {
                                    let p =
                                        pattern.position(r, c).expect("pattern covers the element");
                                    pos[(3 * a + i) * 24 + 3 * b + k] = p as u32;
                                }
                            }
                        }
                    }
                }
                pos
            })
            .collect();
        let colors = color_elements(n_nodes, &mesh.elements);
        let area_scale = (0..mesh.n_elements())
            .map(|e| mesh.element_volume(e).abs().powf(2.0 / 3.0))
            .collect();
        SolidAssembler {
            dofs,
            pattern,
            positions,
            colors,
            area_scale,
        }
    }

    /// Assembles the internal force `f_int` (length 3 n_nodes, overwritten)
    /// and, when given, the tangent values (overwritten) at the full
    /// displacement vector `u`; returns the stored energy (N mm) and an
    /// estimate of the round-off in the assembled forces (N): eps times the
    /// root-sum-square over elements of |r_e| and K V_e^(2/3) (the pressure
    /// K (theta - 1) carries the round-off of theta, amplified by K).
    pub fn assemble<M: Hyperelastic>(
        &self,
        mesh: &Mesh,
        material: &M,
        formulation: Formulation,
        u: &[f64],
        f_int: &mut [f64],
        tangent: Option<&mut CscMatrix>,
    ) -> Result<(f64, f64), AssemblyError> {
        f_int.fill(0.0);
        let want_k = tangent.is_some();
        let k_ptr = match tangent {
            Some(k) => {
                assert!(
                    Arc::ptr_eq(&k.pattern, &self.pattern),
                    "tangent must use the assembler's pattern"
                );
                k.values.fill(0.0);
                SharedMut(k.values.as_mut_ptr())
            }
            None => SharedMut(std::ptr::null_mut()),
        };
        let f_ptr = SharedMut(f_int.as_mut_ptr());
        let (mut energy, mut force2) = (0.0, 0.0);
        for color in &self.colors {
            let e = color
                .par_iter()
                .map(|&el| {
                    let conn = &mesh.elements[el];
                    let x_ref = conn.map(|n| mesh.nodes[n]);
                    let ue = conn.map(|n| [u[3 * n], u[3 * n + 1], u[3 * n + 2]]);
                    let mut r = [0.0; 24];
                    let mut k = [0.0; 576];
                    let energy = hex8_internal_force(
                        material,
                        formulation,
                        &x_ref,
                        &ue,
                        &mut r,
                        want_k.then_some(&mut k),
                    )
                    .map_err(|source| AssemblyError::InvertedElement {
                        element: el,
                        source,
                    })?;
                    let (f_ptr, k_ptr) = (f_ptr, k_ptr);
                    // SAFETY: elements of one colour share no node, so their
                    // dofs, and hence their f_int entries and matrix entries
                    // (each entry couples two dofs of this element), are
                    // disjoint; colours run one after another.
                    unsafe {
                        for a in 0..8 {
                            for i in 0..3 {
                                *f_ptr.0.add(3 * conn[a] + i) += r[3 * a + i];
                            }
                        }
                        if want_k {
                            for (local, &p) in self.positions[el].iter().enumerate() {
                                if p != NONE {
                                    *k_ptr.0.add(p as usize) += k[local];
                                }
                            }
                        }
                    }
                    let k_scale = material.bulk_modulus() * self.area_scale[el];
                    Ok((
                        energy,
                        r.iter().map(|v| v * v).sum::<f64>() + k_scale * k_scale,
                    ))
                })
                .try_reduce(|| (0.0, 0.0), |a, b| Ok((a.0 + b.0, a.1 + b.1)))?;
            energy += e.0;
            force2 += e.1;
        }
        Ok((energy, 2.0 * f64::EPSILON * force2.sqrt()))
    }
}

//! The contact pairs of a problem with their committed histories, evaluated
//! together: contact forces are added to the internal force vector, contact
//! tangents scattered into a matrix whose pattern is the solid pattern
//! united with the node couplings of the active contact points (rebuilt
//! only when a new coupling appears).

use crate::assembly::DofMap;
use crate::contact::kernel::PointOutput;
use crate::contact::projection::FacetProjection;
use crate::contact::{
    assign, commit, evaluate_assigned, plan_segments, reexpress_history, resultants,
    update_multipliers, ContactAssembly, ContactPair, ContactParams, ContactResultants,
    Integration, PointContribution, PointState, MAX_NODES,
};
use crate::linalg::{CscMatrix, CscPattern};
use std::sync::Arc;

/// Master facet (and projection found by the search) of each slave point.
type Assignment = Vec<Option<(usize, FacetProjection)>>;

/// The nodes of a contribution, padded with `usize::MAX`.
type Group = [usize; MAX_NODES];

/// The solid pattern joined with the contact couplings.
struct UnionPattern {
    pattern: Arc<CscPattern>,
    /// For each entry of the solid pattern, its index in `pattern`.
    solid_to_union: Vec<u32>,
    /// The entries of `pattern` that only contact fills.
    contact_only: Vec<u32>,
}

fn group(c: &PointContribution) -> Group {
    let mut g = [usize::MAX; MAX_NODES];
    g[..c.n_nodes].copy_from_slice(c.nodes());
    g
}

/// One pair, its history, its master-facet assignment and its last
/// evaluation.
pub struct PairState {
    pub pair: ContactPair,
    pub states: Vec<PointState>,
    pub assembly: ContactAssembly,
    /// Facet of each slave point, fixed during the iterations of an
    /// increment (see [`ContactSet::update_active_set`]).
    assignment: Assignment,
    committed_assignment: Assignment,
    /// Segment plan derived from the assignment (empty for Gauss points).
    plan: Vec<Vec<u32>>,
    committed_plan: Vec<Vec<u32>>,
    /// Assignment, plan and histories before the last active-set update.
    before_update: Option<(Assignment, Vec<Vec<u32>>, Vec<PointState>)>,
}

/// All contact pairs of a problem.
pub struct ContactSet {
    pub params: ContactParams,
    pub pairs: Vec<PairState>,
    /// Union pattern (solid + contact couplings).
    union: Option<UnionPattern>,
    /// Node groups coupled by the union pattern beyond the solid's.
    groups: Vec<Group>,
    /// How often the union pattern was rebuilt (each costs a new symbolic
    /// factorization).
    pub pattern_rebuilds: usize,
    /// Energy dissipated by friction up to the last commit (N mm): the sum
    /// over committed increments and points of weight * slip dissipation.
    pub friction_energy: f64,
}

impl ContactSet {
    pub fn new(params: ContactParams, pairs: Vec<ContactPair>) -> Self {
        let pairs = pairs
            .into_iter()
            .map(|pair| PairState {
                states: pair.initial_states(),
                pair,
                assembly: ContactAssembly::default(),
                assignment: Vec::new(),
                committed_assignment: Vec::new(),
                plan: Vec::new(),
                committed_plan: Vec::new(),
                before_update: None,
            })
            .collect();
        ContactSet {
            params,
            pairs,
            union: None,
            groups: Vec::new(),
            pattern_rebuilds: 0,
            friction_energy: 0.0,
        }
    }

    /// Evaluates every pair at current positions `x` and adds the contact
    /// residuals to `f_int` (full length, internal-force convention).
    pub fn add_forces(&mut self, x: &[[f64; 3]], f_int: &mut [f64]) {
        for ps in &mut self.pairs {
            if ps.assignment.is_empty() {
                assign(&ps.pair, x, &self.params, &mut ps.assignment);
                reexpress_history(&ps.pair, x, &mut ps.states, &ps.assignment);
                plan_segments(&ps.pair, x, &ps.assignment, &mut ps.plan);
            }
            evaluate_assigned(
                &ps.pair,
                x,
                &ps.states,
                &self.params,
                &ps.assignment,
                &ps.plan,
                &mut ps.assembly,
            );
            for c in &ps.assembly.contributions {
                for (a, &n) in c.nodes().iter().enumerate() {
                    for i in 0..3 {
                        f_int[3 * n + i] += c.residual[3 * a + i];
                    }
                }
            }
        }
    }

    /// Writes the full tangent: the solid values (on `solid.pattern`) mapped
    /// into the union pattern plus the contact tangents of the last
    /// [`add_forces`](Self::add_forces). Gives `tangent` a new pattern when
    /// a contact coupling is not yet covered (found while scattering: each
    /// entry is looked up once).
    pub fn assemble_tangent(&mut self, dofs: &DofMap, solid: &CscMatrix, tangent: &mut CscMatrix) {
        // At most one rebuild: the new pattern covers every current coupling.
        for _ in 0..2 {
            let Some(union) = &self.union else {
                if !self.has_active_points() {
                    if !Arc::ptr_eq(&tangent.pattern, &solid.pattern) {
                        *tangent = CscMatrix::zeros(solid.pattern.clone());
                    }
                    tangent.values.copy_from_slice(&solid.values);
                    return;
                }
                self.rebuild_union(dofs, solid);
                continue;
            };
            if !Arc::ptr_eq(&tangent.pattern, &union.pattern) {
                *tangent = CscMatrix::zeros(union.pattern.clone());
            }
            for &k in &union.contact_only {
                tangent.values[k as usize] = 0.0;
            }
            for (&v, &m) in solid.values.iter().zip(&union.solid_to_union) {
                tangent.values[m as usize] = v;
            }
            if self.scatter_contact(dofs, tangent) {
                return;
            }
            self.rebuild_union(dofs, solid);
        }
        unreachable!("the rebuilt union pattern covers every contact coupling");
    }

    /// Adds the contact tangents into `tangent` (on the union pattern);
    /// false, with `tangent` partly written, at the first entry the pattern
    /// lacks.
    fn scatter_contact(&self, dofs: &DofMap, tangent: &mut CscMatrix) -> bool {
        let p = tangent.pattern.clone();
        for ps in &self.pairs {
            for c in &ps.assembly.contributions {
                for (a, &na) in c.nodes().iter().enumerate() {
                    for i in 0..3 {
                        let Some(r) = dofs.equation(3 * na + i) else {
                            continue;
                        };
                        for (b, &nb) in c.nodes().iter().enumerate() {
                            for k in 0..3 {
                                let Some(col) = dofs.equation(3 * nb + k) else {
                                    continue;
                                };
                                let Some(pos) = p.position(r, col) else {
                                    return false;
                                };
                                tangent.values[pos] += c.tangent_entry(3 * a + i, 3 * b + k);
                            }
                        }
                    }
                }
            }
        }
        true
    }

    /// A new union pattern covering the current contributions' couplings.
    /// It keeps the couplings of the previous pattern too, so contact that
    /// flickers between neighbouring facets does not rebuild each time.
    fn rebuild_union(&mut self, dofs: &DofMap, solid: &CscMatrix) {
        self.groups.extend(
            self.pairs
                .iter()
                .flat_map(|ps| ps.assembly.contributions.iter().map(group)),
        );
        self.groups.sort_unstable();
        self.groups.dedup();
        let mut extra = Vec::with_capacity(self.groups.len() * 576);
        for g in &self.groups {
            let g = &g[..g.iter().position(|&a| a == usize::MAX).unwrap_or(MAX_NODES)];
            for &a in g {
                for &b in g {
                    for i in 0..3 {
                        for k in 0..3 {
                            if let (Some(r), Some(c)) =
                                (dofs.equation(3 * a + i), dofs.equation(3 * b + k))
                            {
                                extra.push((r, c));
                            }
                        }
                    }
                }
            }
        }
        let (p, map) = solid.pattern.union_with(&mut extra);
        let mut from_solid = vec![false; p.nnz()];
        map.iter().for_each(|&m| from_solid[m] = true);
        let index = |k: usize| u32::try_from(k).expect("fewer than 2^32 matrix entries");
        self.union = Some(UnionPattern {
            pattern: Arc::new(p),
            solid_to_union: map.into_iter().map(index).collect(),
            contact_only: (0..from_solid.len())
                .filter(|&k| !from_solid[k])
                .map(index)
                .collect(),
        });
        self.pattern_rebuilds += 1;
    }

    /// The active-set step after Newton converged at positions `x`: search
    /// again and adopt the new master facets. Returns the number of points
    /// whose change matters (they carried load before, or penetrate on
    /// their new facet); if nonzero, the increment must be solved again.
    pub fn update_active_set(&mut self, x: &[[f64; 3]]) -> usize {
        let mut changed = 0;
        let mut fresh = Vec::new();
        for ps in &mut self.pairs {
            assign(&ps.pair, x, &self.params, &mut fresh);
            for (p, (old, new)) in ps.assignment.iter().zip(&fresh).enumerate() {
                if old.map(|a| a.0) == new.map(|a| a.0) {
                    continue;
                }
                let was_active = ps
                    .assembly
                    .points
                    .get(p)
                    .is_some_and(|r| r.output.pressure > 0.0);
                let penetrates = new.is_some_and(|(_, pr)| pr.gap < 0.0);
                if was_active || penetrates {
                    changed += 1;
                }
            }
            ps.before_update = Some((ps.assignment.clone(), ps.plan.clone(), ps.states.clone()));
            std::mem::swap(&mut ps.assignment, &mut fresh);
            reexpress_history(&ps.pair, x, &mut ps.states, &ps.assignment);
            plan_segments(&ps.pair, x, &ps.assignment, &mut ps.plan);
        }
        changed
    }

    /// After a converged increment: move the anchors (from the last
    /// evaluation, which was at the converged state) and keep the facet
    /// assignment for the next increment.
    pub fn commit(&mut self, x: &[[f64; 3]]) {
        self.friction_energy += self
            .points()
            .map(|o| o.weight * o.slip_dissipation)
            .sum::<f64>();
        for ps in &mut self.pairs {
            commit(&ps.pair, x, &mut ps.states, &self.params, &ps.assembly);
            ps.committed_assignment.clone_from(&ps.assignment);
            ps.committed_plan.clone_from(&ps.plan);
        }
    }

    /// Back to the facets and histories before the last
    /// [`update_active_set`](Self::update_active_set).
    pub fn revert_active_set(&mut self) {
        for ps in &mut self.pairs {
            if let Some((assignment, plan, states)) = ps.before_update.take() {
                ps.assignment = assignment;
                ps.plan = plan;
                ps.states = states;
            }
        }
    }

    /// A failed increment attempt: back to the committed facet assignment.
    pub fn rollback(&mut self) {
        for ps in &mut self.pairs {
            ps.assignment.clone_from(&ps.committed_assignment);
            ps.plan.clone_from(&ps.committed_plan);
        }
    }

    /// Uzawa step on every pair integrated by Gauss points (segment points
    /// carry no multipliers: their normal law is pure penalty); returns the
    /// largest multiplier change (MPa).
    pub fn augment(&mut self) -> f64 {
        self.pairs
            .iter_mut()
            .filter(|ps| ps.pair.integration == Integration::GaussPoints)
            .map(|ps| update_multipliers(&mut ps.states, &ps.assembly))
            .fold(0.0, f64::max)
    }

    /// Contact resultants on `body` summed over all pairs.
    pub fn resultants_on(&self, body: u8) -> ContactResultants {
        self.pairs
            .iter()
            .map(|ps| resultants(&ps.pair, &ps.assembly, body))
            .fold(ContactResultants::default(), |a, b| a + b)
    }

    /// Energy the interfaces store at the last evaluation (N mm): the
    /// penalty springs, normal and tangential, and the adhesive potential.
    pub fn stored_energy(&self) -> f64 {
        self.points().map(|o| o.weight * o.stored_energy).sum()
    }

    /// The outputs of every slave point of every pair, last evaluation.
    fn points(&self) -> impl Iterator<Item = &PointOutput> {
        self.pairs
            .iter()
            .flat_map(|ps| ps.assembly.points.iter().map(|r| &r.output))
    }

    /// Largest penetration (mm) over all pairs at the last evaluation.
    pub fn max_penetration(&self) -> f64 {
        self.pairs
            .iter()
            .map(|ps| crate::contact::max_penetration(&ps.assembly))
            .fold(0.0, f64::max)
    }

    /// Whether the tangent is unsymmetric (friction in any active point).
    pub fn has_active_points(&self) -> bool {
        self.pairs
            .iter()
            .any(|ps| !ps.assembly.contributions.is_empty())
    }
}

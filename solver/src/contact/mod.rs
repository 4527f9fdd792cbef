//! Frictional contact between two deforming bodies: surface-to-surface by
//! integration points, penalty with augmented-Lagrangian (Uzawa) capability,
//! Coulomb friction with a return map, large sliding, and exact tangents by
//! forward-mode automatic differentiation ([`dual`]).
//!
//! Units: mm, N, MPa. A [`ContactPair`] integrates the interface laws over
//! the SLAVE surface (n x n Gauss points per facet, current area) against the
//! closest points of the MASTER surface. In the symmetric two-half-pass
//! treatment the caller builds two pairs, each surface once as slave, each
//! with `weight` = 1/2; forces, areas and tangents of the two pairs add.
//!
//! Per Newton iteration: [`evaluate`] (search + kernels) fills a caller-owned
//! [`ContactAssembly`] with, for every active point, its 8 node numbers
//! (4 slave-facet nodes, then 4 master-facet nodes), the 24 residual entries
//! and the 24 x 24 tangent. SIGN CONVENTION: the residual is an INTERNAL
//! force; it is added to f_int, the force the contact exerts on the nodes is
//! minus the residual, and the tangent dr/du is added to the stiffness (see
//! [`kernel`]). After a converged increment, [`commit`] moves the anchors;
//! for augmented Lagrangian, [`update_multipliers`] performs the Uzawa step
//! lambda_N <- <lambda_N - eps_N g_N> between converged solves.

pub mod dual;
pub mod kernel;
pub mod law;
pub mod projection;
pub mod resultants;
pub mod search;
pub mod segments;
pub mod surface;

use rayon::prelude::*;

use dual::{add, scale};
use kernel::{point_contribution, KernelInput, PointHistory, PointOutput, NDOF};
use law::{adhesive_range, ContactState, InterfaceLaw};
use projection::{project_on_facet, FacetProjection};
use search::{MasterGrid, SearchParams};
use surface::{facet_normal, facet_point, ContactSurface};

pub use resultants::{resultants, ContactResultants};

/// A material point of the master surface: facet and natural coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MasterPoint {
    pub facet: usize,
    pub xi: [f64; 2],
}

/// Committed history of one slave integration point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointState {
    /// Stick point (anchor) on the master surface.
    pub anchor: Option<MasterPoint>,
    /// Master point touched at the last commit (for the slip increment).
    pub previous: Option<MasterPoint>,
    /// Uzawa multiplier lambda_N (MPa).
    pub lambda_n: f64,
}

/// Law and search settings of a pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    pub law: InterfaceLaw,
    pub search: SearchParams,
}

/// A slave surface in contact with a master surface.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactPair {
    pub slave: ContactSurface,
    pub master: ContactSurface,
    /// Weight of this pass (1/2 in a two-half-pass treatment, else 1).
    pub weight: f64,
    /// Gauss points per direction on each slave facet (default 2).
    pub gauss_order: usize,
    /// How the tractions are integrated (default Gauss points).
    pub integration: Integration,
    /// Body that owns the slave surface (SPP: 0 bottom, 1 top).
    pub slave_body: u8,
    /// Body that owns the master surface.
    pub master_body: u8,
}

/// How the tractions of the slave Gauss points are turned into nodal forces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integration {
    /// At the point: w N_a(xi_s) t on the slave, w N_b(xi_m) t on the
    /// master facet the point projects onto (fails the patch test on
    /// non-matching meshes: 24% pressure deviation).
    #[default]
    GaussPoints,
    /// Each point's traction spread exactly over its cell, cut into
    /// segments by the master facets it overlaps, where the facets face
    /// each other; plain Gauss points at rims ([`segments`]). Passes the
    /// patch test; its residual has kinks where master and slave edges are
    /// parallel and coincident (see [`segments`] for what that costs).
    Segments,
}

impl ContactPair {
    /// A pair with 2 x 2 Gauss points per slave facet.
    pub fn new(
        slave: ContactSurface,
        master: ContactSurface,
        weight: f64,
        slave_body: u8,
        master_body: u8,
    ) -> Self {
        Self {
            slave,
            master,
            weight,
            gauss_order: 2,
            integration: Integration::GaussPoints,
            slave_body,
            master_body,
        }
    }
    /// Number of slave integration points (length of the state vector).
    pub fn n_points(&self) -> usize {
        self.slave.n_points(self.gauss_order)
    }
    /// The same pair with normal traction `integration`.
    pub fn with_integration(mut self, integration: Integration) -> Self {
        self.integration = integration;
        self
    }
    /// Fresh history for every slave point.
    pub fn initial_states(&self) -> Vec<PointState> {
        vec![PointState::default(); self.n_points()]
    }
}

/// Most nodes of one contribution: a slave facet, the point's own master
/// facet and the master facet of a segment of its cell ([`segments`]).
pub const MAX_NODES: usize = 12;
/// Unknowns of the largest contribution.
pub const MAX_NDOF: usize = 3 * MAX_NODES;

/// One active point's contribution (or, with segments, one segment of its
/// cell), ready to be scattered.
#[derive(Clone, Copy, Debug)]
pub struct PointContribution {
    /// Slave integration point index.
    pub point: usize,
    /// Global nodes: 4 slave-facet nodes, 4 master-facet nodes, and for a
    /// segment of another master facet than the point's own, its 4 nodes.
    pub nodes: [usize; MAX_NODES],
    /// Nodes used: 8 or 12.
    pub n_nodes: usize,
    /// Residual (internal-force convention), 3 entries per node.
    pub residual: [f64; MAX_NDOF],
    /// Row-major tangent d residual_i / d u_j with row length 3 n_nodes.
    pub tangent: [f64; MAX_NDOF * MAX_NDOF],
    /// Outputs of the point (also copied to [`ContactAssembly::points`]).
    pub output: PointOutput,
}

impl Default for PointContribution {
    fn default() -> Self {
        Self {
            point: 0,
            nodes: [0; MAX_NODES],
            n_nodes: 8,
            residual: [0.0; MAX_NDOF],
            tangent: [0.0; MAX_NDOF * MAX_NDOF],
            output: PointOutput::default(),
        }
    }
}

impl PointContribution {
    /// The nodes used.
    pub fn nodes(&self) -> &[usize] {
        &self.nodes[..self.n_nodes]
    }
    /// The tangent entry d residual_i / d q_j (local indices).
    pub fn tangent_entry(&self, i: usize, j: usize) -> f64 {
        self.tangent[i * 3 * self.n_nodes + j]
    }
    /// A 12-node contribution whose third facet is its second (a segment of
    /// the point's own master facet) becomes the 8-node one: rows and
    /// columns of the repeated nodes are added.
    pub fn fold_repeated_facet(&mut self) {
        if self.n_nodes != 12 || self.nodes[8..12] != self.nodes[4..8] {
            return;
        }
        let fold = |k: usize| if k >= 24 { k - 12 } else { k };
        let mut r = [0.0; NDOF];
        let mut t = [0.0; NDOF * NDOF];
        for i in 0..MAX_NDOF {
            r[fold(i)] += self.residual[i];
            for j in 0..MAX_NDOF {
                t[fold(i) * NDOF + fold(j)] += self.tangent[i * MAX_NDOF + j];
            }
        }
        self.residual = [0.0; MAX_NDOF];
        self.residual[..NDOF].copy_from_slice(&r);
        self.tangent[..NDOF * NDOF].copy_from_slice(&t);
        self.n_nodes = 8;
    }
}

/// Search result and outputs of one slave point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointResult {
    /// Master facet and projection, `None` if nothing within reach.
    pub master: Option<(usize, FacetProjection)>,
    /// Outputs (state `Open` and zero tractions for inactive points).
    pub output: PointOutput,
}

/// Caller-owned buffers filled by [`evaluate`]; reused between calls so the
/// hot path does not allocate once the buffers have grown.
#[derive(Clone, Debug, Default)]
pub struct ContactAssembly {
    /// Contributions of the active points.
    pub contributions: Vec<PointContribution>,
    /// Per slave point, indexed like the states.
    pub points: Vec<PointResult>,
    active: Vec<usize>,
}

/// Express a master material point on facet `f` (extrapolating if needed).
pub(crate) fn on_facet(
    mp: Option<MasterPoint>,
    f: usize,
    master: &ContactSurface,
    x: &[[f64; 3]],
) -> Option<[f64; 2]> {
    let mp = mp?;
    if mp.facet == f {
        return Some(mp.xi);
    }
    let p = facet_point(&master.facet_coords(mp.facet, x), mp.xi[0], mp.xi[1]);
    Some(project_on_facet(&master.facet_coords(f, x), p, None).xi)
}

/// Search and kernels for all slave points of `pair` at current nodal
/// positions `x` (mm), with committed `states`. Overwrites `out`.
///
/// When an anchor lies on another facet than the current contact point, it
/// is re-expressed on the current facet by projection; the tangent then
/// treats its natural coordinates as fixed (the only inexact term, small
/// because it arises only as a point crosses a facet edge).
pub fn evaluate(
    pair: &ContactPair,
    x: &[[f64; 3]],
    states: &[PointState],
    params: &ContactParams,
    out: &mut ContactAssembly,
) {
    let mut assignment = Vec::new();
    assign(pair, x, params, &mut assignment);
    let mut plan = Vec::new();
    plan_segments(pair, x, &assignment, &mut plan);
    evaluate_assigned(pair, x, states, params, &assignment, &plan, out);
}

/// The segment plan of a pair (see [`segments::plan`]): for each slave
/// facet the master facets its cells are cut against, from the Gauss-point
/// assignment; empty for a pair integrated by Gauss points. Made again
/// whenever the assignment changes.
pub fn plan_segments(
    pair: &ContactPair,
    x: &[[f64; 3]],
    assignment: &[Option<(usize, FacetProjection)>],
    out: &mut Vec<Vec<u32>>,
) {
    match pair.integration {
        Integration::GaussPoints => out.clear(),
        Integration::Segments => segments::plan(pair, x, assignment, out),
    }
}

/// Contact search alone: for each slave point, its master facet (or none)
/// at positions `x`, with the projection found there.
pub fn assign(
    pair: &ContactPair,
    x: &[[f64; 3]],
    params: &ContactParams,
    out: &mut Vec<Option<(usize, FacetProjection)>>,
) {
    let grid = MasterGrid::build(&pair.master, x, &params.search);
    let order = pair.gauss_order;
    out.resize(pair.n_points(), None);
    out.par_iter_mut().enumerate().for_each(|(p, res)| {
        let (f, xi, _) = pair.slave.integration_point(p, order);
        let xs = pair.slave.facet_coords(f, x);
        let (n_s, _) = facet_normal(&xs, xi[0], xi[1]);
        let x_s = facet_point(&xs, xi[0], xi[1]);
        *res = grid.closest(&pair.master, x, x_s, n_s, &params.search);
    });
}

/// Re-expresses each point's anchor and previous contact point on its
/// assigned facet (projection of their current positions), so that within
/// the next iterations the whole kernel, anchor included, lives on one facet
/// and its tangent is exact. Positions are unchanged by this.
pub fn reexpress_history(
    pair: &ContactPair,
    x: &[[f64; 3]],
    states: &mut [PointState],
    assignment: &[Option<(usize, FacetProjection)>],
) {
    for (st, a) in states.iter_mut().zip(assignment) {
        let Some((f, _)) = a else { continue };
        let f = *f;
        if let Some(mp) = st.anchor.filter(|mp| mp.facet != f) {
            st.anchor =
                on_facet(Some(mp), f, &pair.master, x).map(|xi| MasterPoint { facet: f, xi });
        }
        if let Some(mp) = st.previous.filter(|mp| mp.facet != f) {
            st.previous =
                on_facet(Some(mp), f, &pair.master, x).map(|xi| MasterPoint { facet: f, xi });
        }
    }
}

/// How far (natural coordinates) a point may slide off its assigned facet
/// during the iterations of one increment before it is dropped; the next
/// [`assign`] gives it its new facet.
pub const ASSIGNED_EDGE_TOLERANCE: f64 = 1.0;

/// The first half of [`evaluate_assigned`]: every slave point projected on
/// its assigned master facet (kept if the projection converges within the
/// edge tolerance), and the active points among them.
fn project_assigned(
    pair: &ContactPair,
    x: &[[f64; 3]],
    states: &[PointState],
    params: &ContactParams,
    assignment: &[Option<(usize, FacetProjection)>],
    out: &mut ContactAssembly,
) {
    let law = &params.law;
    let order = pair.gauss_order;
    out.points.resize(pair.n_points(), PointResult::default());
    out.points.par_iter_mut().enumerate().for_each(|(p, res)| {
        let (f, xi, _) = pair.slave.integration_point(p, order);
        let xs = pair.slave.facet_coords(f, x);
        let x_s = facet_point(&xs, xi[0], xi[1]);
        let master = assignment[p].and_then(|(mf, guess)| {
            let pr = project_on_facet(&pair.master.facet_coords(mf, x), x_s, Some(guess.xi));
            (pr.converged && pr.outside <= ASSIGNED_EDGE_TOLERANCE).then_some((mf, pr))
        });
        let mut output = PointOutput {
            slave_point: x_s,
            ..PointOutput::default()
        };
        if let Some((_, pr)) = master {
            output.gap = pr.gap;
            output.normal = pr.normal;
            output.master_xi = pr.xi;
        }
        *res = PointResult { master, output };
    });
    out.active.clear();
    out.active.extend((0..pair.n_points()).filter(|&p| {
        out.points[p].master.is_some_and(|(_, pr)| {
            pr.gap * law.penalty_normal < states[p].lambda_n || pr.gap < adhesive_range(law)
        })
    }));
}

/// Kernels for all slave points against a FIXED master-facet assignment
/// (from [`assign`]): within an increment the facet of each point stays the
/// same, so the residual is a smooth function of the positions and Newton
/// converges; the caller re-assigns after convergence and iterates if the
/// assignment changed (an active-set loop). With a segment `plan` (from
/// [`plan_segments`], empty for Gauss points) the planned slave facets are
/// cut against their candidate master facets at the current positions and
/// their forces come from the segment points; their Gauss points are
/// evaluated for the history and the outputs only (not assembled).
pub fn evaluate_assigned(
    pair: &ContactPair,
    x: &[[f64; 3]],
    states: &[PointState],
    params: &ContactParams,
    assignment: &[Option<(usize, FacetProjection)>],
    plan: &[Vec<u32>],
    out: &mut ContactAssembly,
) {
    assert_eq!(states.len(), pair.n_points(), "one state per slave point");
    assert_eq!(
        assignment.len(),
        pair.n_points(),
        "one assignment per slave point"
    );
    project_assigned(pair, x, states, params, assignment, out);
    let law = &params.law;
    let order = pair.gauss_order;
    let per = order * order;
    let cut = |f: usize| plan.get(f).is_some_and(|c| !c.is_empty());
    // Gauss points of facets left to Gauss points: one 8-node contribution
    // each; of cut facets: one per segment of the point's cell.
    let (plain, cells): (Vec<usize>, Vec<usize>) = out.active.iter().partition(|&&p| !cut(p / per));
    out.contributions
        .resize(plain.len(), PointContribution::default());
    let points = &out.points;
    let input_of = |p: usize| {
        let (sf, sxi, gw) = pair.slave.integration_point(p, order);
        let (mf, pr) = points[p].master.expect("active points have a master");
        let st = states[p];
        let input = KernelInput {
            slave_nodes: pair.slave.facet_coords(sf, x),
            master_nodes: pair.master.facet_coords(mf, x),
            slave_xi: sxi,
            weight: pair.weight * gw,
            master_xi_guess: pr.xi,
            history: PointHistory {
                anchor: on_facet(st.anchor, mf, &pair.master, x),
                previous: on_facet(st.previous, mf, &pair.master, x),
                lambda_n: st.lambda_n,
            },
        };
        let (s, m) = (pair.slave.faces[sf], pair.master.faces[mf]);
        (input, [s[0], s[1], s[2], s[3], m[0], m[1], m[2], m[3]], sf)
    };
    out.contributions
        .par_iter_mut()
        .zip(plain.par_iter())
        .for_each(|(c, &p)| {
            let (input, nodes, _) = input_of(p);
            c.point = p;
            c.nodes[..8].copy_from_slice(&nodes);
            c.n_nodes = 8;
            let residual: &mut [f64; NDOF] = (&mut c.residual[..NDOF]).try_into().expect("24");
            let tangent: &mut [f64; NDOF * NDOF] =
                (&mut c.tangent[..NDOF * NDOF]).try_into().expect("576");
            c.output = point_contribution(&input, law, residual, tangent);
        });
    let spread: Vec<(usize, PointOutput, Vec<PointContribution>)> = cells
        .par_iter()
        .map(|&p| {
            let (input, nodes, sf) = input_of(p);
            let mut v = Vec::new();
            let output = segments::gauss_point_contributions(
                pair,
                x,
                &input,
                p % per,
                nodes,
                &plan[sf],
                law,
                &mut v,
            );
            v.iter_mut().for_each(|c| c.point = p);
            (p, output, v)
        })
        .collect();
    for c in &out.contributions {
        out.points[c.point].output = c.output;
    }
    for (p, output, v) in spread {
        out.points[p].output = output;
        out.contributions.extend(v);
    }
}

/// Update the history after a converged increment, from the assembly of the
/// last [`evaluate`] at the converged positions `x`. A sticking point keeps
/// its anchor (re-expressed on the current facet); a slipping point's anchor
/// moves to the projection of x_s + t_T / eps_T, so the elastic tangential
/// gap equals the allowed one; an open point within reach anchors at its
/// current closest point. A point with no master facet within the edge
/// tolerance but within the search distance of a master facet's extension
/// (off the edge of the master surface) anchors at its closest point on the
/// extended (extrapolated) facet, so that when sliding carries it onto the
/// master it enters with its true tangential gap (and slips) instead of
/// without history (frictionless for one increment). A point out of reach
/// of even that forgets its history.
pub fn commit(
    pair: &ContactPair,
    x: &[[f64; 3]],
    states: &mut [PointState],
    params: &ContactParams,
    assembly: &ContactAssembly,
) {
    let eps_t = params.law.penalty_tangential;
    let beyond = SearchParams {
        edge_tolerance: f64::INFINITY,
        ..params.search
    };
    let grid = assembly
        .points
        .iter()
        .any(|r| r.master.is_none())
        .then(|| MasterGrid::build(&pair.master, x, &beyond));
    states
        .par_iter_mut()
        .zip(assembly.points.par_iter())
        .enumerate()
        .for_each(|(p, (st, res))| {
            let Some((f, _)) = res.master else {
                let (sf, sxi, _) = pair.slave.integration_point(p, pair.gauss_order);
                let xs = pair.slave.facet_coords(sf, x);
                let (n_s, _) = facet_normal(&xs, sxi[0], sxi[1]);
                let x_s = facet_point(&xs, sxi[0], sxi[1]);
                let off_edge = grid
                    .as_ref()
                    .and_then(|g| g.closest(&pair.master, x, x_s, n_s, &beyond))
                    .map(|(facet, pr)| MasterPoint { facet, xi: pr.xi });
                *st = PointState {
                    anchor: off_edge,
                    previous: off_edge,
                    lambda_n: 0.0,
                };
                return;
            };
            let o = &res.output;
            let here = MasterPoint {
                facet: f,
                xi: o.master_xi,
            };
            let anchor = match (o.state, st.anchor) {
                (ContactState::Stick, Some(_)) => {
                    on_facet(st.anchor, f, &pair.master, x).map(|xi| MasterPoint { facet: f, xi })
                }
                (ContactState::Slip, _) if eps_t > 0.0 => {
                    let target = add(o.slave_point, scale(1.0 / eps_t, o.tangential_traction));
                    let xi = project_on_facet(
                        &pair.master.facet_coords(f, x),
                        target,
                        Some(o.master_xi),
                    )
                    .xi;
                    Some(MasterPoint { facet: f, xi })
                }
                _ => Some(here),
            };
            st.anchor = anchor;
            st.previous = Some(here);
        });
}

/// Uzawa update lambda_N <- <lambda_N - eps_N g_N> = p for every point, from
/// the last [`evaluate`]. Returns the largest change (MPa), a convergence
/// measure for the augmentation loop.
pub fn update_multipliers(states: &mut [PointState], assembly: &ContactAssembly) -> f64 {
    let mut change: f64 = 0.0;
    for (st, res) in states.iter_mut().zip(&assembly.points) {
        let new = if res.master.is_some() {
            res.output.pressure
        } else {
            0.0
        };
        change = change.max((new - st.lambda_n).abs());
        st.lambda_n = new;
    }
    change
}

/// Largest penetration -g_N (mm) over the points in contact, for reporting
/// the penetration that the penalty leaves.
pub fn max_penetration(assembly: &ContactAssembly) -> f64 {
    assembly
        .points
        .iter()
        .filter(|r| r.output.pressure > 0.0)
        .map(|r| -r.output.gap)
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod segments_rim_tests;
#[cfg(test)]
mod tests;
